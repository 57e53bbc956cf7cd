"""Analytic permeabilities of a rectangular duct and of Kunz's reduced (2D + Hele-Shaw) duct model.

Kunz et al. (2015), Sect. 4.2.1, validate the Hele-Shaw drag (Eq. 25) in a straight channel of
width ``b`` (in the simulated plane) and height ``a`` (the micromodel depth, reduced away) and
compare with the exact rectangular-duct solution of Tuller & Or (2001), Eq. 26 (Table 1).

Two references live here:

* :func:`kappa_duct` -- the **3D** rectangular duct, Kunz Eq. 26 (Tuller & Or 2001)::

      v_mean = a^2 B_s / (4 mu) (-dp/dz),
      B_s    = 1/3 - (a/b) (64/pi^5) sum_{n>=1} tanh((b/a) pi (2n-1)/2) / (2n-1)^5,

  so kappa_duct = v_mean mu / (-dp/dz) = a^2 B_s / 4.  It is symmetric in (a, b) (the series is
  the exact Fourier solution of the Poisson problem on the rectangle for either aspect ratio; it
  converges fastest for a <= b).  For a -> infinity it tends to the plate value b^2/12; that limit
  is evaluated in the symmetric form (a and b swapped) so that no 1/3 - 1/3 cancellation occurs.

* :func:`kappa_reduced` -- the model the 2D simulation actually solves: plane Stokes flow across
  the width with no-slip side walls plus the depth-averaged Hele-Shaw drag of Eq. 25,

      mu u''(y) - 12 mu u(y) / a^2 = dp/dx,    u(+-b/2) = 0,

  whose solution (derivation in docs/models.md) is, with lambda = sqrt(12)/a and x = lambda b/2,

      u(y)   = (-dp/dx) a^2/(12 mu) [1 - cosh(lambda y)/cosh(lambda b/2)],
      kappa_reduced = a^2/12 [1 - tanh(x)/x].

  Limits: a -> infinity (no drag) gives the plate value b^2/12; b -> infinity gives the
  Hele-Shaw (Darcy) value a^2/12.  The reduced model is what an SPH run with ``hele_shaw`` must
  reproduce; its difference from kappa_duct is the modelling error of the dimension reduction
  (Kunz's "Error (%)" column), not a discretisation error.

The transient from rest (:func:`reduced_mean_velocity_transient`) gives the time scale to steady
state, used to choose ``t_end`` of the duct runs.

Run ``python -m porescale.references.duct`` to print the Table 1 comparison.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

#: Kunz et al. (2015) Table 1: (width b [m], height a [m] or inf, kappa_duct, kappa_sim, error %), as printed
KUNZ_TABLE1: tuple[tuple[float, float, float, float, float], ...] = (
    (80e-6, 100e-6, 2.748e-10, 3.035e-10, 11.45),
    (160e-6, 100e-6, 5.093e-10, 5.360e-10, 6.21),
    (500e-6, 100e-6, 7.283e-10, 7.382e-10, 2.31),
    (160e-6, math.inf, 2.073e-9, 2.071e-9, 0.12),
)


# ---------------------------------------------------------------------------------------------
# the 3D rectangular duct, Kunz Eq. 26 (Tuller & Or 2001)
# ---------------------------------------------------------------------------------------------
def tuller_or_shape_factor(b: float, a: float, n_terms: int = 1000) -> float:
    """B_s of Kunz Eq. 26 exactly as printed (a = height, b = width), series cut at ``n_terms``.

    ``a = inf`` is not allowed here (the printed form is 1/3 - 1/3 in that limit); use
    :func:`kappa_duct`, which handles it.
    """
    if not (b > 0 and a > 0 and math.isfinite(a) and math.isfinite(b)):
        raise ValueError("tuller_or_shape_factor needs finite positive a and b")
    m = 2.0 * np.arange(1, int(n_terms) + 1) - 1.0
    s = np.sum(np.tanh((b / a) * math.pi * m / 2.0) / m ** 5)
    return 1.0 / 3.0 - (a / b) * 64.0 / math.pi ** 5 * float(s)


def kappa_duct(b: float, a: float, n_terms: int = 1000) -> float:
    """Permeability [m^2] of a rectangular duct b x a, kappa = a^2 B_s / 4 (Kunz Eq. 26).

    Evaluated with the smaller side in the role of ``a`` (the result is symmetric; this avoids the
    cancellation for a >> b).  ``a = inf`` or ``b = inf`` gives the plate value side^2/12.
    """
    if b <= 0 or a <= 0:
        raise ValueError("duct sides must be positive")
    lo, hi = min(a, b), max(a, b)
    if math.isinf(hi):
        return lo * lo / 12.0
    return lo * lo * tuller_or_shape_factor(hi, lo, n_terms) / 4.0


def kappa_duct_as_printed(b: float, a: float, n_terms: int = 1000) -> float:
    """a^2 B_s / 4 with a = height literally as in Eq. 26 (no swap; finite a only)."""
    return a * a * tuller_or_shape_factor(b, a, n_terms) / 4.0


def tuller_or_mean_velocity(b: float, a: float, mu: float, dpdx: float, n_terms: int = 1000) -> float:
    """Mean velocity [m/s] in the b x a duct for the pressure gradient ``dpdx`` (Kunz Eq. 26)."""
    return kappa_duct(b, a, n_terms) * (-dpdx) / mu


def kappa_plates(b: float) -> float:
    """Plane Poiseuille flow between plates a distance b apart: b^2/12."""
    return b * b / 12.0


# ---------------------------------------------------------------------------------------------
# the reduced model: 2D Stokes across the width + Hele-Shaw drag (Kunz Eq. 25)
# ---------------------------------------------------------------------------------------------
def hele_shaw_lambda(a: float) -> float:
    """lambda = sqrt(12)/a [1/m], the inverse boundary-layer thickness of the reduced model."""
    return math.sqrt(12.0) / a


def _one_minus_tanh_over(x: float) -> float:
    """1 - tanh(x)/x, accurate for small x (series) and large x."""
    if x < 1e-3:
        x2 = x * x
        return x2 / 3.0 - 2.0 * x2 * x2 / 15.0
    return 1.0 - math.tanh(x) / x


def kappa_reduced(b: float, a: float | None) -> float:
    """Permeability [m^2] of the reduced model: a^2/12 [1 - tanh(x)/x], x = sqrt(3) b / a.

    ``a = None`` or ``inf``: no Hele-Shaw drag, the plate value b^2/12.  ``b = inf``: a^2/12.
    """
    if a is None or math.isinf(a):
        return kappa_plates(b)
    if math.isinf(b):
        return a * a / 12.0
    x = hele_shaw_lambda(a) * b / 2.0
    return a * a / 12.0 * _one_minus_tanh_over(x)


def reduced_velocity_profile(y, b: float, a: float | None, mu: float, dpdx: float) -> np.ndarray:
    """Steady u(y) of the reduced model, y measured from the channel centre (|y| <= b/2)."""
    y = np.asarray(y, dtype=float)
    g = -dpdx / mu
    if a is None or math.isinf(a):
        return g * (b * b / 4.0 - y * y) / 2.0
    lam = hele_shaw_lambda(a)
    # cosh(lam y)/cosh(lam b/2) written with exponentials that cannot overflow (|y| <= b/2)
    ratio = np.exp(lam * (np.abs(y) - b / 2.0)) * (1.0 + np.exp(-2.0 * lam * np.abs(y))) / (
        1.0 + math.exp(-lam * b))
    return g * a * a / 12.0 * (1.0 - ratio)


def reduced_mean_velocity(b: float, a: float | None, mu: float, dpdx: float) -> float:
    """Steady mean velocity of the reduced model, kappa_reduced (-dp/dx)/mu."""
    return kappa_reduced(b, a) * (-dpdx) / mu


def reduced_decay_rates(b: float, a: float | None, nu: float, n_modes: int = 1) -> np.ndarray:
    """s_n = nu ((2n-1) pi / b)^2 + 12 nu / a^2 [1/s]: decay rates of the transient modes."""
    m = 2.0 * np.arange(1, n_modes + 1) - 1.0
    k = 0.0 if a is None or math.isinf(a) else 12.0 * nu / (a * a)
    return nu * (m * math.pi / b) ** 2 + k


def reduced_mean_velocity_transient(t, b: float, a: float | None, mu: float, rho: float, dpdx: float,
                                    n_modes: int = 2000) -> np.ndarray:
    """Mean velocity of the reduced model started from rest at t = 0 (constant forcing -dp/dx).

    rho u_t = mu u_yy - (12 mu/a^2) u - dp/dx, u(+-b/2) = 0, u(y, 0) = 0.  In the eigenfunctions
    cos(alpha_n y), alpha_n = (2n-1) pi / b, the constant forcing F = -dpdx/rho has coefficients
    4 (-1)^(n+1) / ((2n-1) pi) and each mode relaxes at s_n = nu alpha_n^2 + 12 nu/a^2, so

        u_mean(t) = F sum_n 8 / ((2n-1)^2 pi^2 s_n) (1 - exp(-s_n t)).

    For t -> infinity this sums to kappa_reduced (-dp/dx)/mu.
    """
    t = np.atleast_1d(np.asarray(t, dtype=float))
    nu = mu / rho
    F = -dpdx / rho
    m = 2.0 * np.arange(1, n_modes + 1) - 1.0
    s = reduced_decay_rates(b, a, nu, n_modes)
    w = 8.0 / (m * m * math.pi ** 2 * s)
    # steady part from the closed form (the truncated series converges slowly, as 1/N^3)
    steady = reduced_mean_velocity(b, a, mu, dpdx)
    return steady - F * np.sum(w[None, :] * np.exp(-np.outer(t, s)), axis=1)


def time_to_steady(b: float, a: float | None, nu: float, rel_tol: float = 1e-3) -> float:
    """Time [s] after which the mean velocity from rest is within ``rel_tol`` of its steady value.

    Bound from the slowest mode: its share of the mean is at most 1 (96/pi^4 for plates), so
    t = ln(1/rel_tol) / s_1.
    """
    s1 = float(reduced_decay_rates(b, a, nu, 1)[0])
    return math.log(1.0 / rel_tol) / s1


# ---------------------------------------------------------------------------------------------
# Table 1
# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Table1Row:
    width: float
    height: float
    kappa_duct: float            # Eq. 26, recomputed (1000 terms)
    kappa_reduced: float         # 2D + Hele-Shaw model, closed form
    kappa_duct_paper: float      # as printed in Kunz Table 1
    kappa_sim_paper: float       # as printed in Kunz Table 1
    error_paper_percent: float   # as printed

    @property
    def sim_vs_reduced(self) -> float:
        """(kappa_sim_paper - kappa_reduced) / kappa_reduced."""
        return (self.kappa_sim_paper - self.kappa_reduced) / self.kappa_reduced

    @property
    def sim_vs_duct(self) -> float:
        """(kappa_sim_paper - kappa_duct_paper) / kappa_duct_paper, from the printed values."""
        return (self.kappa_sim_paper - self.kappa_duct_paper) / self.kappa_duct_paper

    @property
    def reduced_vs_duct(self) -> float:
        """(kappa_reduced - kappa_duct) / kappa_duct: the modelling error of the dimension reduction."""
        return (self.kappa_reduced - self.kappa_duct) / self.kappa_duct


def table1(n_terms: int = 1000) -> list[Table1Row]:
    """Per Table 1 row: recomputed kappa_duct (Eq. 26), kappa_reduced, and Kunz's printed values."""
    return [Table1Row(b, a, kappa_duct(b, a, n_terms), kappa_reduced(b, a), kd, ks, err)
            for b, a, kd, ks, err in KUNZ_TABLE1]


def table1_markdown(n_terms: int = 1000) -> str:
    """Table 1 as a markdown table (what docs/models.md shows)."""
    lines = ["| b (um) | a (um) | kappa_duct Eq. 26 (m^2) | kappa_duct paper | kappa_reduced (m^2) "
             "| reduced/duct - 1 | kappa_sim paper | sim/reduced - 1 | sim/duct - 1 (printed values) "
             "| error printed |",
             "|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for r in table1(n_terms):
        a = "inf" if math.isinf(r.height) else f"{r.height * 1e6:.0f}"
        lines.append(f"| {r.width * 1e6:.0f} | {a} | {r.kappa_duct:.4e} | {r.kappa_duct_paper:.3e} "
                     f"| {r.kappa_reduced:.4e} | {100 * r.reduced_vs_duct:+.2f} % | {r.kappa_sim_paper:.3e} | {100 * r.sim_vs_reduced:+.2f} % "
                     f"| {100 * r.sim_vs_duct:+.2f} % | {r.error_paper_percent:.2f} % |")
    return "\n".join(lines)


def main() -> None:  # pragma: no cover - printing
    print(table1_markdown())


if __name__ == "__main__":  # pragma: no cover
    main()
