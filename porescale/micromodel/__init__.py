"""The micro-model geometry of Kunz et al. (2015) Sect. 2.1 (Fig. 1) and Sect. 4.2.

The PDMS micro-model of Karadimitriou et al. (2013) is a rectangular void, 2.5 mm x 1 mm, with a
random distribution of round pillars; Kunz quote a mean pore diameter of 160 um and channel
(throat) widths of 80 ... 500 um (Sect. 4.2.1).  The exact pillar layout of the experiment is not
published, so :func:`random_micromodel` generates statistically similar ones, reproducibly from a
seed; a scanned or drawn layout can be read from a binary image with :meth:`MicroModel.from_png`.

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
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numba as nb
import numpy as np

from porescale.errors import ConfigError


class GeometryError(ConfigError):
    """An impossible or invalid geometry request; ``field`` names the parameter at fault."""

    def __init__(self, field_name: str, message: str):
        self.field = field_name
        self.message = message
        super().__init__([f"{field_name}: {message}"])


# ---------------------------------------------------------------------------------------------
# exact distance to the union of disks and the two walls (numba, brute force over the pillars)
# ---------------------------------------------------------------------------------------------
@nb.njit(cache=True, parallel=True)
def _pillar_distance(points, centres, radii, width, dist, normal):
    """Signed distance (positive in the fluid) and unit normal into the fluid for every point:
    the minimum over the disks (|x - c| - r, normal (x - c)/|x - c|) and the walls y = 0
    (distance y, normal +e_y) and y = width (width - y, -e_y).  O(points x pillars): the model has
    at most a few hundred pillars."""
    n = points.shape[0]
    k = centres.shape[0]
    for i in nb.prange(n):
        x = points[i, 0]
        y = points[i, 1]
        best = y
        nx = 0.0
        ny = 1.0
        if width - y < best:
            best = width - y
            ny = -1.0
        for j in range(k):
            dxj = x - centres[j, 0]
            dyj = y - centres[j, 1]
            rr = math.sqrt(dxj * dxj + dyj * dyj)
            d = rr - radii[j]
            if d < best:
                best = d
                if rr > 0.0:
                    nx = dxj / rr
                    ny = dyj / rr
                else:
                    nx = 1.0
                    ny = 0.0
        dist[i] = best
        normal[i, 0] = nx
        normal[i, 1] = ny


def _as_points(points) -> np.ndarray:
    return np.ascontiguousarray(np.asarray(points, dtype=np.float64).reshape(-1, 2))


# ---------------------------------------------------------------------------------------------
# the geometry
# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class MicroModel:
    """A micro-model: a ``length`` x ``width`` void with round pillars (``centres`` (k, 2),
    ``radii`` (k,)) or with an image ``mask`` of pixel size ``pixel_size``.  ``min_throat`` is the
    gap the generator guaranteed (informational; 0 for an image)."""

    length: float
    width: float
    centres: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    radii: np.ndarray = field(default_factory=lambda: np.zeros(0))
    min_throat: float = 0.0
    seed: int | None = None
    mask: np.ndarray | None = None
    pixel_size: float | None = None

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
        if self.is_image and dx is None:
            mask, px = self.mask, self.pixel_size
        else:
            if dx is None:
                dx = max(min(self.min_throat, float(np.min(self.radii)) if self.n_pillars else self.width) / 24.0,
                         self.width / 4000.0)
            mask, px = self.to_mask(dx), dx
        return mask_pore_diameters(mask, px)

    def stats(self, dx: float | None = None) -> dict[str, float]:
        """The numbers ``porescale geometry micromodel`` prints."""
        t = self.throat_widths()
        d = self.pore_diameters(dx)
        return {"pillars": float(self.n_pillars), "porosity": self.porosity(),
                "throat_min": float(np.min(t)) if t.size else math.nan,
                "throat_median": float(np.median(t)) if t.size else math.nan,
                "throat_max": float(np.max(t)) if t.size else math.nan,
                "pore_diameter_mean": float(np.mean(d)) if d.size else math.nan,
                "pores": float(d.size)}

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


def _mask_grids(mask: np.ndarray) -> dict:
    """Signed distance at the pixel centres (pixels; positive in the fluid, +-1/2 at the pixel next
    to the boundary, i.e. the boundary is the pixel edge) of the mask padded with ``pad`` fluid
    columns at both open ends (half the image height: beyond, the top or bottom wall is nearer
    than any solid of the image, so the distance there is exact), and the gradient (gx along +x,
    gy along +y) of its Gaussian-smoothed version (sigma = 1 pixel)."""
    from scipy.ndimage import distance_transform_edt, gaussian_filter

    ny, nx = mask.shape
    pad = max(8, ny // 2 + 2)  # beyond it a wall is nearer than any pillar of the image
    m = np.zeros((ny, nx + 2 * pad), dtype=bool)
    m[:, pad:pad + nx] = mask
    if m.any():
        d_f = distance_transform_edt(~m)  # fluid pixels: distance to the nearest solid pixel centre
        d_s = distance_transform_edt(m)  # solid pixels: distance to the nearest fluid pixel centre
        sd = np.where(m, -(d_s - 0.5), d_f - 0.5)
    else:
        sd = np.full(m.shape, float(pad + nx))
    sm = gaussian_filter(sd, 1.0, mode="nearest")
    g_row, g_col = np.gradient(sm)
    from scipy.ndimage import label

    components = label(mask, structure=np.ones((3, 3)))[1]
    return {"sd": sd, "gx": g_col, "gy": -g_row, "pad": pad, "components": components}


# ---------------------------------------------------------------------------------------------
# statistics
# ---------------------------------------------------------------------------------------------
def _segment_blocked(a, b, centres, radii, skip) -> bool:
    """True if the segment a-b passes through a disk other than those in ``skip``."""
    ab = b - a
    L2 = float(ab @ ab)
    if L2 == 0.0:
        return False
    t = np.clip(((centres - a) @ ab) / L2, 0.0, 1.0)
    closest = a + t[:, None] * ab
    d = np.hypot(*(centres - closest).T) - radii
    d[list(skip)] = np.inf
    return bool(np.any(d < 0.0))


def _pillar_throats(centres: np.ndarray, radii: np.ndarray, width: float) -> np.ndarray:
    """Widths of the pillar model's throats, ascending (see :func:`pillar_throat_segments`)."""
    seg = pillar_throat_segments(centres, radii, width)
    return np.sort(seg[:, 4]) if seg.shape[0] else np.array([width])


