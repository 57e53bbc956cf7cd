"""Deliberately broken plugins are caught by the conformance kit (porescale.testing)."""

import numba as nb
import numpy as np
import pytest

from porescale.builtin.kernels.standard import WendlandC2
from porescale.interfaces import PressureSolverBase, SurfaceTensionBase
from porescale.projection.ppe_matrix import SolveResult
from porescale.testing import checks_for, kernels, solvers, surface_tension


@nb.njit(cache=True)
def _scaled_wendland(r, h, w, dwdr):
    """Wendland C2 times 1.05: smooth, compact, monotone - but not normalised."""
    a = 1.05 * 7.0 / (4.0 * np.pi * h * h)
    for k in range(r.shape[0]):
        q = r[k] / h
        if q < 2.0:
            t = 1.0 - 0.5 * q
            w[k] = a * t ** 4 * (2.0 * q + 1.0)
            dwdr[k] = -5.0 * a * q * t ** 3 / h
        else:
            w[k] = 0.0
            dwdr[k] = 0.0


class UnnormalisedKernel(WendlandC2):
    """Wendland C2 scaled by 1.05 (broken on purpose)."""

    name = "broken_unnormalised"
    _fill = staticmethod(_scaled_wendland)


class OverconfidentJacobi(PressureSolverBase):
    """Five Jacobi sweeps that claim convergence (broken on purpose)."""

    name = "broken_jacobi"

    def solve(self, matrix, rhs, x0=None):
        A = matrix.tocsr()
        d = A.diagonal()
        x = np.zeros_like(rhs) if x0 is None else np.array(x0, dtype=float)
        for _ in range(5):
            x = x + (rhs - A @ x) / d
        return SolveResult(x=x, iterations=5, residual=0.0, converged=True, setup_time=0.0, solve_time=0.0)


class HonestButWrongSolver(PressureSolverBase):
    """Reports its residual honestly but reuses the first matrix's LU for every later matrix."""

    name = "broken_stale_lu"

    def __init__(self, params=None):
        super().__init__(params)
        self._lu = None

    def solve(self, matrix, rhs, x0=None):
        import scipy.sparse.linalg as sla

        if self._lu is None:
            self._lu = sla.splu(matrix.tocsc())
        x = self._lu.solve(rhs)
        res = float(np.linalg.norm(rhs - matrix @ x) / max(np.linalg.norm(rhs), 1e-300))
        return SolveResult(x=x, iterations=1, residual=res, converged=True, setup_time=0.0, solve_time=0.0)


class UpwardSurfaceTension(SurfaceTensionBase):
    """A constant upward acceleration on every fluid particle (broken on purpose)."""

    name = "broken_upward"
    capabilities = SurfaceTensionBase.capabilities.replace(laplace_tolerance=0.1)

    def add_acceleration(self, sim, acc):
        acc[sim.particles.real_fluid_mask, 1] += 1.0


def test_unnormalised_kernel_is_caught_and_only_by_normalisation():
    with pytest.raises(AssertionError, match="integral of W over the plane = 1.05"):
        kernels.check_normalisation(UnnormalisedKernel)
    # the other kernel checks pass: the kit pinpoints the defect
    for chk in (kernels.check_symmetry, kernels.check_compact_support, kernels.check_gradient_consistency):
        chk(UnnormalisedKernel)


def test_overconfident_solver_is_caught():
    with pytest.raises(AssertionError, match="reports residual 0"):
        solvers.check_manufactured_solution(OverconfidentJacobi)


def test_stale_factorisation_is_caught_by_the_reuse_check():
    solvers.check_manufactured_solution(HonestButWrongSolver)  # one matrix: fine
    with pytest.raises(AssertionError, match="claims convergence|relative error"):
        solvers.check_reuse_on_changed_matrix(HonestButWrongSolver)


def test_force_on_flat_interface_is_caught():
    """Skips (with the kit's reason) until the two-phase scene flat_interface exists."""
    with pytest.raises(AssertionError, match="flat interface"):
        surface_tension.check_no_force_on_flat_interface(UpwardSurfaceTension)


def test_broken_plugins_get_the_checks_of_their_kind():
    names = {c.__name__ for c in checks_for(UnnormalisedKernel)}
    assert {"check_interface", "check_normalisation", "check_gradient_consistency"} <= names
    assert "check_manufactured_solution" in {c.__name__ for c in checks_for(OverconfidentJacobi)}
    assert "check_laplace_pressure" in {c.__name__ for c in checks_for(UpwardSurfaceTension)}


def test_scene_geometry_must_be_declared_exactly():
    """A scene's ``capabilities.scene_provides`` lists exactly the geometry methods it implements:
    an undeclared ``wall_distance`` (the models would not use it) and a declared but missing one
    are both caught by ``check_interface``."""
    from porescale.interfaces import SceneBase
    from porescale.testing import generic

    class Undeclared(SceneBase):
        """Implements wall_distance without declaring it (broken on purpose)."""

        name = "broken_undeclared_walls"

        def wall_distance(self, position):
            return np.zeros(len(position)), np.zeros((len(position), 2))

    class Missing(SceneBase):
        """Declares open_boundaries without implementing them (broken on purpose)."""

        name = "broken_missing_open_boundaries"
        capabilities = SceneBase.capabilities.replace(scene_provides=("open_boundaries",))

    with pytest.raises(AssertionError, match="without declaring"):
        generic.check_interface(Undeclared)
    with pytest.raises(AssertionError, match="does not implement"):
        generic.check_interface(Missing)


def test_boundary_without_a_channel_case_is_skipped():
    from porescale.interfaces import BoundaryBase
    from porescale.testing import channels

    class NoChannel(BoundaryBase):
        """A boundary that declares no channel case."""

        name = "no_channel_boundary"
        capabilities = BoundaryBase.capabilities.replace(conformance_case="none")

    with pytest.raises(pytest.skip.Exception, match="no channel case applies"):
        channels.check_channel_flow(NoChannel)
