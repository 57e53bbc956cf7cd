"""The :class:`MicroModel`: a void with round pillars or an image mask, and its point queries,
images and pore-space statistics (the two kinds are described in :mod:`porescale.micromodel`)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from porescale.micromodel.distance import _mask_grids, _pillar_distance
from porescale.micromodel.errors import GeometryError
from porescale.micromodel.percolation import mask_breakthrough_width
from porescale.micromodel.pores import mask_pore_diameters
from porescale.micromodel.throats import _pillar_throats, mask_throat_widths, pillar_throat_segments


def _as_points(points) -> np.ndarray:
    return np.ascontiguousarray(np.asarray(points, dtype=np.float64).reshape(-1, 2))


# ---------------------------------------------------------------------------------------------
# the geometry
# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class MicroModel:
    """A micro-model: a ``length`` x ``width`` void with round pillars (``centres`` (k, 2),
    ``radii`` (k,)) or with an image ``mask`` of pixel size ``pixel_size``.  ``min_throat`` is the
    gap the generator guaranteed (informational; 0 for an image); ``generator`` the keyword
    arguments of :func:`random_micromodel` that made the layout (None when unknown)."""

    length: float
    width: float
    centres: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    radii: np.ndarray = field(default_factory=lambda: np.zeros(0))
    min_throat: float = 0.0
    seed: int | None = None
    mask: np.ndarray | None = None
    pixel_size: float | None = None
    generator: dict | None = None

    def __post_init__(self):
        c = np.ascontiguousarray(np.asarray(self.centres, dtype=np.float64).reshape(-1, 2))
        r = np.ascontiguousarray(np.asarray(self.radii, dtype=np.float64).ravel())
        if c.shape[0] != r.shape[0]:
            raise ValueError(f"{c.shape[0]} centres but {r.shape[0]} radii")
        c.setflags(write=False)
        r.setflags(write=False)
        object.__setattr__(self, "centres", c)
        object.__setattr__(self, "radii", r)
        if self.mask is not None:
            m = np.ascontiguousarray(np.asarray(self.mask, dtype=bool))
            m.setflags(write=False)
            object.__setattr__(self, "mask", m)
            object.__setattr__(self, "_grids", _mask_grids(m))

    # ---- basic properties ---------------------------------------------------------------
    @property
    def is_image(self) -> bool:
        return self.mask is not None

    @property
    def n_pillars(self) -> int:
        """Pillars; for a mask the 8-connected solid regions of the image."""
        if self.is_image:
            return int(self._grids["components"])
        return int(self.radii.shape[0])

    def porosity(self) -> float:
        """Void fraction of the length x width rectangle: 1 - sum pi r_k^2 / (L W) for pillars
        (exact: the pillars lie inside the rectangle and do not overlap), the fluid pixel
        fraction for a mask."""
        if self.is_image:
            return float(1.0 - self.mask.mean())
        return float(1.0 - np.sum(math.pi * self.radii ** 2) / (self.length * self.width))

    def min_gap(self) -> float:
        """Smallest gap of a pillar model, exact over all pairs: pillar-pillar |c_i - c_j| - r_i - r_j,
        pillar-wall and pillar-end (inf without pillars; 0 for a mask)."""
        if self.is_image:
            return 0.0
        if self.n_pillars == 0:
            return math.inf
        c, r = self.centres, self.radii
        ends = np.minimum.reduce([c[:, 0] - r, self.length - c[:, 0] - r, c[:, 1] - r, self.width - c[:, 1] - r])
        g = float(ends.min())
        if self.n_pillars > 1:
            d = np.hypot(c[:, None, 0] - c[None, :, 0], c[:, None, 1] - c[None, :, 1]) - r[:, None] - r[None, :]
            g = min(g, float(d[np.triu_indices(self.n_pillars, 1)].min()))
        return g

    # ---- point queries ------------------------------------------------------------------
    def is_solid(self, points) -> np.ndarray:
        """True where a point is in a pillar or beyond the top/bottom walls (y <= 0, y >= width)."""
        pts = _as_points(points)
        if self.is_image:
            return self._mask_lookup(pts)
        d, _ = self.wall_distance(pts)
        return d <= 0.0

    def wall_distance(self, points) -> tuple[np.ndarray, np.ndarray]:
        """(d, n): signed distance to the solid surface (positive in the fluid) and the unit normal
        pointing into the fluid, as the Morris wall model needs (``porescale.builtin.boundaries.morris_wall``).
        Exact for pillars; from the distance transform (about one pixel) for a mask."""
        pts = _as_points(points)
        if self.is_image:
            return self._mask_distance(pts)
        d = np.empty(pts.shape[0])
        n = np.empty((pts.shape[0], 2))
        _pillar_distance(pts, self.centres, self.radii, float(self.width), d, n)
        return d, n

    # ---- images -------------------------------------------------------------------------
    def to_mask(self, dx: float) -> np.ndarray:
        """Boolean image (True = solid) of round(width/dx) x round(length/dx) pixels of size dx;
        pixel (i, j) is solid when its centre x = (j + 1/2) dx, y = width - (i + 1/2) dx is."""
        nx = max(int(round(self.length / dx)), 1)
        ny = max(int(round(self.width / dx)), 1)
        x = (np.arange(nx) + 0.5) * dx
        y = self.width - (np.arange(ny) + 0.5) * dx
        xx, yy = np.meshgrid(x, y, indexing="xy")
        return self.is_solid(np.column_stack([xx.ravel(), yy.ravel()])).reshape(ny, nx)

    def write_png(self, path, dx: float | None = None) -> np.ndarray:
        """Write the mask at pixel size ``dx`` (a mask model: its own pixels) as a PNG, solid
        black, fluid white; returns the mask written."""
        import matplotlib.image as mpimg

        if dx is None:
            if not self.is_image:
                raise GeometryError("dx", "a pixel size is needed to draw a pillar model")
            mask = self.mask
        else:
            mask = self.to_mask(dx)
        Path(path).parent.mkdir(parents=True, exist_ok=True)
        mpimg.imsave(str(path), np.where(mask, 0, 255).astype(np.uint8), cmap="gray", vmin=0, vmax=255)
        return mask

    @classmethod
    def from_png(cls, path, pixel_size: float) -> "MicroModel":
        """A mask model from a binary image (solid = dark); the image is the void rectangle, its
        top and bottom edges are the walls; length and width are the image size times
        ``pixel_size``."""
        import matplotlib.image as mpimg

        if not (pixel_size > 0.0 and math.isfinite(pixel_size)):
            raise GeometryError("pixel_size", f"{pixel_size!r} must be a positive length [m]")
        p = Path(path)
        if not p.is_file():
            raise GeometryError("image", f"{str(path)!r} is not a file")
        try:
            raw = np.asarray(mpimg.imread(str(p)))
        except Exception as exc:  # noqa: BLE001 - any reader failure is a bad input file
            raise GeometryError("image", f"{str(path)!r} cannot be read as an image ({exc})") from None
        img = raw.astype(np.float64)
        if raw.dtype.kind in "ui":  # integer images (not PNG: matplotlib reads those as floats in [0, 1])
            img /= float(np.iinfo(raw.dtype).max)
        if img.ndim == 3:
            lum = 0.299 * img[..., 0] + 0.587 * img[..., 1] + 0.114 * img[..., 2] if img.shape[2] >= 3 \
                else img[..., 0]
        else:
            lum = img
        mask = lum < 0.5
        if mask.ndim != 2 or min(mask.shape) < 2:
            raise GeometryError("image", f"{str(path)!r} is not a 2D image of at least 2 x 2 pixels")
        if mask.all():
            raise GeometryError("image", f"{str(path)!r} has no fluid (light) pixels")
        ny, nx = mask.shape
        return cls(length=nx * pixel_size, width=ny * pixel_size, mask=mask, pixel_size=float(pixel_size))

    # ---- pore-space statistics ----------------------------------------------------------
    def throat_widths(self) -> np.ndarray:
        """Widths of the throats (narrowest gaps) of the pore space [m].

        Pillars: the pairs of pillars adjacent in the Delaunay triangulation of the centres whose
        connecting gap (the segment between the two surfaces) is not blocked by a third pillar,
        gap |c_i - c_j| - r_i - r_j; and the wall throats y_k - r_k, width - y_k - r_k of the
        pillars that are Delaunay neighbours of their own mirror image in that wall.  Mask: the
        same idea on the image (see :func:`mask_throat_widths`)."""
        if self.is_image:
            return mask_throat_widths(self.mask, self.pixel_size)
        return _pillar_throats(self.centres, self.radii, self.width)

    def throat_segments(self) -> np.ndarray:
        """The throats of a pillar model as segments (m, 5): x_a, y_a, x_b, y_b, width
        (:func:`pillar_throat_segments`; not available for an image)."""
        if self.is_image:
            raise GeometryError("geometry", "throat segments need a pillar model, not an image")
        return pillar_throat_segments(self.centres, self.radii, self.width)

    def pore_diameters(self, dx: float | None = None) -> np.ndarray:
        """Diameters of the largest disks inscribed in the pore bodies [m], from the image of the
        model (:func:`mask_pore_diameters`) at pixel ``dx``: default min(min_throat, smallest
        radius) / 24 for pillars (2.5 um for the default model), the image's own pixels for a mask.
        The walls are solid.  Accurate to about one pixel."""
        mask, px = self._image(dx)
        return mask_pore_diameters(mask, px)

    def breakthrough_width(self, dx: float | None = None) -> float:
        """Width of the narrowest throat on the widest path from the inlet end (x = 0) to the outlet
        end (x = length) [m] (:func:`mask_breakthrough_width`, on the image at pixel ``dx``:
        default min(min_throat, smallest radius) / 24 for pillars, the image's own pixels for a
        mask).  Its Eq. 29-30 entry pressure is the smallest pressure difference at which a
        drainage front can cross the model.  Accurate to about one pixel."""
        mask, px = self._image(dx)
        return mask_breakthrough_width(mask, px)

    def _image(self, dx: float | None):
        """(mask, pixel size) for the image-based statistics (see :meth:`pore_diameters`)."""
        if self.is_image and dx is None:
            return self.mask, self.pixel_size
        if dx is None:
            dx = max(min(self.min_throat, float(np.min(self.radii)) if self.n_pillars else self.width) / 24.0,
                     self.width / 4000.0)
        return self.to_mask(dx), dx

    def stats(self, dx: float | None = None) -> dict[str, float]:
        """The numbers ``porescale geometry micromodel`` prints."""
        t = self.throat_widths()
        mask, px = self._image(dx)  # one image for both image statistics
        d = mask_pore_diameters(mask, px)
        return {"pillars": float(self.n_pillars), "porosity": self.porosity(),
                "throat_min": float(np.min(t)) if t.size else math.nan,
                "throat_median": float(np.median(t)) if t.size else math.nan,
                "throat_mean": float(np.mean(t)) if t.size else math.nan,
                "throat_max": float(np.max(t)) if t.size else math.nan,
                "throats": float(t.size),
                "pore_diameter_mean": float(np.mean(d)) if d.size else math.nan,
                "pore_diameter_median": float(np.median(d)) if d.size else math.nan,
                "pores": float(d.size), "breakthrough_width": mask_breakthrough_width(mask, px)}

    # ---- mask internals -----------------------------------------------------------------
    def _pixel_coords(self, pts: np.ndarray):
        """Fractional (row, column) of the points in the padded grids."""
        p = self.pixel_size
        pad = self._grids["pad"]
        col = pts[:, 0] / p - 0.5 + pad
        row = (self.width - pts[:, 1]) / p - 0.5
        return row, col

    def _mask_lookup(self, pts: np.ndarray) -> np.ndarray:
        p = self.pixel_size
        ny, nx = self.mask.shape
        col = np.floor(pts[:, 0] / p).astype(np.int64)
        row = np.floor((self.width - pts[:, 1]) / p).astype(np.int64)
        inside_x = (col >= 0) & (col < nx)
        out = (pts[:, 1] <= 0.0) | (pts[:, 1] >= self.width)
        res = out.copy()
        sel = inside_x & ~out
        res[sel] = self.mask[np.clip(row[sel], 0, ny - 1), col[sel]]
        return res

    def _mask_distance(self, pts: np.ndarray):
        from scipy.ndimage import map_coordinates

        g = self._grids
        row, col = self._pixel_coords(pts)
        coords = np.vstack([row, col])
        d = map_coordinates(g["sd"], coords, order=1, mode="nearest") * self.pixel_size
        far = (col < -0.5) | (col > g["sd"].shape[1] - 0.5)
        d[far] = np.inf  # farther from the image than from a wall (see _mask_grids)
        gx = map_coordinates(g["gx"], coords, order=1, mode="nearest")
        gy = map_coordinates(g["gy"], coords, order=1, mode="nearest")
        nrm = np.column_stack([gx, gy])
        ln = np.linalg.norm(nrm, axis=1)
        ok = ln > 0.0
        nrm[ok] /= ln[ok, None]
        nrm[~ok] = (1.0, 0.0)
        y = pts[:, 1]
        for wall_d, ny_ in ((y, 1.0), (self.width - y, -1.0)):
            closer = wall_d < d
            d = np.where(closer, wall_d, d)
            nrm[closer] = (0.0, ny_)
        return d, nrm