def pillar_throat_segments(centres: np.ndarray, radii: np.ndarray, width: float) -> np.ndarray:
    """The throats of a pillar model as segments, (m, 5): x_a, y_a, x_b, y_b, width.

    A throat is the segment between two surfaces along the line of centres: two pillars adjacent
    in the Delaunay triangulation of the centres whose segment no third pillar blocks, or a
    pillar and a wall where the pillar is a Delaunay neighbour of its own mirror image in that
    wall (the segment then runs straight to the wall)."""
    from scipy.spatial import Delaunay

    k = centres.shape[0]
    rows = []
    if k == 0:
        return np.zeros((0, 5))
    if k < 2:
        c, r = centres[0], radii[0]
        return np.array([[c[0], c[1] - r, c[0], 0.0, c[1] - r],
                         [c[0], c[1] + r, c[0], width, width - c[1] - r]])
    # the pillars and their mirror images in both walls: a pillar adjacent to its own mirror image
    # has a throat to that wall
    pts = np.vstack([centres, centres * (1, -1), centres * (1, -1) + (0.0, 2.0 * width)])
    tri = Delaunay(pts)
    s = tri.simplices
    edges = np.vstack([s[:, [0, 1]], s[:, [1, 2]], s[:, [0, 2]]])
    edges = np.unique(np.sort(edges, axis=1), axis=0)
    for a, b in edges:
        if a >= k:
            continue  # no real pillar in the edge (a < b)
        if b < k:
            ca, cb = centres[a], centres[b]
            d = float(np.hypot(*(cb - ca)))
            ua = (cb - ca) / d
            pa = ca + radii[a] * ua
            pb = cb - radii[b] * ua
            if not _segment_blocked(pa, pb, centres, radii, (a, b)):
                rows.append((*pa, *pb, d - radii[a] - radii[b]))
        elif b % k == a:  # a pillar and its own mirror: the wall throat
            wall_y = 0.0 if b < 2 * k else width
            pa = np.array([centres[a, 0], centres[a, 1] + (radii[a] if wall_y > 0 else -radii[a])])
            pb = np.array([centres[a, 0], wall_y])
            if not _segment_blocked(pa, pb, centres, radii, (a,)):
                rows.append((*pa, *pb, abs(centres[a, 1] - wall_y) - radii[a]))
    return np.asarray(rows, dtype=float).reshape(-1, 5)


