"""Capillary waves on the interface between two fluid layers (no gravity).

**Inviscid dispersion relation** (Lamb, *Hydrodynamics*, 6th ed. 1932, §267 for the interface of
two fluids, with the finite depths as in §231; Kelvin 1871): a small wave
eta = a cos(k x) cos(omega t) on the interface between fluid 1 of depth d_1 below and fluid 2 of
depth d_2 above, each bounded by a plane on which the normal velocity vanishes, oscillates with

    omega^2 = sigma k^3 / (rho_1 coth(k d_1) + rho_2 coth(k d_2))

(deep layers, k d -> infinity: omega^2 = sigma k^3 / (rho_1 + rho_2)).  The bounding planes may
be walls or planes of symmetry: in a box periodic in y holding two interfaces that move in
anti-phase (the ``capillary_wave`` scene), the mid-planes of the two layers are mirror planes,
so each interface sees d_i = half the thickness of layer i.

**Viscous normal mode** (Lamb §348-351; Chandrasekhar, *Hydrodynamic and Hydromagnetic
Stability*, 1961, ch. X, the Rayleigh-Taylor problem with viscosity and surface tension, for two
semi-infinite viscous fluids; the initial-value problem from rest: Prosperetti, Phys. Fluids 24,
1217, 1981): with viscosity the mode is
eta ~ exp(s t), s = -gamma + i omega_v.  :func:`viscous_normal_mode` solves the linearised
Navier-Stokes equations in both layers (potential part exp(+-k y), vortical part exp(+-m y),
m^2 = k^2 + s / nu) with continuity of both velocity components and of both stresses at the
interface (surface tension in the normal one) and free-slip mirror planes (v = 0, du/dy = 0) at
depths d_1, d_2 -- the exact linear normal mode of the anti-phase periodic configuration.

For a free surface (rho_2 = 0) the damping is Lamb's gamma = 2 nu k^2 (§348) and the frequency
shift is of higher order, O(eps^{3/2}) with eps = nu k^2 / omega (1.8e-4 at eps = 2.5e-3 from
:func:`viscous_normal_mode`).  Between two fluids the irrotational velocities slip along the
interface and a vortical layer of thickness ~ sqrt(2 nu / omega) carries the jump, so
gamma ~ omega sqrt(eps) (0.39 omega sqrt(eps) for two equal fluids, from
:func:`viscous_normal_mode`; Lamb §351), and the frequency shifts by the same order, the
corrections to Re(s) and Im(s) being about equal, as for a Stokes layer (1 + i).  Prosperetti
(1981) shows that the initial-value solution (from rest) differs from the normal mode early on and
tends to it at late times; for small eps the difference is of the order of the viscous correction
itself, so the normal mode's shift is the size of the viscous effect on the measured period.
"""

from __future__ import annotations

import cmath
import math

import numpy as np


def _coth(x: float) -> float:
    return 1.0 if math.isinf(x) else 1.0 / math.tanh(x)


def inviscid_omega(k: float, sigma: float, rho_1: float, rho_2: float, d_1: float = math.inf,
                   d_2: float = math.inf) -> float:
    """Angular frequency [rad/s] of the inviscid capillary wave (Lamb §267, finite depths):
    omega^2 = sigma k^3 / (rho_1 coth(k d_1) + rho_2 coth(k d_2))."""
    return math.sqrt(sigma * k ** 3 / (rho_1 * _coth(k * d_1) + rho_2 * _coth(k * d_2)))


def inviscid_period(wavelength: float, sigma: float, rho_1: float, rho_2: float, d_1: float = math.inf,
                    d_2: float = math.inf) -> float:
    """Period 2 pi / omega [s] of :func:`inviscid_omega` for k = 2 pi / wavelength."""
    return 2.0 * math.pi / inviscid_omega(2.0 * math.pi / wavelength, sigma, rho_1, rho_2, d_1, d_2)


