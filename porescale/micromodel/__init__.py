"""The micro-model geometry of Kunz et al. (2015) Sect. 2.1 (Fig. 1) and Sect. 4.2.

The PDMS micro-model of Karadimitriou et al. (2013) is a rectangular void, 2.5 mm x 1 mm, with a
random distribution of round pillars; Kunz quote a mean pore diameter of 160 um and channel
(throat) widths of 80 ... 500 um (Sect. 4.2.1).  The exact pillar layout of the experiment is not
published, so :func:`random_micromodel` generates statistically similar ones, reproducibly from a
seed; a scanned or drawn layout can be read from a binary image with :meth:`MicroModel.from_png`.
One generated layout with the paper's statistics ships with the package as a pillar file,
``kunz2015_reference`` (:mod:`.layout`; docs/validation/31-micromodel-geometry.md).

Coordinates: x along the model (0 ... ``length``, the flow direction, open at both ends), y across
it (0 ... ``width``, the top and bottom walls are the lines y = 0 and y = width).

Two kinds of :class:`MicroModel`, with the same methods:

* **pillars** (``mask is None``): exact geometry, the union of the disks |x - c_k| <= r_k and the
  half-planes y <= 0, y >= width.  The signed distance is exact: the solids are disjoint, so in
  the fluid it is the smallest distance to any of them and inside a solid the distance to that
  solid's own boundary;
* **mask** (from an image): ``mask[i, j]`` True for solid, pixel (i, j) centred at
  x = (j + 1/2) p, y = width - (i + 1/2) p (row 0 at the top, as the image is displayed); the top
  and bottom image edges are walls, the left and right edges are open.  The signed distance comes
  from the Euclidean distance transform (scipy.ndimage) of the mask, the normal from the gradient
  of its Gaussian-smoothed version (one pixel), both bilinearly interpolated; accurate to about
  one pixel.

Image convention for :meth:`MicroModel.write_png` / :meth:`MicroModel.from_png`: solid is dark
(luminance < 1/2), fluid light.

Modules: :mod:`.model` (:class:`MicroModel`), :mod:`.generate` (:func:`random_micromodel`),
:mod:`.distance` (signed distance fields), :mod:`.throats` (throat segments and widths),
:mod:`.pores` (pore-body diameters), :mod:`.layout` (pillar layout files, the shipped layouts in
``data/``), :mod:`.errors` (:class:`GeometryError`); the public names are re-exported here.
"""

from __future__ import annotations

from porescale.micromodel.errors import GeometryError
from porescale.micromodel.generate import random_micromodel
from porescale.micromodel.layout import load_layout, resolve_layout, shipped_layouts, write_layout
from porescale.micromodel.model import MicroModel
from porescale.micromodel.pores import mask_pore_diameters
from porescale.micromodel.throats import mask_throat_widths, pillar_throat_segments

__all__ = ["GeometryError", "MicroModel", "random_micromodel", "mask_pore_diameters", "mask_throat_widths",
           "pillar_throat_segments", "load_layout", "resolve_layout", "shipped_layouts", "write_layout"]
