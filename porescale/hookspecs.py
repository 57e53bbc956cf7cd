"""The whole plugin contract of porescale, in one file.

A plugin is any module or object with functions marked ``@porescale.hooks.hookimpl`` whose names
are the hooks below.  porescale's own reference models (``porescale/builtin/``) are registered
through exactly these hooks; a third-party distribution registers its module under the
entry-point group ``porescale`` in its ``pyproject.toml``::

    [project.entry-points.porescale]
    myst = "porescale_myst.plugin"

Two kinds of hooks:

* **Model hooks** (one per kind, collected 1:N): each returns a list of implementation
  *classes* (subclasses of the base classes in ``porescale.interfaces``).  A name may be
  provided only once across all installed packages; a clash is an error that names both
  packages.
* **Lifecycle hooks** for observers: the HDF5 output and the progress display of a run
  (``porescale.observers``) are implemented on them, as a third party's observer would be
  (``Simulation(..., observers=[obj])`` registers an object with ``@hookimpl`` methods for one run).
  Models that change a run's inputs between steps are controllers (``porescale_controllers``).
"""

from __future__ import annotations

from porescale.hooks import hookspec

# ---------------------------------------------------------------------------------------------
# model hooks: each returns a list of classes
# ---------------------------------------------------------------------------------------------


@hookspec
def porescale_kernels():
    """Smoothing kernels (``interfaces.KernelBase``), e.g. ``wendland_c2`` (Kunz Eq. 4)."""


@hookspec
def porescale_corrections():
    """Kernel / gradient corrections (``interfaces.CorrectionBase``): Bonet–Lok, Eq. 13-16."""


@hookspec
def porescale_schemes():
    """Projection / time-integration schemes (``interfaces.SchemeBase``), e.g. ISPH DF, DI, DFDI."""


@hookspec
def porescale_pressure_solvers():
    """Linear solvers for the pressure Poisson equation (``interfaces.PressureSolverBase``)."""


@hookspec
def porescale_surface_tension_models():
    """Surface-tension models (``interfaces.SurfaceTensionBase``): CSF (Eq. 7-11), Hu–Adams, ..."""


@hookspec
def porescale_contact_line_models():
    """Contact-line models (``interfaces.ContactLineBase``): CLF (Eq. 12), ..."""


@hookspec
def porescale_boundaries():
    """Boundary handlers (``interfaces.BoundaryBase``): walls, periodic, open pressure boundaries."""


@hookspec
def porescale_dimension_reduction_terms():
    """2D dimension-reduction terms (``interfaces.DimensionReductionBase``): Eq. 25, Eq. 29-30."""


@hookspec
def porescale_shifting_models():
    """Particle shifting (``interfaces.ShiftingBase``): Xu et al. 2009, interface-aware variants."""


@hookspec
def porescale_scenes():
    """Scenes (``interfaces.SceneBase``): initial particles + analytic reference, if any."""


@hookspec
def porescale_diagnostics():
    """Diagnostics (``interfaces.DiagnosticBase``): named scalars computed after a step."""


@hookspec
def porescale_controllers():
    """Controllers (``interfaces.ControllerBase``): change boundary data between steps or stop the
    run, e.g. the PI inlet-pressure control of the quasistatic drainage (Kunz Sect. 4.2.3)."""


# ---------------------------------------------------------------------------------------------
# lifecycle hooks: observers and controllers
# ---------------------------------------------------------------------------------------------


@hookspec
def porescale_configure(config, registry):
    """Called once after the config is validated and before the run is built."""


@hookspec
def porescale_start(sim):
    """Called once when ``Simulation.run`` starts, with the initial pairs and diagnostics
    (``sim.last_diagnostics``) known: observers open their outputs and record the initial state."""


@hookspec
def porescale_before_step(sim):
    """Called before each time step (``sim.step_count``, ``sim.time``, ``sim.particles``)."""


@hookspec
def porescale_after_step(sim):
    """Called after each time step with ``sim.last_diagnostics`` of that step; observers read the
    state (the HDF5 output and the progress display are such observers, ``porescale.observers``)."""


@hookspec
def porescale_checkpoint(sim):
    """Called before a restart checkpoint is written: observers flush what they buffer, so that
    their output is complete up to ``sim.step_count`` (``porescale.checkpoint``)."""


@hookspec
def porescale_finish(sim, summary):
    """Called once at the end of a run (also after a failure) with the summary dict."""
