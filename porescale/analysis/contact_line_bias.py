"""Near-wall bias of the contact angle the CLF sees (MODELS-REFERENCE 7.5), on a straight
interface meeting the flat bottom wall of the ``wall_drop`` box at a known angle.

    python -m porescale.analysis.contact_line_bias [--across 20] [--offsets 4] [--caps] [--rows THETA]

For each angle and each estimate (``local``: the fluid-only colour normals; ``wall_colour``: the
Young-consistent wall colours of ``clf``) it prints the delta_wns-weighted angle of the
contact-line particles next to the bottom wall, averaged over ``offsets`` sub-spacing positions of
the contact point (the lattice aliasing of one position is a few degrees), its range, and the
integral of delta_wns (one per contact point).  No time step is taken.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np

from porescale.particles import Phase

WALL_DROP = Path(__file__).resolve().parents[2] / "configs" / "two_phase" / "wall_drop.yaml"


def straight_interface(theta_deg: float, mode: str, theta0: float | None = None, across: int = 20,
                       offsets: int = 4, overrides: tuple[str, ...] = ()) -> np.ndarray:
    """Rows (estimated angle [deg], integral of delta_wns, net CLF force along +x [N/m], net CSF
    force along +x [N/m]) per offset for a straight interface through (x0, 0) at ``theta_deg``
    through w (w on the left), sigma = 1 N/m.  The forces are summed over the fluid particles less
    than 0.3 m (12 dx at 20 across, about 3 support radii) above the bottom wall.  A straight
    interface has no curvature, so the exact CSF force is zero: the CSF column is the spurious line
    force of the curvature next to the wall (docs/models.md, "Contact-line force")."""
    from porescale.config import load_config
    from porescale.engine import Simulation

    theta0 = theta_deg if theta0 is None else theta0
    sim = Simulation(load_config(WALL_DROP, [f"scene.params.theta0={theta0}", f"models.params.clf.angle={mode}",
                                             f"scene.params.particles_across={across}", "scene.params.box=[1.5,0.8]",
                                             *overrides]),
                     out_dir=None)
    p = sim.particles
    f = p.phase != Phase.SOLID
    a = math.radians(theta_deg)
    nw = np.array([math.sin(a), math.cos(a)])
    clf = sim.selected("contact_line")[0]
    csf = sim.selected("surface_tension")[0]
    out = []
    for k in range(offsets):
        x0 = np.array([0.75 + k * sim.dx / offsets, 0.0])
        p.phase[f] = np.where((p.position[f] - x0) @ nw < 0.0, Phase.WETTING, Phase.NONWETTING)
        sim.update_pairs()
        acc = np.zeros((p.count, 2))
        clf.add_acceleration(sim, acc)
        c, d = clf.contact_state(sim)
        m = (d > 0) & (p.position[:, 1] < 0.3)
        cbar = np.sum(c[m] * d[m]) / np.sum(d[m])
        fx = float(np.sum(acc[m, 0] * p.density[m] * p.volume[m]))
        acc_s = np.zeros((p.count, 2))
        csf.add_acceleration(sim, acc_s)
        ms = p.real_fluid_mask & (p.position[:, 1] < 0.3)
        fs = float(np.sum(acc_s[ms, 0] * p.density[ms] * p.volume[ms]))
        out.append((math.degrees(math.acos(cbar)), float(np.sum(d[m]) * sim.dx ** 2), fx, fs))
    return np.array(out)


def lattice_cap_line_force(theta0: float, mode: str, across: int = 20,
                           overrides: tuple[str, ...] = ()) -> tuple[float, float, float]:
    """(CSF, CLF, continuum CSF) x-force [N/m] around the right contact line of the ``wall_drop``
    initial cap of theta0 (a drop of w up to 90 deg, of n above), sigma = 1 N/m: sums over the
    fluid particles right of the centre and less than 0.3 r above the wall (r: cap radius).  The
    continuum CSF over that arc is -sigma (min(1, cos a + 0.3) - cos a), a = the angle through the
    drop (the CLF force of the exact cap at theta0 is zero)."""
    from porescale.builtin.scenes.wetting_common import cap_radius
    from porescale.config import load_config
    from porescale.engine import Simulation

    phase = "w" if theta0 <= 90.0 else "n"
    sim = Simulation(load_config(WALL_DROP, [f"scene.params.theta0={theta0}", f"scene.params.drop_phase={phase}",
                                             f"models.params.clf.angle={mode}",
                                             f"scene.params.particles_across={across}", *overrides]), out_dir=None)
    sim.update_pairs()
    p = sim.particles
    a = sim.scene.drop_angle(theta0)
    r = cap_radius(sim.scene.area(), a)
    acc_s = np.zeros((p.count, 2))
    acc_c = np.zeros((p.count, 2))
    sim.selected("surface_tension")[0].add_acceleration(sim, acc_s)
    sim.selected("contact_line")[0].add_acceleration(sim, acc_c)
    m = p.real_fluid_mask & (p.position[:, 0] > 0.5 * sim.scene.box_size()[0]) & (p.position[:, 1] < 0.3 * r)
    mv = p.density[m] * p.volume[m]
    exact = -(min(1.0, math.cos(a) + 0.3) - math.cos(a))
    return float(np.sum(acc_s[m, 0] * mv)), float(np.sum(acc_c[m, 0] * mv)), exact


def near_wall_rows(theta_deg: float, across: int = 20, rows: int = 6) -> list[tuple[int, float, float, float, float]]:
    """Per lattice row above the bottom wall, for the straight interface through (0.75, 0) at
    ``theta_deg`` with the fluid-only normals (``local``): (row, smallest and largest unit-normal
    angle to the wall normal over the valid particles, |n|-weighted mean curvature kappa dx, CSF
    x-force of the row [N/m])."""
    from porescale.config import load_config
    from porescale.engine import Simulation

    sim = Simulation(load_config(WALL_DROP, [f"scene.params.theta0={theta_deg}", "models.params.clf.angle=local",
                                             f"scene.params.particles_across={across}", "scene.params.box=[1.5,0.8]"]),
                     out_dir=None)
    p = sim.particles
    f = p.phase != Phase.SOLID
    a = math.radians(theta_deg)
    nw = np.array([math.sin(a), math.cos(a)])
    p.phase[f] = np.where((p.position[f] - np.array([0.75, 0.0])) @ nw < 0.0, Phase.WETTING, Phase.NONWETTING)
    sim.update_pairs()
    st = sim.selected("surface_tension")[0]
    normal, valid, unit, kappa = st.interface_state(sim)
    acc = np.zeros((p.count, 2))
    st.add_acceleration(sim, acc)
    row = np.round(p.position[:, 1] / sim.dx - 0.5).astype(int)
    base = p.real_fluid_mask & valid & (np.abs(p.position[:, 0] - 0.75) < 0.5)
    out = []
    for r in range(rows):
        m = base & (row == r)
        wgt = np.hypot(normal[m, 0], normal[m, 1])
        ang = np.degrees(np.arccos(np.clip(unit[m, 1], -1.0, 1.0)))
        out.append((r, float(ang.min()), float(ang.max()), float(np.sum(kappa[m] * wgt) / np.sum(wgt) * sim.dx),
                    float(np.sum(acc[m, 0] * p.density[m] * p.volume[m]))))
    return out


def main(argv=None) -> None:  # pragma: no cover - CLI
    ap = argparse.ArgumentParser(prog="python -m porescale.analysis.contact_line_bias", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--across", type=int, default=20, help="particles across the drop diameter 2R (default 20)")
    ap.add_argument("--offsets", type=int, default=4,
                    help="sub-spacing positions of the contact point averaged over (default 4)")
    ap.add_argument("--caps", action="store_true", help="the line force on the wall_drop initial caps instead")
    ap.add_argument("--rows", type=float, default=None, metavar="THETA",
                    help="per-row normals, curvature and CSF force next to the wall (fluid-only normals)")
    args = ap.parse_args(argv)
    if args.across < 4 or args.offsets < 1:
        ap.error(f"--across {args.across} / --offsets {args.offsets}: need --across >= 4 and --offsets >= 1")
    if args.rows is not None:
        print("| row above the wall | normal angle, min .. max [deg] | mean kappa dx | CSF x-force [N/m] |")
        print("|---|---|---|---|")
        for r, lo, hi, k, fx in near_wall_rows(args.rows, across=args.across):
            print(f"| {r} | {lo:.1f} .. {hi:.1f} | {k:+.4f} | {fx:+.4f} |")
        return
    if args.caps:
        print("| theta0 [deg] | CSF + CLF - continuum, local | wall_colour, fluid-only CSF | wall_colour (reference) |")
        print("|---|---|---|---|")
        for th in (30.0, 45.0, 90.0, 120.0, 150.0):
            cells = []
            for mode, ov in (("local", ()), ("wall_colour", ("models.params.csf.contact_line_normals=false",)),
                             ("wall_colour", ())):
                fs, fc, ex = lattice_cap_line_force(th, mode, across=args.across, overrides=ov)
                cells.append(f"{fs + fc - ex:+.3f}")
            print(f"| {th:.0f} | " + " | ".join(cells) + " |")
        return
    print("| true angle [deg] | local: mean (range) | wall_colour: mean (range) | integral of delta_wns "
          "| CSF line force [sigma]: local / wall_colour |")
    print("|---|---|---|---|---|")
    for th in (30.0, 45.0, 60.0, 90.0, 120.0, 150.0):
        cells = []
        dsum = []
        fcsf = []
        for mode in ("local", "wall_colour"):
            r = straight_interface(th, mode, across=args.across, offsets=args.offsets)
            cells.append(f"{r[:, 0].mean():.1f} ({r[:, 0].min():.1f} .. {r[:, 0].max():.1f})")
            dsum += list(r[:, 1])
            fcsf.append(f"{r[:, 3].mean():+.3f}")
        print(f"| {th:.0f} | {cells[0]} | {cells[1]} | {min(dsum):.3f} .. {max(dsum):.3f} | {' / '.join(fcsf)} |")


if __name__ == "__main__":  # pragma: no cover
    main()