def mask_pore_diameters(mask: np.ndarray, pixel: float) -> np.ndarray:
    """Pore bodies of an image: the fluid pixels whose distance r to the solid edge (walls above and
    below the image are solid, the open ends are not) is the largest within a square of half-size
    >= r around them (centres of maximal inscribed disks; the square is evaluated for 24
    geometric bands of r with the band's upper edge as half-size), a connected plateau counting
    once; a peak inside the inscribed disk of a larger one is dropped (same pore body).  Returns
    2 r [m] per pore body.  Needs about 20 pixels across the narrowest throat: coarser images show
    spurious ridge maxima (on the default model the mean was 176, 174, 160, 149 um and the count
    38, 38, 43, 49 at 2.5, 5, 7.5, 10 um pixels)."""
    from scipy.ndimage import distance_transform_edt, label, maximum, maximum_filter, maximum_position

    ny, nx = mask.shape
    m = np.ones((ny + 2, nx), dtype=bool)
    m[1:-1] = mask
    r = distance_transform_edt(~m)[1:-1] - 0.5  # distance of a pixel centre to the solid edge
    rmax = float(r.max()) if r.size else 0.0
    if rmax < 1.0:
        return np.zeros(0)
    los = np.unique(np.floor(np.geomspace(1.0, rmax, 24)))
    peaks = np.zeros(mask.shape, dtype=bool)
    for i, lo in enumerate(los):
        hi = los[i + 1] if i + 1 < los.size else np.inf
        half = int(np.ceil(min(hi, rmax)))
        mf = maximum_filter(r, size=2 * half + 1, mode="constant", cval=-1.0)
        peaks |= (r >= lo) & (r < hi) & (r >= mf) & ~mask
    lab, n = label(peaks, structure=np.ones((3, 3)))
    if n == 0:
        return np.zeros(0)
    idx = np.arange(1, n + 1)
    val = np.asarray(maximum(r, lab, index=idx))
    pos = np.asarray(maximum_position(r, lab, index=idx), dtype=float).reshape(-1, 2)
    # a peak whose centre lies inside a larger inscribed disk is part of that pore body
    order = np.argsort(-val, kind="stable")
    kept: list[int] = []
    for i in order:
        if kept:
            kp = pos[kept]
            if np.any(np.hypot(kp[:, 0] - pos[i, 0], kp[:, 1] - pos[i, 1]) < val[kept]):
                continue
        kept.append(int(i))
    return 2.0 * val[kept] * pixel


