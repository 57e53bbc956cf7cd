"""Figure of the phase distribution in snapshots of a run (one panel per snapshot).

    python -m porescale.analysis.phase_snapshots RUN.h5 OUT.png [--snapshots 0,3,-1 | --count 4]
                                                 [--scale 1e3] [--curves] [--throats]

Wetting and non-wetting particles (the real ones; the ghosts of open boundaries are left out) as
disks of 1.25 spacings, coloured by phase.  For a micro-model drainage (scene
``micromodel_drainage``) the solid is drawn from the scene's geometry: the top and bottom walls,
the pillars (or the image's solid), the inlet and outlet planes and the flow direction; for other
scenes the wall particles are drawn.  Positions are scaled by ``--scale`` (1: m, 1e3: mm, the
default, 1e6: um; the axis labels follow).

``--curves`` (a drainage run with the ``interfacial_areas`` diagnostic) adds a row with S_w(t)
and p_c - S_w (with the Eq. 29-30 entry pressures of the throats); ``--throats`` marks the throats
on the last panel (invaded or not, by ``porescale.analysis.throat_occupancy``, with their widths).
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np

COLOURS = {0: "#2c5fa8", 1: "#f28e2b", 2: "#7f7f7f"}  # wetting, non-wetting, solid (porescale.particles.Phase)
NAMES = {0: "wetting", 1: "non-wetting", 2: "wall"}
SOLID_FACE = "#9a9a9a"
UNIT_NAMES = {1.0: "m", 1e3: "mm", 1e6: "um"}


def scale_unit(scale: float) -> str:
    """The length unit of positions multiplied by ``scale``: m (1), mm (1e3), um (1e6), else
    "1e-k m"."""
    for s, name in UNIT_NAMES.items():
        if math.isclose(scale, s, rel_tol=1e-9):
            return name
    return f"{1.0 / scale:.3g} m"


class _Geometry:
    """What is drawn of a run's solid: the micro-model's walls, pillars and planes, or nothing
    (then the wall particles are drawn)."""

    def __init__(self, run):
        self.scene = None
        self.dx = None
        try:
            from porescale.config import load_config

            resolved = load_config(raw=run.config)
        except Exception:  # noqa: BLE001 - a run of a plugin not installed here: draw particles only
            return
        res = resolved.config.resolution
        from porescale.builtin.scenes.micromodel import MicromodelDrainage
        from porescale.registry import get_registry

        if not issubclass(get_registry().get("scene", resolved.config.scene.name), MicromodelDrainage):
            self.dx = float(res.dx) if res.dx else None
            return
        from porescale.analysis.throat_occupancy import drainage_scene

        scene, _ = drainage_scene(resolved)
        self.scene = scene
        self.dx = float(res.dx) if res.dx else scene.default_dx()
        self.resolved = resolved
        mm = scene.micromodel()
        self.mm = mm
        self.x0 = float(scene.params.inflow_length)
        self.W = float(mm.width)
        self.L = max(int(round((self.x0 + mm.length) / self.dx)), 1) * self.dx  # as the scene builds it
        self.p_in = scene.p_in()
        self.p_out = float(scene.params.p_out)

    @property
    def micromodel(self) -> bool:
        return self.scene is not None

    def draw(self, ax, scale: float, labels: bool) -> None:
        from matplotlib.patches import Circle, Rectangle

        s = scale
        W, L = self.W * s, self.L * s
        band = 0.07 * W
        for y0 in (-band, W):  # the top and bottom walls
            ax.add_patch(Rectangle((0.0, y0), L, band, fc=SOLID_FACE, ec="none", zorder=3))
        ax.plot([0, L], [0, 0], color="k", lw=0.8, zorder=4)
        ax.plot([0, L], [W, W], color="k", lw=0.8, zorder=4)
        mm = self.mm
        if mm.is_image:
            ny, nx = mm.mask.shape
            img = np.ma.masked_where(~mm.mask, np.ones(mm.mask.shape))
            from matplotlib.colors import ListedColormap

            ax.imshow(img, extent=(self.x0 * s, (self.x0 + nx * mm.pixel_size) * s, 0.0, ny * mm.pixel_size * s),
                      origin="upper", cmap=ListedColormap([SOLID_FACE]), zorder=3, interpolation="nearest")
        else:
            for (cx, cy), r in zip(mm.centres, mm.radii):
                ax.add_patch(Circle(((self.x0 + cx) * s, cy * s), r * s, fc=SOLID_FACE, ec="k", lw=0.6, zorder=3))
        for x in (0.0, L):  # the open planes
            ax.plot([x, x], [0, W], color="k", lw=0.9, ls=(0, (4, 2)), zorder=4)
        ax.axvline(self.x0 * s, color="0.35", lw=0.6, ls=":", zorder=2)  # start of the porous part
        if labels:
            kw = {"fontsize": 7, "zorder": 5}
            ax.text(0.0, -band * 1.15, f"inlet\np_in = {self.p_in:.0f} Pa", ha="left", va="top", **kw)
            ax.text(L, -band * 1.15, f"outlet\np_out = {self.p_out:.0f} Pa", ha="right", va="top", **kw)
            ax.text(self.x0 * s, W + band * 1.15, "porous part", ha="left", va="bottom", **kw)
            y = W + 0.5 * band
            ax.annotate("", xy=(0.85 * self.x0 * s, y), xytext=(0.1 * self.x0 * s, y), zorder=6,
                        arrowprops={"arrowstyle": "-|>", "color": "white", "lw": 1.4})
            ax.text(0.1 * self.x0 * s, W + band * 1.15, "flow", ha="left", va="bottom", **kw)

    def limits(self, scale: float):
        W, L = self.W * scale, self.L * scale
        pad = 0.02 * L
        return (-pad, L + pad), (-0.3 * W, 1.22 * W)


def _particles(ax, s, geo: _Geometry, scale: float, dx: float) -> None:
    from matplotlib.collections import EllipseCollection

    x = np.asarray(s["position"]) * scale
    ph = np.asarray(s["phase"])
    real = np.asarray(s["ghost_of"]) < 0 if "ghost_of" in s.fields else np.ones(len(ph), dtype=bool)
    codes = (0, 1) if geo.micromodel else (0, 1, 2)
    d = 1.25 * dx * scale  # a little over one spacing: the phases read as areas
    for code in codes:
        m = real & (ph == code)
        if m.any():
            ax.add_collection(EllipseCollection(np.full(m.sum(), d), np.full(m.sum(), d), np.zeros(m.sum()),
                                                units="xy", offsets=x[m], offset_transform=ax.transData,
                                                facecolors=COLOURS[code], edgecolors="none", zorder=2,
                                                antialiaseds=False))  # flat colours: a small PNG
    if not geo.micromodel:
        ax.update_datalim(x[real])
        ax.autoscale_view()


def _s_w_at(run, t: float):
    d = run.diagnostics
    if "S_w" not in d or not len(d["time"]):
        return None
    return float(d["S_w"][int(np.argmin(np.abs(d["time"] - t)))])


def _throats(ax, run, out_dir: Path, k: int, scale: float, scene) -> int:
    """Mark the throats on a panel (invaded: black, not: red dotted; width labels); the invaded count."""
    from porescale.analysis.throat_occupancy import occupancy
    from porescale.plotting import annotate_points

    r = occupancy(out_dir, snapshot=k, run=run)
    seg = scene.throat_segments()
    order = np.argsort(seg[:, 4])  # the occupancy rows are narrowest first
    xs, ys, texts = [], [], []
    for i, t in zip(order, r["throats"]):
        a, b = seg[i, 0:2] * scale, seg[i, 2:4] * scale
        ax.plot([a[0], b[0]], [a[1], b[1]], color="k" if t["invaded"] else "#d62728", lw=1.6 if t["invaded"] else 2.2,
                ls="-" if t["invaded"] else (0, (1.5, 1)), zorder=6, solid_capstyle="butt")
        xs.append(0.5 * (a[0] + b[0]))
        ys.append(0.5 * (a[1] + b[1]))
        texts.append(f"{t['width_um']:.0f} um" + ("" if t["passable_at_dp"] else ", p_e > dp"))
    annotate_points(ax, xs, ys, texts, fontsize=6)
    return sum(t["invaded"] for t in r["throats"])


def _curves(axes, run, out_dir: Path, geo: _Geometry) -> None:
    from porescale.analysis.drainage_report import load
    from porescale.plotting import label_axis, plot_series

    cols, _ = load(out_dir, run=run)
    t, s = cols["time"], cols["S_w"]
    ax = axes[0]
    plot_series(ax, t * 1e3, s, color="k", label="S_w (porous part)")
    ax.set_ylim(min(0.0, float(np.nanmin(s))) - 0.02, 1.02)
    label_axis(ax, x=("t", "ms"), y=("S_w", "-"))
    ax.set_title("wetting saturation of the porous part")
    ax = axes[1]
    pc = cols["p_c_interfaces"]
    ok = pc != 0
    ax.plot(s[ok], pc[ok], ".", ms=2.5, color=COLOURS[1], label="p_c at the continuous interfaces")
    plot_series(ax, s, cols["dp"], color="k", lw=1.0, label="drive p_in - p_out")
    ax.invert_xaxis()
    label_axis(ax, x=("S_w", "-"), y=("pressure", "Pa"))
    ax.set_title("capillary pressure against saturation")
    if geo.micromodel and not geo.mm.is_image:
        from porescale.analysis.throat_occupancy import entry_pressures

        r = entry_pressures(geo.resolved)
        pe = {}
        for th in r["throats"]:  # entry pressure -> the widths that have it
            pe.setdefault(round(th["entry_pressure_Pa"], 6), set()).add(round(th["width_um"]))
        top = 1.12 * max(max(pe), float(np.nanmax(cols["dp"])))
        ax.set_ylim(0.0, top)
        for v in pe:
            ax.axhline(v, color="0.45", lw=0.7, ls=(0, (3, 2)), zorder=1)
        ax.plot([], [], color="0.45", lw=0.7, ls=(0, (3, 2)), label="throat entry pressures p_e, Eq. 29-30")
        # the widths on a right-hand axis, values closer than ~9 pt merged into one tick
        fig = ax.figure
        fig.canvas.draw()
        pa_per_pt = top / max(ax.get_window_extent().height * 72.0 / fig.dpi, 1.0)
        groups: list[list[float]] = []
        for v in sorted(pe):
            if groups and v - groups[-1][-1] < 9.0 * pa_per_pt:
                groups[-1].append(v)
            else:
                groups.append([v])
        ax2 = ax.twinx()
        ax2.set_ylim(ax.get_ylim())
        ax2.grid(False)
        ax2.spines["right"].set_visible(True)
        ax2.set_yticks([float(np.mean(g)) for g in groups])
        ax2.set_yticklabels([", ".join(str(w) for w in sorted(set().union(*(pe[v] for v in g)), reverse=True))
                             for g in groups], fontsize=7)
        label_axis(ax2, y=("throat width at that p_e", "um"))
    ax.legend(loc="lower left", fontsize=7)


def figure(run_path, out_png, snapshots=(-1,), scale: float = 1e3, unit: str | None = None,
           curves: bool = False, throats: bool = False, count: int | None = None) -> Path:
    """Write the figure; ``count`` (instead of ``snapshots``) picks that many snapshots evenly in
    time, the first and the last included.  Returns the path written."""
    from porescale.io import open_run

    run_path = Path(run_path)
    with open_run(run_path) as run:
        return _figure(run, run_path, out_png, snapshots, scale, unit, curves, throats, count)


def _figure(run, run_path: Path, out_png, snapshots, scale, unit, curves, throats, count) -> Path:
    from matplotlib.patches import Patch

    from porescale.plotting import label_axis, new_figure, save

    n = len(run.snapshots)
    if n == 0:
        raise SystemExit(f"error: {run_path} has no snapshots")
    if count:
        times = run.snapshots.times
        want = np.linspace(times[0], times[-1], int(count))
        idx = sorted({int(np.argmin(np.abs(times - w))) for w in want})
    else:
        idx = [k % n for k in snapshots]
    unit = unit or scale_unit(scale)
    geo = _Geometry(run)
    dx = geo.dx
    if dx is None:  # no resolution known: the median nearest-neighbour distance of the first snapshot
        from scipy.spatial import cKDTree

        p0 = np.asarray(run.snapshots[idx[0]]["position"])
        dx = float(np.median(cKDTree(p0).query(p0, k=2)[0][:, 1]))
    if geo.micromodel:
        (x_lo, x_hi), (y_lo, y_hi) = geo.limits(scale)
    else:
        p0 = np.asarray(run.snapshots[idx[0]]["position"]) * scale
        (x_lo, y_lo), (x_hi, y_hi) = p0.min(axis=0) - dx * scale, p0.max(axis=0) + dx * scale
    aspect = (y_hi - y_lo) / max(x_hi - x_lo, 1e-300)
    ncols = 2 if len(idx) > 1 else 1
    rows = int(math.ceil(len(idx) / ncols))
    panel_w = 5.0 if ncols == 2 else 8.0
    panel_h = panel_w * aspect + 0.8
    curve_h = 3.0 if curves else 0.0
    if curves and ncols == 1:  # the curves take a row of two panels
        raise SystemExit("error: --curves needs at least two snapshots")
    fig, axes = new_figure(rows + (1 if curves else 0), ncols, width=panel_w * ncols,
                           height=panel_h * rows + curve_h)
    last_ax = None
    for j, k in enumerate(idx):
        ax = axes[j // ncols, j % ncols]
        s = run.snapshots[k]
        if geo.micromodel:
            geo.draw(ax, scale, labels=(j == 0))
        _particles(ax, s, geo, scale, dx)
        ax.set_xlim(x_lo, x_hi)
        ax.set_ylim(y_lo, y_hi)
        ax.set_aspect("equal")
        ax.grid(False)
        sw = _s_w_at(run, s.time)
        ax.set_title(f"t = {s.time * 1e3:.2f} ms (step {s.step})" + (f", S_w = {sw:.2f}" if sw is not None else ""))
        label_axis(ax, x=("x", unit), y=("y", unit))
        last_ax = (ax, k)
    for j in range(len(idx), rows * ncols):
        axes[j // ncols, j % ncols].set_visible(False)
    if throats and geo.micromodel and not geo.mm.is_image:
        ax, k = last_ax
        n_inv = _throats(ax, run, run_path.parent, k, scale, geo.scene)
        ax.set_title(ax.get_title() + f"\n{n_inv} of {len(geo.scene.throat_segments())} throats invaded "
                                      f"(black: invaded, red dotted: not)")
    present = set()
    for k in idx:
        present |= set(np.unique(np.asarray(run.snapshots[k]["phase"])).tolist())
    handles = [Patch(fc=COLOURS[0], label="wetting (FC-43)" if geo.micromodel else "wetting")] if 0 in present else []
    if 1 in present:
        handles.append(Patch(fc=COLOURS[1], label="non-wetting (water)" if geo.micromodel else "non-wetting"))
    if geo.micromodel:
        handles.append(Patch(fc=SOLID_FACE, ec="k", label="solid (walls, pillars)"))
    elif 2 in present:
        handles.append(Patch(fc=COLOURS[2], label="wall particles"))
    height = fig.get_figheight()
    fig.legend(handles=handles, loc="upper center", ncols=len(handles), fontsize=8, frameon=False)
    fig.get_layout_engine().set(rect=(0.0, 0.0, 1.0, 1.0 - 0.3 / height))  # room for the legend
    if curves:
        _curves(axes[rows], run, run_path.parent, geo)
    out_png = Path(out_png)
    save(fig, out_png)
    return out_png


def _indices(text: str) -> list[int]:
    try:
        return [int(k) for k in text.split(",")]
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a comma-separated list of integers") from None


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("run", help="the run file (OUT/run.h5)")
    ap.add_argument("out_png", help="the figure to write")
    ap.add_argument("--snapshots", type=_indices, default=[-1], help="comma-separated snapshot indices (negative "
                                                                     "from the end)")
    ap.add_argument("--count", type=int, default=None, help="instead of --snapshots: this many snapshots evenly "
                                                            "spaced in time, the first and the last included")
    ap.add_argument("--scale", type=float, default=1e3, help="length scale of the axes: 1 (m), 1e3 (mm), 1e6 (um)")
    ap.add_argument("--curves", action="store_true", help="add S_w(t) and p_c - S_w (a drainage run)")
    ap.add_argument("--throats", action="store_true", help="mark the throats on the last panel (a pillar "
                                                           "micro-model)")
    args = ap.parse_args(argv)
    path = figure(args.run, args.out_png, args.snapshots, args.scale,
                  curves=args.curves, throats=args.throats, count=args.count)
    print(f"wrote: {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
