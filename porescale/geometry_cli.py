"""``porescale geometry micromodel``: make or inspect a micro-model geometry (Kunz Sect. 2.1, Fig. 1).

    porescale geometry micromodel --seed 3 --png out/mm.png [--length L --width W --porosity PHI
                                  --radius-min R --radius-max R --min-throat T --dx DX]
                                  [--mask out/mm_mask.png] [--json out/mm.json]
    porescale geometry micromodel --from-png mm_mask.png --pixel-size P [--png preview.png]
    porescale geometry micromodel --from-json mm.json|kunz2015_reference [--png preview.png]

prints one line per statistic (pillars, porosity, throat width min / median / mean / max, mean and
median pore diameter, a pillar model's pore bodies measured on its image at ``--dx``, and the
narrowest throat of the easiest path from inlet to outlet, whose entry pressure is the smallest
drive that can break through); a bad
parameter is one ``error: --name: ...`` line and exit status 2.

``--png`` writes a preview to look at: the solid (drawn at pixel size ``--dx``) with the top and
bottom walls, the open inflow and outflow ends, the flow direction, a scale bar and the throats
coloured by width.  ``--mask`` writes the bare geometry image (solid black, fluid white, one pixel
= ``--dx``), the input format of ``--from-png`` and of the scene's ``geometry: image``.  ``--json``
writes the pillar layout with the generator's parameters (``porescale.micromodel.layout``), the
input of the scene's ``pillars_file``; ``--from-json`` reads one (a file, or the name of a layout
shipped with porescale: ``kunz2015_reference``).
"""

from __future__ import annotations

import argparse

from porescale.errors import ConfigError