def mask_throat_widths(mask: np.ndarray, pixel: float) -> np.ndarray:
    """Throats of an image: the solids (8-connected components; the top and the bottom wall as two
    more) partition the fluid by nearest solid pixel (the discrete Voronoi diagram of the distance
    transform); the boundary between the cells of two solids runs across the gap between them, and
    the gap is narrowest at the throat: width = min over axis-adjacent fluid pixels p, q of the two
    cells of r_p + r_q + 1 pixel (r the distance of a centre to the solid edge).  Accurate to about
    one pixel."""
    from scipy.ndimage import distance_transform_edt, label

    ny, nx = mask.shape
    m = np.ones((ny + 2, nx), dtype=bool)
    m[1:-1] = mask
    lab, n = label(m, structure=np.ones((3, 3)))
    lab[0, :] = n + 1  # the walls are solids of their own even where a pillar touches them
    lab[-1, :] = n + 2
    d, (ir, ic) = distance_transform_edt(~m, return_indices=True)
    owner = lab[ir, ic]
    r = d - 0.5
    fluid = ~m
    base = n + 3
    keys, widths = [], []
    for sa, sb in (((slice(None), slice(0, -1)), (slice(None), slice(1, None))),
                   ((slice(0, -1), slice(None)), (slice(1, None), slice(None)))):
        oa, ob = owner[sa], owner[sb]
        sel = fluid[sa] & fluid[sb] & (oa != ob)
        keys.append(np.minimum(oa[sel], ob[sel]).astype(np.int64) * base + np.maximum(oa[sel], ob[sel]))
        widths.append((r[sa] + r[sb])[sel] + 1.0)
    key = np.concatenate(keys)
    w = np.concatenate(widths)
    walls = (n + 1) * base + (n + 2)  # wall to wall: only across a model without pillars there
    if n > 0:
        w, key = w[key != walls], key[key != walls]
    if key.size == 0:
        return np.zeros(0)
    uk, inv = np.unique(key, return_inverse=True)
    best = np.full(uk.size, np.inf)
    np.minimum.at(best, inv, w)
    return np.sort(best * pixel)


# ---------------------------------------------------------------------------------------------
# generation
# ---------------------------------------------------------------------------------------------
@nb.njit(cache=True)
def _separate(centres, radii, gap, length, width, max_iter):
    """Push overlapping pillars apart until every surface-to-surface gap is >= ``gap`` and every
    pillar keeps ``gap`` from the walls y = 0, y = width and the ends x = 0, x = length: each
    iteration moves both pillars of every pair closer than r_i + r_j + gap by half the shortfall
    (plus 1e-3 gap, so that it ends after finitely many iterations) along their centre line, then
    puts every centre back into its allowed box.  Returns the iterations used (max_iter + 1: not
    separated)."""
    k = centres.shape[0]
    disp = np.zeros((k, 2))
    extra = 1e-3 * gap
    for it in range(max_iter):
        disp[:] = 0.0
        clash = False
        for i in range(k):
            for j in range(i + 1, k):
                dx = centres[j, 0] - centres[i, 0]
                dy = centres[j, 1] - centres[i, 1]
                d = math.sqrt(dx * dx + dy * dy)
                need = radii[i] + radii[j] + gap
                if d < need:
                    clash = True
                    if d > 0.0:
                        ux = dx / d
                        uy = dy / d
                    else:
                        ux = 1.0
                        uy = 0.0
                    push = 0.5 * (need + extra - d)
                    disp[i, 0] -= push * ux
                    disp[i, 1] -= push * uy
                    disp[j, 0] += push * ux
                    disp[j, 1] += push * uy
        if not clash:
            return it
        for i in range(k):
            m = radii[i] + gap + extra
            centres[i, 0] = min(max(centres[i, 0] + disp[i, 0], m), length - m)
            centres[i, 1] = min(max(centres[i, 1] + disp[i, 1], m), width - m)
    return max_iter + 1


