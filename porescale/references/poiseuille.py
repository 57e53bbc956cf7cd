"""Transient plane Poiseuille flow from rest (Morris, Fox & Zhu 1997, Eq. 21 there).

Between no-slip plates at y = 0 and y = D, driven from rest at t = 0 by a uniform force per unit
mass F (for a pressure drop dp over a length L: F = dp / (rho L); fully developed, the two are
the same flow):

    u(y, t) = F / (2 nu) y (D - y)
              - sum_{n>=0} 4 F D^2 / (nu pi^3 (2n+1)^3) sin((2n+1) pi y / D) exp(-(2n+1)^2 pi^2 nu t / D^2)

(the sum is the sine series of the steady profile, so u(y, 0) = 0).  Steady centreline velocity
u_max = F D^2 / (8 nu), mean velocity 2/3 u_max.
"""

from __future__ import annotations

import numpy as np


def poiseuille_velocity(y, t: float, D: float, F: float, nu: float, n_terms: int = 200) -> np.ndarray:
    y = np.asarray(y, dtype=float)
    u = F / (2.0 * nu) * y * (D - y)
    m = 2 * np.arange(n_terms) + 1
    coef = 4.0 * F * D * D / (nu * np.pi ** 3 * m ** 3) * np.exp(-(m ** 2) * np.pi ** 2 * nu * t / (D * D))
    u -= np.sin(np.outer(y, m) * np.pi / D) @ coef
    return u


def steady_centreline(D: float, F: float, nu: float) -> float:
    return F * D * D / (8.0 * nu)