def add_parser(sub) -> None:
    g = sub.add_parser("geometry", help="make or inspect a porous geometry")
    gs = g.add_subparsers(dest="geometry", required=True)
    m = gs.add_parser("micromodel", help="random-pillar micro-model (Kunz Fig. 1) or one read from a PNG",
                      formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    m.add_argument("--seed", type=int, default=3, help="random seed")
    m.add_argument("--length", type=float, default=2.5e-3, help="void length along the flow [m]")
    m.add_argument("--width", type=float, default=1.0e-3, help="void width between the walls [m]")
    m.add_argument("--porosity", type=float, default=0.6, help="target porosity")
    m.add_argument("--radius-min", type=float, default=80e-6, help="smallest pillar radius [m]")
    m.add_argument("--radius-max", type=float, default=160e-6, help="largest pillar radius [m]")
    m.add_argument("--min-throat", type=float, default=60e-6, help="smallest gap between pillars / to the walls [m]")
    m.add_argument("--dx", type=float, default=2.5e-6, help="pixel size of the --mask image, of the solid drawn "
                                                            "in the --png preview and of the pore-diameter image "
                                                            "of a pillar model [m]")
    m.add_argument("--png", default=None, help="write a preview figure (walls, flow direction, scale bar, throat "
                                               "widths)")
    m.add_argument("--mask", default=None, help="write the geometry image (solid black, pixel --dx): the input of "
                                                "--from-png and of geometry: image")
    m.add_argument("--json", default=None, help="write the pillar layout (JSON, lengths in m, with the generator's "
                                                "parameters): the input of the scene's pillars_file")
    m.add_argument("--from-png", default=None, metavar="PATH", help="inspect this image instead (solid = dark)")
    m.add_argument("--from-json", default=None, metavar="PATH", help="inspect this pillar layout instead (a file or "
                                                                     "a shipped layout: kunz2015_reference)")
    m.add_argument("--pixel-size", type=float, default=None, help="pixel size of --from-png [m]")
    m.set_defaults(func=cmd_micromodel)


def _flag(field: str) -> str:
    return "--" + {"image": "from-png", "pillars_file": "from-json"}.get(field, field).replace("_", "-")


_FLOAT_ARGS = ("length", "width", "porosity", "radius_min", "radius_max", "min_throat", "dx", "pixel_size")


def _source(args) -> str:
    return f"pillar layout {args.from_json}" if args.from_json else f"random pillars, seed {args.seed}"


def cmd_micromodel(args) -> int:
    import math

    from porescale.micromodel import GeometryError, MicroModel, random_micromodel
    from porescale.preflight import check_output_file

    bad = [f"{_flag(f)}: {getattr(args, f)!r} is not a finite number" for f in _FLOAT_ARGS
           if getattr(args, f) is not None and not math.isfinite(getattr(args, f))]
    if bad:
        raise ConfigError(bad)
    for flag, path in (("--png", args.png), ("--mask", args.mask), ("--json", args.json)):
        if path:
            check_output_file(path, flag)  # before the (possibly long) generation
    try:
        if args.from_png is not None and args.from_json is not None:
            raise GeometryError("from_json", "give --from-png or --from-json, not both")
        if args.from_json is not None:
            from porescale.micromodel import load_layout, resolve_layout

            mm = load_layout(resolve_layout(args.from_json))
        elif args.from_png is not None:
            if args.pixel_size is None:
                raise GeometryError("pixel_size", "is required with --from-png")
            mm = MicroModel.from_png(args.from_png, args.pixel_size)
            if args.json:
                raise GeometryError("json", "an image has no pillar layout to write")
        else:
            mm = random_micromodel(seed=args.seed, length=args.length, width=args.width, porosity=args.porosity,
                                   radius_min=args.radius_min, radius_max=args.radius_max,
                                   min_throat=args.min_throat)
        if args.png or args.mask or not mm.is_image:
            if not args.dx > 0.0:
                raise GeometryError("dx", f"{args.dx!r} must be a positive pixel size [m]")
        if args.mask:
            try:
                mm.write_png(args.mask, None if mm.is_image else args.dx)
            except OSError as exc:
                raise ConfigError([f"--mask: cannot write {args.mask} ({exc.strerror or exc})"]) from None
        if args.json:
            from porescale.micromodel import write_layout

            try:
                write_layout(mm, args.json, name=_source(args))
            except OSError as exc:
                raise ConfigError([f"--json: cannot write {args.json} ({exc.strerror or exc})"]) from None
    except GeometryError as exc:
        raise ConfigError([f"{_flag(exc.field)}: {exc.message}"]) from None
    s = mm.stats(None if mm.is_image else args.dx)
    um = 1e6
    src = f"image {args.from_png}" if mm.is_image else _source(args)
    if args.png:
        try:
            write_preview(mm, args.png, None if mm.is_image else args.dx, title=src, stats=s)
        except OSError as exc:
            raise ConfigError([f"--png: cannot write {args.png} ({exc.strerror or exc})"]) from None
    print(f"micromodel: {src}, {mm.length * 1e3:.4g} mm x {mm.width * 1e3:.4g} mm")
    print(f"pillars: {int(s['pillars'])}" + (" (solid regions of the image)" if mm.is_image else ""))
    print(f"porosity: {s['porosity']:.4f}")
    print(f"throat width min: {s['throat_min'] * um:.1f} um")
    print(f"throat width median: {s['throat_median'] * um:.1f} um")
    print(f"throat width mean: {s['throat_mean'] * um:.1f} um")
    print(f"throat width max: {s['throat_max'] * um:.1f} um ({int(s['throats'])} throats)")
    print(f"mean pore diameter: {s['pore_diameter_mean'] * um:.1f} um ({int(s['pores'])} pore bodies)")
    print(f"median pore diameter: {s['pore_diameter_median'] * um:.1f} um")
    print(f"easiest path inlet to outlet, narrowest throat: {s['breakthrough_width'] * um:.1f} um")
    for path in (args.png, args.mask, args.json):
        if path:
            print(f"wrote: {path}")
    return 0


def _nice_length(span: float) -> float:
    """A round length (1, 2 or 5 times a power of ten) of about a fifth of ``span``."""
    import math

    raw = span / 5.0
    e = 10.0 ** math.floor(math.log10(raw))
    return min((m * e for m in (1.0, 2.0, 5.0, 10.0)), key=lambda v: abs(v - raw))


def write_preview(mm, path, dx: float | None, title: str = "", stats: dict | None = None):
    """A figure of the micro-model ``mm`` to look at (``--png``): the solid at pixel ``dx`` (a mask
    model: its own pixels), the top and bottom walls, the open ends with the flow direction
    (+x), a scale bar and, for a pillar model, the throats (``MicroModel.throat_segments``)
    coloured by width; axes in mm."""
    import numpy as np
    from matplotlib.colors import ListedColormap
    from matplotlib.patches import Rectangle

    from porescale.plotting import annotate_points, label_axis, new_figure, save

    s = 1e3  # mm
    mask = mm.mask if dx is None else mm.to_mask(dx)
    L, W = mm.length * s, mm.width * s
    band = 0.06 * W
    width_in = 9.0
    fig, axes = new_figure(1, 1, width=width_in, height=max(2.5, width_in * (W + 6.6 * band) / L * 0.72 + 1.3))
    ax = axes[0, 0]
    ax.grid(False)
    solid = "#8c8c8c"
    ax.imshow(np.ma.masked_where(~mask, np.ones(mask.shape)), extent=(0.0, L, 0.0, W), origin="upper",
              cmap=ListedColormap([solid]), interpolation="nearest", zorder=1)
    for y0 in (-band, W):
        ax.add_patch(Rectangle((0.0, y0), L, band, fc=solid, ec="none", zorder=1))
    ax.plot([0, L], [0, 0], "k", lw=0.8)
    ax.plot([0, L], [W, W], "k", lw=0.8)
    ax.text(0.5 * L, -0.5 * band, "wall", ha="center", va="center", fontsize=7, color="white")
    ax.text(0.5 * L, W + 0.5 * band, "wall", ha="center", va="center", fontsize=7, color="white")
    for x, lab, ha in ((0.0, "inflow end (open)", "left"), (L, "outflow end (open)", "right")):
        ax.plot([x, x], [0, W], color="k", lw=0.9, ls=(0, (4, 2)))
        ax.text(x, W + 1.2 * band, lab, ha=ha, va="bottom", fontsize=7)
    ax.annotate("", xy=(0.62 * L, W + 1.9 * band), xytext=(0.38 * L, W + 1.9 * band),
                arrowprops={"arrowstyle": "-|>", "color": "k", "lw": 1.2})
    ax.text(0.5 * L, W + 2.1 * band, "flow", ha="center", va="bottom", fontsize=7)
    bar = _nice_length(L)  # scale bar, below the bottom wall
    x0, y0 = 0.0, -2.2 * band
    ax.plot([x0, x0 + bar], [y0, y0], "k", lw=2.5, solid_capstyle="butt")
    ax.text(x0 + 0.5 * bar, y0 - 0.3 * band, f"{bar * 1e3:g} um" if bar < 1 else f"{bar:g} mm", ha="center",
            va="top", fontsize=7)
    if not mm.is_image and mm.n_pillars:
        import matplotlib as mpl

        seg = mm.throat_segments()
        b_um = seg[:, 4] * 1e6
        norm = mpl.colors.Normalize(vmin=float(b_um.min()), vmax=float(b_um.max()))
        cmap = mpl.colormaps["viridis"]
        for row, b in zip(seg, b_um):
            ax.plot([row[0] * s, row[2] * s], [row[1] * s, row[3] * s], color=cmap(norm(b)), lw=2.0,
                    solid_capstyle="butt", zorder=3)
        cb = fig.colorbar(mpl.cm.ScalarMappable(norm=norm, cmap=cmap), ax=ax, shrink=0.8, pad=0.01)
        cb.set_label("throat width [um]")
        if len(seg) <= 25:  # few enough to label each
            mid = 0.5 * (seg[:, 0:2] + seg[:, 2:4]) * s
            annotate_points(ax, mid[:, 0], mid[:, 1], [f"{b:.0f}" for b in b_um], fontsize=6)
    ax.set_xlim(-0.02 * L, 1.02 * L)
    ax.set_ylim(-3.2 * band, W + 3.4 * band)
    ax.set_aspect("equal")
    label_axis(ax, x=("x", "mm"), y=("y", "mm"))
    st = stats or mm.stats()
    um = 1e6
    ax.set_title(f"{title}: {int(st['pillars'])} pillars, porosity {st['porosity']:.3f}\nthroats "
                 f"{st['throat_min'] * um:.0f} / {st['throat_median'] * um:.0f} / {st['throat_max'] * um:.0f} um "
                 f"(min / median / max), mean pore diameter {st['pore_diameter_mean'] * um:.0f} um")
    save(fig, path)
