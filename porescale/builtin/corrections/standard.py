"""Kernel / gradient corrections selectable by name: ``none``, ``shepard``, ``bonet_lok``."""

from __future__ import annotations

from pydantic import BaseModel, ConfigDict, Field

from porescale.correction import correct
from porescale.hooks import hookimpl
from porescale.interfaces import CorrectionBase


def _buffer(pairs):
    """The pair cache's reusable corrected-gradient buffer (a pairs-like object without one: None)."""
    make = getattr(pairs, "corrected_gradient_buffer", None)
    return make() if make is not None else None


class NoCorrection(CorrectionBase):
    """Plain SPH kernel and gradient (no correction)."""

    name = "none"
    capabilities = CorrectionBase.capabilities.replace(corrects_kernel=False)

    def apply(self, particles, pairs, fields) -> int:
        pairs.w_corr = pairs.w
        pairs.grad_corr = pairs.grad_w
        return 0

    def gradient_over(self, particles, pairs, include, rows=None):
        """The plain kernel gradient: nothing to restrict."""
        return pairs.grad_w


class ShepardCorrection(CorrectionBase):
    """Shepard (zeroth-order) kernel and gradient correction, Kunz Eq. 13-14."""

    name = "shepard"

    def apply(self, particles, pairs, fields) -> int:
        res = correct(pairs, particles.volume, order=0, grad_out=_buffer(pairs))
        pairs.w_corr = res.corrected_kernel  # made on first access
        pairs.grad_corr = res.grad
        fields["shepard"] = res.shepard
        return 0

    def gradient_over(self, particles, pairs, include, rows=None):
        """The Shepard gradient with the sums over the neighbours in ``include``."""
        return correct(pairs, particles.volume, order=0, include=include, rows=rows).grad


class BonetLokParams(BaseModel):
    model_config = ConfigDict(extra="forbid")
    min_singular: float = Field(
        0.1, gt=0.0, lt=1.0,
        description="Shepard-gradient fallback where the smallest singular value of M_i is below this",
    )


class BonetLokCorrection(CorrectionBase):
    """Bonet & Lok (1999) corrected kernel and gradient, Kunz Eq. 13-16 (the reference)."""

    name = "bonet_lok"
    Params = BonetLokParams

    def apply(self, particles, pairs, fields) -> int:
        res = correct(pairs, particles.volume, order=1, min_singular=self.params.min_singular,
                      grad_out=_buffer(pairs))
        pairs.w_corr = res.corrected_kernel  # made on first access
        pairs.grad_corr = res.grad
        fields["shepard"] = res.shepard
        fields["correction_matrix"] = res.matrix
        fields["correction_fallback"] = res.fallback
        return res.n_fallback

    def gradient_over(self, particles, pairs, include, rows=None):
        """The Bonet-Lok gradient with the sums over the neighbours in ``include`` (same ``min_singular``)."""
        return correct(pairs, particles.volume, order=1, include=include, min_singular=self.params.min_singular,
                       rows=rows).grad


@hookimpl
def porescale_corrections():
    return [NoCorrection, ShepardCorrection, BonetLokCorrection]
