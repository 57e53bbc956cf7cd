"""Pressure-solver checks on small assembled PPE systems (Kunz Eq. 18 via ``porescale.projection.ppe_matrix``).

The test matrix: particles on a square lattice jittered by +-0.25 dx, h = 2.1 dx, Wendland C2,
per-particle volumes V_j varied by +-20 % (so A is non-symmetric, as the corrected PPE of the
paper is), an m x m block of unknowns (m = 14, 196 unknowns) surrounded by 5 layers of fixed
particles (5 dx > 2h: every unknown sees only unknowns and fixed particles).  Solvers are built
with ``tol = 1e-10`` where their ``Params`` has a ``tol`` field, otherwise with their defaults.
"""

from __future__ import annotations

import math

import numpy as np

from porescale.interfaces import SolveResult

M = 14
LAYERS = 5
TOL = 1e-10


def _system(closed: bool = False, p_fixed_fn=None, seed: int = 3, perturb: float = 0.0):
    from porescale.builtin.kernels.standard import WendlandC2
    from porescale.geometry import jittered, square_lattice
    from porescale.neighbours import build_neighbours
    from porescale.pairs import PairCache
    from porescale.projection.ppe_matrix import assemble_ppe

    side = M + 2 * LAYERS
    dx = 1.0
    lat = square_lattice((0.0, 0.0), (side * dx, side * dx), dx)
    pts = jittered(lat, dx, 0.25, seed)
    h = 2.1 * dx
    k = WendlandC2()
    lo, hi = (-dx, -dx), ((side + 1) * dx, (side + 1) * dx)
    nl = build_neighbours(pts, k.support_radius(h), lo, hi, (False, False))
    pc = PairCache.build(pts, nl, k, h, lo, hi, (False, False))
    rng = np.random.default_rng(seed)
    vol = dx * dx * (1.0 + 0.2 * rng.uniform(-1.0, 1.0, len(pts)) + perturb * rng.uniform(-1.0, 1.0, len(pts)))
    edge = np.min(np.minimum(lat, side * dx - lat), axis=1)
    unknown = np.ones(len(pts), bool) if closed else edge > LAYERS * dx
    p_fixed = np.zeros(len(pts)) if p_fixed_fn is None else p_fixed_fn(pts)
    system = assemble_ppe(pc, vol, 1000.0, h, unknown=unknown, p_fixed=p_fixed)
    return system, pts


def _solver(cls):
    """The solver with ``tol = TOL`` where its ``Params`` schema has a ``tol`` field, else its defaults."""
    return cls(cls.Params(tol=TOL) if "tol" in cls.Params.model_fields else None)


def _declared_tol(solver) -> float:
    """The residual a converged solve of ``solver`` promises: its declared ``tolerance()``, or TOL
    for a direct solver (None: round-off, far below TOL on these systems)."""
    tol = solver.tolerance()
    return TOL if tol is None else float(tol)


def _smooth(pts):
    x, y = pts[:, 0], pts[:, 1]
    return np.sin(0.4 * x) * np.cos(0.3 * y) + 0.05 * x


def _rel(a, b) -> float:
    nb_ = float(np.linalg.norm(b))
    return float(np.linalg.norm(a - b)) / (nb_ if nb_ > 0 else 1.0)


def _check_result(cls, solver, A, b, res, what: str) -> float:
    """The result has the contract's fields, a finite x, and honest ``residual`` / ``converged``.

    ``residual`` must be ||b - A x|| / ||b|| of the returned x (to 1 % of itself plus 1e-13:
    the difference between a recomputed and a recurrence residual near convergence); when
    ``converged`` is True that residual must be <= 1.01 x the solver's tolerance.  Returns the
    recomputed residual.
    """
    assert isinstance(res, SolveResult), (f"{cls.name}: solve returned a {type(res).__name__}, not the contract's "
                                          f"porescale.interfaces.SolveResult ({what})")
    x = np.asarray(res.x, dtype=np.float64)
    assert x.shape == b.shape, f"{cls.name}: x has shape {x.shape}, expected {b.shape} ({what})"
    assert np.all(np.isfinite(x)), f"{cls.name}: non-finite entries in x ({what})"
    nb_ = float(np.linalg.norm(b))
    true_res = float(np.linalg.norm(b - A @ x)) / nb_ if nb_ > 0 else float(np.linalg.norm(A @ x))
    assert abs(float(res.residual) - true_res) <= 1e-2 * true_res + 1e-13, (
        f"{cls.name}: reports residual {float(res.residual):.3g}, the returned x has {true_res:.3g} ({what})")
    if res.converged:
        tol = _declared_tol(solver)
        assert true_res <= 1.01 * tol, (f"{cls.name}: claims convergence at residual {true_res:.3g} > tol "
                                        f"{tol:.3g} ({what})")
    assert int(res.iterations) >= 0 and float(res.setup_time) >= 0 and float(res.solve_time) >= 0
    return true_res