def _tanh(z: complex, d: float) -> complex:
    """tanh(z d), 1 for d = inf (Re z > 0), without overflow."""
    if math.isinf(d):
        return 1.0 + 0.0j
    x = z * d
    if x.real > 20.0:
        return 1.0 + 0.0j
    return cmath.tanh(x)


def _matrix(s: complex, k: float, sigma: float, rho: tuple[float, float], mu: tuple[float, float],
            d: tuple[float, float]) -> np.ndarray:
    """The 4 x 4 system of the interface conditions for the amplitudes (A1, B1, A2, B2) of
    phi_1 = A1 cosh(k(y + d1)) / cosh(k d1), psi_1 = B1 sinh(m1 (y + d1)) / cosh(m1 d1) below and
    phi_2 = A2 cosh(k(y - d2)) / cosh(k d2), psi_2 = B2 sinh(m2 (y - d2)) / cosh(m2 d2) above,
    u = phi_x + psi_y, v = phi_y - psi_x, everything ~ exp(i k x + s t).  Rows: u continuous,
    v continuous, shear stress continuous, normal-stress jump = sigma k^2 eta with eta = v / s
    (the last row multiplied by s)."""
    (r1, r2), (m_1, m_2), (d1, d2) = rho, mu, d
    n1, n2 = m_1 / r1, m_2 / r2
    q1 = cmath.sqrt(k * k + s / n1)
    q2 = cmath.sqrt(k * k + s / n2)
    if q1.real < 0:
        q1 = -q1
    if q2.real < 0:
        q2 = -q2
    T1, T2 = _tanh(complex(k), d1), _tanh(complex(k), d2)
    S1, S2 = _tanh(q1, d1), _tanh(q2, d2)
    i = 1j
    return np.array([
        [i * k, q1, -i * k, -q2],
        [k * T1, -i * k * S1, k * T2, -i * k * S2],
        [m_1 * 2 * i * k * k * T1, m_1 * (q1 * q1 + k * k) * S1, m_2 * 2 * i * k * k * T2, m_2 * (q2 * q2 + k * k) * S2],
        [-(r1 * s + 2 * m_1 * k * k) * s - sigma * k ** 3 * T1, (2 * m_1 * i * k * q1) * s + sigma * k * k * i * k * S1,
         (r2 * s + 2 * m_2 * k * k) * s, -(2 * m_2 * i * k * q2) * s],
    ], dtype=complex)


def viscous_normal_mode(k: float, sigma: float, rho_1: float, rho_2: float, mu_1: float, mu_2: float,
                        d_1: float = math.inf, d_2: float = math.inf, tol: float = 1e-13) -> complex:
    """The complex rate s = -gamma + i omega [1/s] of the least-damped oscillating normal mode of a
    capillary wave between two viscous layers bounded by free-slip (mirror) planes at depths d_1
    below and d_2 above (see the module docstring; Lamb §351, Chandrasekhar 1961, ch. X).  Found by
    the secant method on the determinant of :func:`_matrix` from the inviscid i omega_0."""
    w0 = inviscid_omega(k, sigma, rho_1, rho_2, d_1, d_2)
    rho, mu, d = (rho_1, rho_2), (mu_1, mu_2), (d_1, d_2)

    def f(s):
        return np.linalg.det(_matrix(s, k, sigma, rho, mu, d)) / (w0 ** 2 * sigma * k ** 6)

    s0, s1 = 1j * w0, 1j * w0 * (1.0 - 1e-3) - 1e-3 * w0
    f0, f1 = f(s0), f(s1)
    for _ in range(200):
        if f1 == f0:
            break
        s2 = s1 - f1 * (s1 - s0) / (f1 - f0)
        s0, f0, s1 = s1, f1, s2
        f1 = f(s1)
        if abs(s1 - s0) < tol * w0:
            break
    else:  # pragma: no cover - the secant method converges in ~10 steps for any sane input
        raise RuntimeError("viscous_normal_mode: no convergence")
    return complex(s1)
