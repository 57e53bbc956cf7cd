"""Reduced model of the capillary rise between two plates (Kunz et al. 2015 Sect. 4.1.2, Fig. 6-7;
derivation in docs/models.md, section "Capillary rise: reduced model").

Two immiscible fluids fill the gap d between two vertical plates from y = 0 to y = H: the wetting
phase w (rho_w, mu_w) below the mean level h, the non-wetting phase n (rho_n, mu_n) above.  With
a parabolic profile of mean velocity U = dh/dt everywhere (momentum-flux factor beta = 6/5, wall
shear 12 mu U / d per unit length of the channel, both plates) and a meniscus of constant
curvature whose apparent angle theta gives the capillary pull 2 sigma cos(theta) per unit depth,
the global momentum balance of the column per unit depth and per unit gap is

    M(h) dU/dt = (beta - 1) (rho_w - rho_n) U^2 + (p_b - p_t) - g M(h)
                 + 2 sigma cos(theta) / d - 12 (mu_w h + mu_n (H - h)) U / d^2,

    M(h) = rho_w h + rho_n (H - h),         dh/dt = U,

closed by Blake & Haynes (1969), Kunz Eq. 24: U = sigma / xi (cos theta0 - cos theta), i.e.
cos theta = cos theta0 - xi U / sigma.  With p_b - p_t = rho_n g H the hydrostatic terms reduce to
-(rho_w - rho_n) g h, and the static height is h_eq = 2 sigma cos(theta0) / ((rho_w - rho_n) g d).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class RiseParams:
    height: float = 9.3e-3
    gap: float = 1.55e-3
    sigma: float = 0.055
    theta0_deg: float = 45.0
    rho_w: float = 1800.0
    rho_n: float = 1000.0
    mu_w: float = 4.7e-3
    mu_n: float = 1.0e-3
    g: float = 9.81
    p_bottom: float | None = None  # default rho_n g H
    p_top: float = 0.0
    xi: float = 0.041  # contact-line friction [Pa s] (Kunz: 0.041)
    beta: float = 1.2  # momentum-flux factor of the parabolic profile

    @property
    def dp(self) -> float:
        pb = self.p_bottom if self.p_bottom is not None else self.rho_n * self.g * self.height
        return pb - self.p_top

    @property
    def h_eq(self) -> float:
        return 2.0 * self.sigma * math.cos(math.radians(self.theta0_deg)) / ((self.rho_w - self.rho_n) * self.g * self.gap)


def rhs(state, P: RiseParams):
    """d(h, U)/dt of the reduced model."""
    h, U = state
    M = P.rho_w * h + P.rho_n * (P.height - h)
    cos_t = math.cos(math.radians(P.theta0_deg)) - P.xi * U / P.sigma
    force = ((P.beta - 1.0) * (P.rho_w - P.rho_n) * U * U + P.dp - P.g * M + 2.0 * P.sigma * cos_t / P.gap
             - 12.0 * (P.mu_w * h + P.mu_n * (P.height - h)) * U / P.gap ** 2)
    return np.array([U, force / M])


def dynamic_angle(U, P: RiseParams):
    """Blake-Haynes angle [deg] for a contact-line velocity U [m/s] (Kunz Eq. 24)."""
    c = np.clip(math.cos(math.radians(P.theta0_deg)) - P.xi * np.asarray(U) / P.sigma, -1.0, 1.0)
    return np.degrees(np.arccos(c))


def solve(P: RiseParams, h0: float, t_end: float, U0: float = 0.0, n_out: int = 400):
    """Integrate from (h0, U0) at t = 0 (scipy solve_ivp, RK45, rtol 1e-8); returns t, h, U, theta [deg]."""
    from scipy.integrate import solve_ivp

    t_eval = np.linspace(0.0, t_end, n_out)
    sol = solve_ivp(lambda t, y: rhs(y, P), (0.0, t_end), [h0, U0], t_eval=t_eval, rtol=1e-8, atol=1e-12)
    h, U = sol.y
    return sol.t, h, U, dynamic_angle(U, P)


def fit_friction(U, theta_deg, theta0_deg: float, sigma: float) -> float:
    """Least-squares xi of U = sigma / xi (cos theta0 - cos theta) through the origin [Pa s]."""
    x = math.cos(math.radians(theta0_deg)) - np.cos(np.radians(np.asarray(theta_deg)))
    U = np.asarray(U)
    k = float(np.sum(x * U) / np.sum(x * x))  # sigma / xi
    return sigma / k if k != 0 else math.inf
