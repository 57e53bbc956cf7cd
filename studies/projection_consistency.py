"""How far the velocity field of the pressure projection is from conserving volume in the
micro-model (quoted in docs/validation/32-single-phase-flux.md, "Where the gap comes from").

    PYTHONPATH=. .venv/bin/python studies/projection_consistency.py profile RUN_FOLDER [--snapshot K]
    PYTHONPATH=. .venv/bin/python studies/projection_consistency.py residual ACROSS STEPS [--passes P]
        [--exact | --adjoint] [--set KEY=VALUE ...]
    PYTHONPATH=. .venv/bin/python studies/projection_consistency.py hydrostatic STEP [STEP ...] [--set KEY=VALUE ...]

``profile``: the volume flux of the velocity field through 15 slabs along x, sum_i V_i u_i / dx_slab
over the real fluid particles of each slab (V_i = dx^2; ghosts and walls left out), divided by its
mean over the first four slabs (the inflow channel).  An incompressible velocity field has the
same flux through every slab; the particle counts per slab beside it, and the mean pressure of
the first layer of particles at the inlet plane (x < dx).

``residual``: ``configs/kunz2015/single_phase_flux.yaml`` at ACROSS spacings with the ``df`` scheme,
STEPS steps from rest; then one more predictor v* and P projections of it on the same pairs
(the first is the scheme's own).  Printed per pass: the rms of the Eq. 19 divergence x dt over the
fluid rows (a relative volume change per step), split into rows with a wall neighbour and the
others, and the slab flux profile.  ``--exact``: one exact projection instead, the system
D (dt G p) = -D v* assembled from the divergence D and the pressure force G themselves (fluid rows;
the wall rows of the PPE kept) and solved by sparse LU, small runs only.  ``--adjoint``: one
exact projection with an adjoint pair instead, the plain kernel gradient in both the divergence
(difference form, walls at rest) and the pressure force (Eq. 6 sum form), the wall particles next
to the fluid as pressure unknowns whose rows are their own no-flux condition D_W(v) = 0; the open
planes' ghosts as in the run (velocity copied, pressure 2 p_w - p), which breaks the adjointness
there.

``--alpha A`` (``residual``), and ``run --alpha A ARGS``, a ``porescale run ARGS`` in this process:
the exact projection's stabilisation (``STABILISATION`` of porescale/projection/exact.py) for that
call.

``hydrostatic``: the hydrostatic box at 16 across, stepped in-process; the largest and mean fluid
speed after each listed step.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

CONFIG = ROOT / "configs" / "kunz2015" / "single_phase_flux.yaml"
SLABS = 15


def slab_flux(x: np.ndarray, u: np.ndarray, length: float) -> np.ndarray:
    """Flux sum u / slab width of each of SLABS slabs over [0, length], over the inflow channel's."""
    e = np.linspace(0.0, length, SLABS + 1)
    q = np.array([u[(x >= a) & (x < b)].sum() / (b - a) for a, b in zip(e[:-1], e[1:])])
    return q / q[:4].mean()


def profile(a) -> None:
    from porescale.io import open_run

    with open_run(Path(a.run) / "run.h5") as run:
        s = run.snapshots[a.snapshot]
        real = (s.phase < 2) & (s.fields["ghost_of"] < 0)
        x, u = s.position[real, 0], s.velocity[real, 0]
        length = float(x.max())
        q = slab_flux(x, u, length)
        e = np.linspace(0.0, length, SLABS + 1)
        n = [int(((x >= lo) & (x < hi)).sum()) for lo, hi in zip(e[:-1], e[1:])]
        print(f"{a.run}: snapshot at t = {s.time * 1e3:.3f} ms, step {s.step}")
        print("slab flux / inflow channel:", " ".join(f"{v:.2f}" for v in q))
        print("particles per slab:        ", " ".join(str(v) for v in n))
        from porescale.analysis.phase_snapshots import _Geometry

        dx = _Geometry(run).dx
        first = x < dx
        print(f"pressure of the first layer at the inlet (x < dx = {dx:.3g} m): {s.pressure[real][first].mean():.1f} Pa "
              f"({int(first.sum())} particles)")