def random_micromodel(seed: int = 3, length: float = 2.5e-3, width: float = 1.0e-3, porosity: float = 0.6,
                      radius_min: float = 80e-6, radius_max: float = 160e-6, min_throat: float = 60e-6,
                      spread: float = 0.9, spread_sweeps: int = 300, max_iter: int = 5000,
                      restarts: int = 8) -> MicroModel:
    """Random non-overlapping round pillars in a ``length`` x ``width`` void (Kunz Fig. 1).

    1. Radii are drawn uniformly from [radius_min, radius_max] until their disks cover the solid
       area (1 - ``porosity``) L W; the last one is trimmed to hit it exactly, or, when that would
       make it smaller than radius_min, it is dropped and its area given to other pillars (up to
       radius_max), so the porosity is the target to round-off.
    2. Centres are drawn uniformly in the void (each at least its radius + min_throat from the
       walls and the ends), larger pillars first.
    3. Overlaps are removed by :func:`_separate` (every gap, pillar-pillar, pillar-wall and
       pillar-end, >= ``min_throat``), which also spreads the pillars.  A random sequential
       addition (no moves) jammed near porosity 0.61 ... 0.66 for the default sizes and throat; the
       separation reaches 0.6 for every seed we tried (40).  When it does not converge in
       ``max_iter`` sweeps, the centres are drawn again (up to ``restarts`` times, from the same
       generator: still a function of the seed); then the target is too dense
       (:class:`GeometryError` on ``porosity``).

    The result is checked exactly (all pairs) before it is returned."""
    if not (isinstance(seed, (int, np.integer)) and seed >= 0):
        raise GeometryError("seed", f"{seed!r} must be a non-negative integer")
    rng = np.random.default_rng(seed)
    for name, v in (("length", length), ("width", width), ("radius_min", radius_min), ("min_throat", min_throat)):
        if not (v > 0.0 and math.isfinite(v)):
            raise GeometryError(name, f"{v!r} must be a positive length [m]")
    if not 0.0 < porosity < 1.0:
        raise GeometryError("porosity", f"{porosity!r} must lie in (0, 1)")
    if not radius_max >= radius_min:
        raise GeometryError("radius_max", f"{radius_max:g} m is below radius_min {radius_min:g} m")
    if 2.0 * (radius_max + min_throat) > width or 2.0 * (radius_max + min_throat) > length:
        raise GeometryError("radius_max", f"a pillar of radius {radius_max:g} m with the gap min_throat "
                                          f"{min_throat:g} m to both walls does not fit the {width:g} x "
                                          f"{length:g} m void")
    target = (1.0 - porosity) * length * width
    radii = []
    area = 0.0
    while area < target:
        r = rng.uniform(radius_min, radius_max)
        if area + math.pi * r * r > target:
            r = math.sqrt((target - area) / math.pi)
            if r < radius_min:
                break
        radii.append(r)
        area += math.pi * r * r
        if len(radii) > 100000:
            raise GeometryError("radius_min", f"{radius_min:g} m makes more than 1e5 pillars")
    r = np.asarray(radii)
    short = target - area  # > 0 when the last radius would have been below radius_min
    for i in rng.permutation(r.size):  # absorb it into the first pillars (in random order) below radius_max
        if short <= 0.0:
            break
        grow = min(radius_max, math.sqrt(r[i] ** 2 + short / math.pi))
        short -= math.pi * (grow * grow - r[i] * r[i])
        r[i] = grow
    r = np.sort(r)[::-1].copy()
    m = r + min_throat
    s_hex = math.sqrt(2.0 * length * width / (math.sqrt(3.0) * r.size))
    g_soft = max(spread * (s_hex - 2.0 * float(np.mean(r))), min_throat)
    for _attempt in range(max(int(restarts), 1)):
        c = np.column_stack([rng.uniform(m, length - m), rng.uniform(m, width - m)])
        # spread: separate to the gap of a hexagonal packing of the same number and mean size,
        # without insisting on convergence (it evens out the gaps; a hard separation alone leaves
        # most throats at exactly min_throat)
        if g_soft > min_throat:
            _separate(c, r, float(g_soft), float(length), float(width), int(spread_sweeps))
        used = _separate(c, r, float(min_throat), float(length), float(width), int(max_iter))
        mm = MicroModel(length=float(length), width=float(width), centres=c, radii=r,
                        min_throat=float(min_throat), seed=seed)
        if used <= max_iter and mm.min_gap() >= min_throat:
            return mm
    raise GeometryError("porosity", f"{porosity:g} is too dense for radii {radius_min:g} ... {radius_max:g} m "
                                    f"and min_throat {min_throat:g} m (the pillars could not be separated in "
                                    f"{max_iter} sweeps from {max(int(restarts), 1)} random starts); raise the "
                                    f"porosity or lower min_throat")
