"""``porescale geometry micromodel``: make or inspect a micro-model geometry (Kunz Sect. 2.1, Fig. 1).

    porescale geometry micromodel --seed 3 --png out/mm.png [--length L --width W --porosity PHI
                                  --radius-min R --radius-max R --min-throat T --dx DX]
    porescale geometry micromodel --from-png mm.png --pixel-size P

prints one line per statistic (pillars, porosity, throat width min / median / max, mean pore
diameter); a bad parameter is one ``error: --name: ...`` line and exit status 2.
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
    m.add_argument("--dx", type=float, default=2.5e-6, help="pixel size of the PNG written [m]")
    m.add_argument("--png", default=None, help="write the geometry as a PNG (solid black)")
    m.add_argument("--from-png", default=None, metavar="PATH", help="inspect this image instead (solid = dark)")
    m.add_argument("--pixel-size", type=float, default=None, help="pixel size of --from-png [m]")
    m.set_defaults(func=cmd_micromodel)


def _flag(field: str) -> str:
    return "--" + {"image": "from-png"}.get(field, field).replace("_", "-")


_FLOAT_ARGS = ("length", "width", "porosity", "radius_min", "radius_max", "min_throat", "dx", "pixel_size")


def cmd_micromodel(args) -> int:
    import math

    from porescale.micromodel import GeometryError, MicroModel, random_micromodel
    from porescale.preflight import check_output_file

    bad = [f"{_flag(f)}: {getattr(args, f)!r} is not a finite number" for f in _FLOAT_ARGS
           if getattr(args, f) is not None and not math.isfinite(getattr(args, f))]
    if bad:
        raise ConfigError(bad)
    if args.png:
        check_output_file(args.png, "--png")  # before the (possibly long) generation
    try:
        if args.from_png is not None:
            if args.pixel_size is None:
                raise GeometryError("pixel_size", "is required with --from-png")
            mm = MicroModel.from_png(args.from_png, args.pixel_size)
        else:
            mm = random_micromodel(seed=args.seed, length=args.length, width=args.width, porosity=args.porosity,
                                   radius_min=args.radius_min, radius_max=args.radius_max,
                                   min_throat=args.min_throat)
        if args.png:
            if not args.dx > 0.0:
                raise GeometryError("dx", f"{args.dx!r} must be a positive pixel size [m]")
            try:
                mm.write_png(args.png, None if mm.is_image else args.dx)
            except OSError as exc:
                raise ConfigError([f"--png: cannot write {args.png} ({exc.strerror or exc})"]) from None
    except GeometryError as exc:
        raise ConfigError([f"{_flag(exc.field)}: {exc.message}"]) from None
    s = mm.stats()
    um = 1e6
    src = f"image {args.from_png}" if mm.is_image else f"random pillars, seed {args.seed}"
    print(f"micromodel: {src}, {mm.length * 1e3:.4g} mm x {mm.width * 1e3:.4g} mm")
    print(f"pillars: {int(s['pillars'])}" + (" (solid regions of the image)" if mm.is_image else ""))
    print(f"porosity: {s['porosity']:.4f}")
    print(f"throat width min: {s['throat_min'] * um:.1f} um")
    print(f"throat width median: {s['throat_median'] * um:.1f} um")
    print(f"throat width max: {s['throat_max'] * um:.1f} um")
    print(f"mean pore diameter: {s['pore_diameter_mean'] * um:.1f} um ({int(s['pores'])} pore bodies)")
    if args.png:
        print(f"wrote: {args.png}")
    return 0