def _operators(sim, proj):
    """(full, divergence): ghost velocities from their sources, and the projection's Eq. 19."""
    p = sim.particles
    ghost = p.is_ghost

    def full(v):
        vv = v.copy()
        if ghost.any():
            vv[ghost] = vv[p.ghost_of[ghost]]
        return vv

    return full, lambda v: proj.divergence(sim, full(v))


def _report(tag, sim, div, v, near):
    p = sim.particles
    f = p.real_fluid_mask
    d = div(v) * sim.dt
    x = p.position[:, 0]
    q = slab_flux(x[f], v[f, 0], float(x[f].max()))
    print(f"{tag:9s} rms div*dt {np.sqrt(np.mean(d[f] ** 2)):.3g} (rows next to a wall "
          f"{np.sqrt(np.mean(d[near] ** 2)):.3g}, others {np.sqrt(np.mean(d[f & ~near] ** 2)):.3g}); "
          "slab flux:", " ".join(f"{w:.2f}" for w in q))


def _exact(sim, proj, v_star):
    """v* + dt G p with D(v* + dt G p) = 0 on the fluid rows, by sparse LU (module docstring)."""
    import scipy.sparse as sp
    import scipy.sparse.linalg as sla

    from porescale.particles import Phase
    from porescale.projection.boundary_terms import PPETerms

    p = sim.particles
    n, dt = p.count, sim.dt
    f, solid, ghost = p.real_fluid_mask, p.phase == Phase.SOLID, p.is_ghost
    sim.fields["v_star"] = v_star
    terms = PPETerms.default(p, ghost)
    for b in sim.selected("boundary"):
        b.ppe_terms(sim, terms)
    system = proj._system(sim, terms)
    rows = system.rows
    nr = rows.size
    pos_of = np.full(n, -1, dtype=np.int64)
    pos_of[rows] = np.arange(nr)
    # the matrices of the operators, from their probes: D v and G p are linear in v and p
    cols = np.arange(nr)
    gi = np.flatnonzero(ghost)
    h = sim.open_boundary_handler
    ga, gb, th = h.ghost_a[gi], h.ghost_b[gi], h.ghost_theta[gi]
    qr = np.r_[rows, gi, gi]
    qc = np.r_[cols, pos_of[ga], pos_of[gb]]
    qv = np.r_[np.ones(nr), -(1.0 - th), -th]
    ok = qc >= 0
    Q = sp.csr_matrix((qv[ok], (qr[ok], qc[ok])), shape=(n, nr))  # all pressures from the unknowns
    c = np.zeros(n)
    c[gi] = 2.0 * h.ghost_pw[gi]
    full, div = _operators(sim, proj)

    def correction(pressure):
        acc = proj.pressure_acceleration(sim, pressure)
        dv = np.zeros((n, 2))
        dv[f] = dt * acc[f]
        return dv

    # columns of D(dt G Q e_k): a dense probe per unknown is affordable at 30 across only
    m_f = np.empty((nr, nr))
    base = div(correction(np.zeros(n)))
    for k in range(nr):
        e = np.zeros(nr)
        e[k] = 1.0
        m_f[:, k] = (div(correction(Q @ e)) - base)[rows]
    fluid_rows = ~solid[rows]
    a_sys = system.matrix.tocsr()
    rhs_sys = system.rhs(np.zeros(n))
    b_f = -(div(v_star) + div(correction(c)))[rows]
    mat = sp.vstack([sp.csr_matrix(m_f[fluid_rows]), a_sys[np.flatnonzero(~fluid_rows)]]).tocsc()
    rhs = np.r_[b_f[fluid_rows], rhs_sys[~fluid_rows]]
    x = sla.spsolve(mat, rhs)
    pressure = Q @ x + c
    v = v_star.copy()
    v[f] += correction(pressure)[f]
    return v


