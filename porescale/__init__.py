"""porescale: pore-scale two-phase flow with incompressible SPH (Kunz et al. 2015)."""

__version__ = "0.1.0"

from porescale.interfaces import PLUGIN_API  # noqa: E402,F401
from porescale.particles import ParticleSet, Phase  # noqa: E402,F401

#: the modules a plugin package may import (docs/writing-a-plugin.md); everything else is internal
#: and may change without notice.  ``porescale.testing`` is for a plugin's own tests.
PUBLIC_API = (
    "porescale",                 # __version__, PLUGIN_API, ParticleSet, Phase
    "porescale.hooks",           # hookimpl
    "porescale.interfaces",      # the contract: base classes, Capabilities, SimulationView, contract types
    "porescale.errors",          # ConfigError, SimulationError
    "porescale.particles",       # ParticleSet, Phase
    "porescale.projection",      # PressureProjection, PPETerms, RowReplacement, GhostPairs, ghost_coefficients
    "porescale.predictor",       # Predictor (Eq. 20)
    "porescale.operators",       # shared per-pair SPH operators (numba)
    "porescale.geometry",        # lattices for scenes
    "porescale.fields",          # shared per-particle fields (register_field, FieldDef)
    "porescale.testing",         # the conformance kit
)

__all__ = ["PLUGIN_API", "PUBLIC_API", "ParticleSet", "Phase", "__version__"]