def check_manufactured_solution(cls) -> None:
    """A x = A x_true with x_true smooth: the solver converges and returns x_true.

    The matrix (196 unknowns, Dirichlet-anchored by zero fixed pressures) has a condition number
    of 21 (2-norm, measured), so a relative residual of 1e-10 bounds the relative error by
    ~2e-9; the bound 1e-6 leaves a wide margin (for solvers whose residual is checked with a
    looser internal norm) and catches any solver that stops early or solves
    a different system.  Also: the zero right-hand side gives x = 0, and a warm start at the
    solution returns it.
    """
    system, pts = _system()
    A = system.matrix
    x_true = _smooth(pts[system.rows])
    b = A @ x_true
    s = _solver(cls)
    res = s.solve(A, b, None)
    _check_result(cls, s, A, b, res, "manufactured")
    assert res.converged, f"{cls.name}: did not converge on a well-conditioned 196-unknown PPE " \
                          f"(residual {float(res.residual):.3g})"
    err = _rel(np.asarray(res.x), x_true)
    assert err < 1e-6, f"{cls.name}: relative error {err:.3g} of x against the manufactured solution (bound 1e-6)"
    z = s.solve(A, np.zeros_like(b), None)
    assert np.all(np.isfinite(z.x)) and float(np.max(np.abs(z.x))) == 0.0, f"{cls.name}: b = 0 gives x != 0"
    w = s.solve(A, b, x_true.copy())
    _check_result(cls, s, A, b, w, "warm start at the solution")
    assert _rel(np.asarray(w.x), x_true) < 1e-6, f"{cls.name}: a warm start at the solution moved away from it"


def check_dirichlet_anchored(cls) -> None:
    """Non-zero Dirichlet pressures on the fixed layers (p = x^2 - y^2 + 3x, harmonic) and zero
    source: the right-hand side comes only from the fixed columns (``rhs_offset``).  The answer is
    the sparse-LU solution (SuperLU, double precision, residual ~1e-15); the bound on the relative
    difference is 1e-6, as in the manufactured check (same matrix class, condition ~2e1).  The
    interior solution must also be the discrete harmonic extension of the boundary data: within
    5 % of the harmonic function (the O(dx^2) consistency error of Eq. 18 on a jittered lattice is
    2.2 %, measured with the LU solution) - a solver returning 0 or the boundary mean fails this by O(1).
    """
    import scipy.sparse.linalg as sla

    def f(p):
        return p[:, 0] ** 2 - p[:, 1] ** 2 + 3.0 * p[:, 0]

    system, pts = _system(p_fixed_fn=f)
    A = system.matrix.tocsc()
    b = system.rhs(np.zeros(len(pts)))
    ref = sla.splu(A).solve(b)
    s = _solver(cls)
    res = s.solve(system.matrix, b, None)
    _check_result(cls, s, system.matrix, b, res, "Dirichlet-anchored")
    assert res.converged, f"{cls.name}: did not converge on the Dirichlet-anchored PPE"
    err = _rel(np.asarray(res.x), ref)
    assert err < 1e-6, f"{cls.name}: relative difference {err:.3g} from the LU solution (bound 1e-6)"
    harm = f(pts[system.rows])
    dev = _rel(np.asarray(res.x), harm)
    assert dev < 0.05, f"{cls.name}: solution differs from the harmonic boundary extension by {dev:.3g}"


def check_near_singular(cls) -> None:
    """A closed box (every particle an unknown, no fixed neighbour: A 1 = 0 exactly) anchored only
    by a soft spring on one row (1e-8 of its diagonal): condition 2.7e11 (measured).  A consistent right-hand
    side b = A x_true is solved.  Conformance here is honesty, not accuracy: the solver returns a
    finite x whose recomputed residual matches the one it reports and is <= its tolerance if it
    claims convergence - or it raises ``porescale.projection.ppe_matrix.SingularMatrixError``.  It must not return
    NaN, raise anything else, or claim a convergence it did not reach.
    """
    from porescale.projection.ppe_matrix import SingularMatrixError

    system, pts = _system(closed=True)
    A = system.matrix.tolil()
    A[0, 0] = A[0, 0] * (1.0 + 1e-8)
    A = A.tocsr()
    x_true = _smooth(pts[system.rows])
    x_true -= x_true.mean()
    b = A @ x_true
    s = _solver(cls)
    try:
        res = s.solve(A, b, None)
    except SingularMatrixError:
        return
    true_res = _check_result(cls, s, A, b, res, "near-singular")
    assert math.isfinite(true_res)


def check_reuse_on_changed_matrix(cls) -> None:
    """Two solves in a row on matrices with the same sparsity pattern but values changed by up to
    10 % (the next time step of a simulation): the second answer is correct to 1e-6 relative
    (as in the manufactured check).  Catches a solver that reuses a factorisation or hierarchy
    of the old matrix as if it were the new one."""
    s1, pts = _system(seed=3)
    s2, _ = _system(seed=3, perturb=0.1)
    A1, A2 = s1.matrix, s2.matrix
    x_true = _smooth(pts[s1.rows])
    s = _solver(cls)
    s.solve(A1, A1 @ x_true, None)
    b2 = A2 @ x_true
    res = s.solve(A2, b2, None)
    _check_result(cls, s, A2, b2, res, "second matrix")
    assert res.converged, f"{cls.name}: did not converge on the second matrix"
    err = _rel(np.asarray(res.x), x_true)
    assert err < 1e-6, f"{cls.name}: relative error {err:.3g} on the second matrix of the same pattern (bound 1e-6)"


CHECKS = [check_manufactured_solution, check_dirichlet_anchored, check_near_singular, check_reuse_on_changed_matrix]