def _adjoint(sim, v_star):
    """The ``--adjoint`` projection of v* (module docstring), by sparse LU."""
    import scipy.sparse as sp
    import scipy.sparse.linalg as sla

    from porescale.particles import Phase

    p = sim.particles
    n, dt = p.count, sim.dt
    f, solid, ghost = p.real_fluid_mask, p.phase == Phase.SOLID, p.is_ghost
    pr = sim.pairs
    ri, cj = np.repeat(np.arange(n), np.diff(pr.ptr)), pr.idx
    g = np.asarray(pr.grad_w)
    V, rho = p.volume, p.density
    wall = np.zeros(n, dtype=bool)
    wall[cj[f[ri] & solid[cj]]] = True
    unk = np.flatnonzero(f | wall)
    pos_of = np.full(n, -1, dtype=np.int64)
    pos_of[unk] = np.arange(unk.size)
    gi, fi = np.flatnonzero(ghost), np.flatnonzero(f)
    h = sim.open_boundary_handler
    ga, gb, th = h.ghost_a[gi], h.ghost_b[gi], h.ghost_theta[gi]
    qr, qc = np.r_[unk, gi, gi], np.r_[np.arange(unk.size), pos_of[ga], pos_of[gb]]
    qv = np.r_[np.ones(unk.size), -(1.0 - th), -th]
    ok = qc >= 0
    Q = sp.csr_matrix((qv[ok], (qr[ok], qc[ok])), shape=(n, unk.size))
    c = np.zeros(n)
    c[gi] = 2.0 * h.ghost_pw[gi]
    T = sp.csr_matrix((np.ones(fi.size + gi.size), (np.r_[fi, gi], np.r_[fi, p.ghost_of[gi]])), shape=(n, n))
    md, mg = (f | wall)[ri], f[ri]
    D = [sp.csr_matrix((np.r_[V[cj[md]] * g[md, k], -V[cj[md]] * g[md, k]], (np.r_[ri[md], ri[md]], np.r_[cj[md], ri[md]])),
                       shape=(n, n)) for k in (0, 1)]
    G = [sp.csr_matrix((np.r_[V[cj[mg]] * g[mg, k], V[cj[mg]] * g[mg, k]] / np.r_[rho[ri[mg]], rho[ri[mg]]],
                        (np.r_[ri[mg], ri[mg]], np.r_[cj[mg], ri[mg]])), shape=(n, n)) for k in (0, 1)]
    vs = v_star.copy()
    vs[~f] = 0.0
    mat = dt * sum(D[k][unk] @ T @ G[k] @ Q for k in (0, 1))
    rhs = sum(D[k][unk] @ (T @ vs[:, k]) for k in (0, 1)) - dt * sum(D[k][unk] @ (T @ (G[k] @ c)) for k in (0, 1))
    x = sla.spsolve(mat.tocsc(), rhs)
    pressure = Q @ x + c
    v = v_star.copy()
    v[f] -= dt * np.c_[G[0] @ pressure, G[1] @ pressure][f]
    speed = np.hypot(v[:, 0], v[:, 1])
    speed[~f] = 0.0
    i = int(np.argmax(speed))
    ghosts_of_i = int(np.sum(ghost[cj[ri == i]]))
    print(f"adjoint: {unk.size} unknowns ({int(wall.sum())} wall particles), {mat.nnz} nonzeros; "
          f"largest speed {speed[i]:.3g} m/s at x = {p.position[i, 0]:.4g} m ({ghosts_of_i} ghost neighbours; "
          f"v*: {np.hypot(v_star[f, 0], v_star[f, 1]).max():.3g} m/s)")
    return v


