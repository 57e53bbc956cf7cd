"""porescale: pore-scale two-phase flow with incompressible SPH (Kunz et al. 2015)."""

__version__ = "0.1.0"

from porescale.particles import ParticleSet, Phase  # noqa: E402,F401

__all__ = ["ParticleSet", "Phase", "__version__"]