def residual(a) -> None:
    from porescale.config import load_config
    from porescale.engine import Simulation
    from porescale.particles import Phase

    ov = [f"scene.params.particles_across={a.across}", "models.scheme=df", "models.params.dfdi=null",
          "models.params.pyamg_bicgstab.fallback=direct"] + list(a.set or [])
    sim = Simulation(load_config(CONFIG, ov), out_dir=None)
    for _ in range(a.steps):
        sim.step()
    proj = sim.scheme.projection
    p = sim.particles
    solid = p.phase == Phase.SOLID
    rowsof = np.repeat(np.arange(p.count), np.diff(sim.pairs.ptr))
    near = np.zeros(p.count, dtype=bool)
    near[rowsof[solid[sim.pairs.idx]]] = True
    near &= p.real_fluid_mask
    full, div = _operators(sim, proj)
    v_star = sim.scheme.predictor.velocity(sim, sim.dt)
    print(f"{a.across} across, after {a.steps} steps: dt = {sim.dt:.3g} s, {int(p.real_fluid_mask.sum())} fluid "
          f"particles, {int(near.sum())} of them next to a wall")
    _report("v*", sim, div, v_star, near)
    if a.exact:
        _report("exact", sim, div, _exact(sim, proj, full(v_star)), near)
        return
    if a.adjoint:
        _report("adjoint", sim, div, _adjoint(sim, full(v_star)), near)
        return
    v = full(v_star)
    for k in range(a.passes):
        proj.project(sim, v, sim.dt)
        v = full(p.velocity)
        _report(f"pass {k + 1}", sim, div, v, near)


def hydrostatic(a) -> None:
    """The closed hydrostatic box (configs/kunz2015/hydrostatic.yaml, 16 across) with the --set
    overrides: the largest and the mean fluid speed after the steps listed."""
    from porescale.config import load_config
    from porescale.engine import Simulation

    cfg = ROOT / "configs" / "kunz2015" / "hydrostatic.yaml"
    sim = Simulation(load_config(cfg, ["scene.params.particles_across=16"] + list(a.set or [])), out_dir=None)
    g_dt = None
    for k in range(1, max(a.steps) + 1):
        sim.step()
        g_dt = g_dt or float(np.linalg.norm(sim.setup.gravity)) * sim.dt
        if k in a.steps:
            p = sim.particles
            f = p.real_fluid_mask
            speed = np.hypot(p.velocity[f, 0], p.velocity[f, 1])
            i = int(np.argmax(speed))
            print(f"step {k}: max |v| {speed[i]:.3g} m/s at {p.position[f][i]} m, mean |v| {speed.mean():.3g} m/s "
                  f"(g dt of the first step {g_dt:.3g} m/s)")


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="what", required=True)
    a1 = sub.add_parser("profile")
    a1.add_argument("run")
    a1.add_argument("--snapshot", type=int, default=-1)
    a2 = sub.add_parser("residual")
    a2.add_argument("across", type=int)
    a2.add_argument("steps", type=int)
    a2.add_argument("--passes", type=int, default=1)
    a2.add_argument("--exact", action="store_true")
    a2.add_argument("--adjoint", action="store_true")
    a2.add_argument("--set", action="append", metavar="KEY=VALUE")
    a2.add_argument("--alpha", type=float, help="the exact projection's STABILISATION for this call")
    a4 = sub.add_parser("run", help="porescale run with the exact projection's STABILISATION set")
    a4.add_argument("--alpha", type=float, required=True)
    a4.add_argument("args", nargs=argparse.REMAINDER, help="the arguments of porescale run")
    a3 = sub.add_parser("hydrostatic")
    a3.add_argument("steps", type=int, nargs="+")
    a3.add_argument("--set", action="append", metavar="KEY=VALUE")
    a = ap.parse_args(argv)
    if getattr(a, "alpha", None) is not None:
        import porescale.projection.exact as exact

        exact.STABILISATION = a.alpha
    if a.what == "run":
        from porescale.cli import main as porescale_main

        return porescale_main(["run"] + a.args)
    {"profile": profile, "residual": residual, "hydrostatic": hydrostatic}[a.what](a)


if __name__ == "__main__":
    main()
