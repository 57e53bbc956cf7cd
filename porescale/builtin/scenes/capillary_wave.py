"""The ``capillary_wave`` scene: a standing capillary wave, its period against the dispersion relation.

A box periodic in x and y, one wavelength lambda = ``wavelength`` wide and ``height`` tall, holds
a layer of the wetting phase w (thickness height / 2) in the non-wetting phase n, so it has two
interfaces.  The upper one starts at y = 3 height / 4 + a cos(k x), the lower one at
y = height / 4 - a cos(k x) (k = 2 pi / lambda): they move in anti-phase, the configuration is
mirror-symmetric about the mid-plane of each layer (y = height / 2 and y = 0), and on those planes
the normal velocity vanishes.  So each interface is the interface of two layers of depths
d_w = d_n = height / 4 bounded by mirror planes, and its small inviscid oscillation,
a(t) = a cos(omega t), follows the finite-depth dispersion relation

    omega^2 = sigma k^3 / (rho_w coth(k d_w) + rho_n coth(k d_n))

(Lamb, *Hydrodynamics*, 1932, §267 with the finite depths of §231; deep layers
sigma k^3 / (rho_w + rho_n); ``porescale.references.capillary_wave.inviscid_omega``).  With the
defaults (lambda = height = 1 m, sigma = 1 N/m, rho = 1 kg/m^3 in both phases, k d = pi / 2,
coth = 1.0903) omega = 10.665 rad/s, T = 0.5891 s.  The in-phase mode of the two interfaces (both
up together) has another frequency; the anti-phase start does not excite it.

Viscosity.  For a free surface the amplitude decays at Lamb's gamma = 2 nu k^2 (§348) and the
frequency shifts only at O((nu k^2 / omega)^{3/2}).  Between two fluids the inviscid velocities slip
along the interface; the vortical layer of thickness ~ sqrt(2 nu / omega) that carries the jump
damps much faster (Lamb §351), gamma ~ 0.39 omega sqrt(eps), eps = nu k^2 / omega, and shifts the
frequency by about as much (the (1 + i) of a Stokes layer).  The exact linear normal mode of this
periodic configuration (``references.capillary_wave.viscous_normal_mode``; Chandrasekhar 1961
ch. X; the initial-value problem: Prosperetti, Phys. Fluids 24, 1217, 1981) gives at the default
nu = 1e-5 m^2/s (eps = 3.7e-5): gamma = 0.0251 1/s (2 nu k^2 = 7.9e-4 1/s is the free-surface
value, 32 times smaller) and a period longer by 0.23 %, well under 1 %.  The SPH run cannot
resolve that layer (sqrt(2 nu / omega) = 1.4e-3 m, a ninth of dx or less up to 80 across), so
its physical viscous shift is smaller still; what damping it shows is the method's.  A higher
viscosity (nu = 1e-4: shift 0.74 %; 1e-3: 2.3 %) would bias the period comparison.

Measured with the static drop's reference model set (configs/two_phase/capillary_wave.yaml): the
SPH wave is slower than the relation, +17 % at 40 across, +12 % at 60, +10 % at 80 (one thread;
docs/validation/23-capillary-time-step.md); a third of it comes with the xu2009 shifting (C = 0.3;
C = 0.04: +11 % at 40 across), none of it from the viscosity (nu = 1e-5 to 1e-2 move it by 3.4
points at most) or the amplitude (a = 0.04: +16 %).  Without shifting the low-viscosity run
blows up within 1.2 periods.

Diagnostics (each step, into the run's diagnostics table):

``wave_amplitude``
    a(t) [m], the first Fourier mode of the phase distribution: (1 / (2 lambda)) sum_i V_i
    cos(k x_i) (+1 for w, -1 for n); for the layer between the two interfaces above it is exactly
    the amplitude of the anti-phase mode (the in-phase mode does not change the layer thickness);
``wave_period``
    the period [s] measured so far from the extrema of a(t) after t = 0: T = 2 (t_last - t_first)
    / (extrema - 1), each extremum located by a parabola through the samples within T_ref / 20 of
    the largest |a| of its half-period (0 until two extrema are seen);
``wave_period_error``
    (T - T_ref) / T_ref with T_ref = 2 pi / omega of the inviscid relation above (0 until measured).

``reference_errors`` (``summary.json``): the same period and error, the number of extrema used,
the viscous normal-mode period and its shift, the measured decay rate of the extrema against the
normal mode's gamma, and the initial amplitude as the lattice represents it.
"""

from __future__ import annotations

import math

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from porescale.hooks import hookimpl
from porescale.interfaces import SceneBase, SceneSetup
from porescale.particles import ParticleSet, Phase
from porescale.references.capillary_wave import inviscid_omega, viscous_normal_mode


class CapillaryWaveParams(BaseModel):
    model_config = ConfigDict(extra="forbid")
    wavelength: float = Field(1.0, gt=0.0, description="wavelength lambda = width of the periodic box [m]")
    height: float = Field(1.0, gt=0.0, description="height of the periodic box [m]; each layer is height / 2 thick, "
                                                   "each interface a depth height / 4 from the mirror planes")
    amplitude: float = Field(0.02, gt=0.0, description="initial amplitude a of the interface [m] (a cosine, at rest)")
    particles_across: int = Field(40, ge=10, description="particles across one wavelength when resolution.dx is not given")
    sigma: float = Field(1.0, gt=0.0, description="surface tension sigma_wn [N/m] (2D: per unit depth)")
    rho_w: float = Field(1.0, gt=0.0, description="density of the wetting phase (the middle layer) [kg/m^3]")
    rho_n: float = Field(1.0, gt=0.0, description="density of the non-wetting phase [kg/m^3]")
    mu_w: float = Field(1.0e-5, gt=0.0, description="dynamic viscosity of the wetting phase [Pa s]")
    mu_n: float = Field(1.0e-5, gt=0.0, description="dynamic viscosity of the non-wetting phase [Pa s]")


def extrema_period(t: np.ndarray, a: np.ndarray, period_guess: float, t_min: float = 0.0) -> tuple[float, int, list]:
    """Period [s] of an oscillating signal a(t) from its extrema: T = 2 (t_last - t_first) / (n - 1)
    for the n >= 2 extrema after the first lobe (the start, t = 0, is not an extremum of the
    dynamics) and after ``t_min``.

    The lobes of the signal are separated with a hysteresis of a quarter of its largest deviation
    from its mean (noise near a zero crossing starts no new lobe); in each lobe the sample of
    largest deviation and a least-squares parabola through the samples within period_guess / 20
    of it give the extremum's time and value.  The last lobe counts once its extremum lies
    period_guess / 8 before the end.  A damped cosine about a constant offset has equally spaced
    extrema, so neither the damping nor an offset biases T.  Returns (T, n, [(t_k, a_k), ...]);
    T = 0 when fewer than two extrema are found."""
    t = np.asarray(t, dtype=float)
    a = np.asarray(a, dtype=float)
    if t.size < 8:
        return 0.0, 0, []
    c = a - np.mean(a)
    thr = 0.25 * float(np.max(np.abs(c)))
    if thr <= 0.0:
        return 0.0, 0, []
    state = 1.0 if c[0] >= 0 else -1.0
    starts, states = [0], [state]
    for j in range(1, t.size):
        if state > 0 and c[j] < -thr or state < 0 and c[j] > thr:
            state = -state
            starts.append(j)
            states.append(state)
    starts.append(t.size)
    half = 0.05 * period_guess
    ext = []
    for lobe, (lo, hi) in enumerate(zip(starts[:-1], starts[1:])):
        if lobe == 0:
            continue
        j = lo + int(np.argmax(states[lobe] * c[lo:hi]))
        if t[j] <= t_min or (hi == t.size and t[-1] - t[j] < 0.125 * period_guess):
            continue
        near = np.flatnonzero(np.abs(t - t[j]) <= half)
        tk, ak = t[j], a[j]
        if near.size >= 3:
            tt = t[near] - t[j]
            p2, p1, p0 = np.polyfit(tt, a[near], 2)
            if p2 != 0.0:
                dt_v = -p1 / (2.0 * p2)
                if abs(dt_v) <= half:
                    tk, ak = t[j] + dt_v, p0 + p1 * dt_v + p2 * dt_v * dt_v
        ext.append((float(tk), float(ak)))
    if len(ext) < 2:
        return 0.0, len(ext), ext
    T = 2.0 * (ext[-1][0] - ext[0][0]) / (len(ext) - 1)
    return float(T), len(ext), ext


class CapillaryWave(SceneBase):
    """A standing capillary wave between two layers in a periodic box: period vs Lamb's dispersion relation."""

    name = "capillary_wave"
    Params = CapillaryWaveParams
    diagnostic_names = ("wave_amplitude", "wave_period", "wave_period_error")

    def __init__(self, params=None):
        super().__init__(params)
        self._t: list[float] = []
        self._a: list[float] = []

    # -- geometry and reference ------------------------------------------------------------------
    def default_dx(self) -> float:
        return self.params.wavelength / self.params.particles_across

    @property
    def k(self) -> float:
        return 2.0 * math.pi / self.params.wavelength

    def depths(self) -> tuple[float, float]:
        """(d_w, d_n) [m]: each interface's distance to the mirror planes of the two layers."""
        H = getattr(self, "_height", self.params.height)
        return 0.25 * H, 0.25 * H

    def omega_reference(self) -> float:
        """Inviscid omega [rad/s] (Lamb §267 with finite depths)."""
        P = self.params
        d_w, d_n = self.depths()
        return inviscid_omega(self.k, P.sigma, P.rho_w, P.rho_n, d_w, d_n)

    def period_reference(self) -> float:
        return 2.0 * math.pi / self.omega_reference()

    def viscous_mode(self) -> complex:
        """s = -gamma + i omega of the viscous normal mode (Chandrasekhar 1961, ch. X; see the references)."""
        P = self.params
        d_w, d_n = self.depths()
        return viscous_normal_mode(self.k, P.sigma, P.rho_w, P.rho_n, P.mu_w, P.mu_n, d_w, d_n)

    def build(self, sim) -> SceneSetup:
        from porescale.geometry import square_lattice

        P = self.params
        L = P.wavelength
        nx = max(int(round(L / sim.dx)), 1)
        if abs(nx * sim.dx - L) > 1e-9 * L:
            from porescale.errors import ConfigError

            raise ConfigError([f"resolution.dx: {sim.dx:g} m does not divide the wavelength {L:g} m "
                               f"(the box must be periodic in x); use wavelength / integer"])
        ny = 2 * max(int(round(0.5 * P.height / sim.dx)), 1)  # even: the lattice is mirror-symmetric
        self._height = ny * sim.dx
        H = self._height
        pos = square_lattice((0.0, 0.0), (L, H), sim.dx)
        eta = P.amplitude * np.cos(self.k * pos[:, 0])
        wet = (pos[:, 1] > 0.25 * H - eta) & (pos[:, 1] < 0.75 * H + eta)
        phase = np.where(wet, int(Phase.WETTING), int(Phase.NONWETTING)).astype(np.int8)
        rho = {Phase.WETTING: P.rho_w, Phase.NONWETTING: P.rho_n}
        mu = {Phase.WETTING: P.mu_w, Phase.NONWETTING: P.mu_n}
        ps = ParticleSet.from_arrays(pos, phase, sim.dx ** 2, rho, mu)
        self._t, self._a = [], []
        s = self.viscous_mode()
        notes = [f"capillary wave: lambda = {L:g} m, box height {H:g} m ({nx} x {ny} particles), a = {P.amplitude:g} m "
                 f"= {P.amplitude / sim.dx:.2f} dx, k a = {self.k * P.amplitude:.3f}",
                 f"reference period (Lamb §267, depths {0.25 * H:g} m): T = {self.period_reference():.6g} s; "
                 f"viscous normal mode: T = {2 * math.pi / s.imag:.6g} s "
                 f"({2 * math.pi / s.imag / self.period_reference() - 1:+.2%}), gamma = {-s.real:.3g} 1/s"]
        return SceneSetup(ps, (0.0, 0.0), (L, H), periodic=(True, True), sigma=P.sigma, notes=notes)

    # -- measurement -------------------------------------------------------------------------------
    def amplitude(self, sim) -> float:
        """First Fourier mode of the phase distribution [m] (the anti-phase interface amplitude)."""
        p = sim.particles
        f = p.real_fluid_mask
        sgn = np.where(p.phase[f] == int(Phase.WETTING), 1.0, -1.0)
        return float(np.sum(sgn * p.volume[f] * np.cos(self.k * p.position[f, 0])) / (2.0 * self.params.wavelength))

    def _period(self) -> tuple[float, int, list]:
        return extrema_period(np.array(self._t), np.array(self._a), self.period_reference())

    def diagnostics(self, sim) -> dict[str, float]:
        a = self.amplitude(sim)
        if not self._t or sim.time > self._t[-1]:
            self._t.append(float(sim.time))
            self._a.append(a)
        T, n, _ = self._period() if sim.time > 0.4 * self.period_reference() else (0.0, 0, [])
        err = (T - self.period_reference()) / self.period_reference() if T > 0 else 0.0
        return {"wave_amplitude": a, "wave_period": T, "wave_period_error": err}

    def reference_errors(self, sim) -> dict[str, float]:
        T_ref = self.period_reference()
        T, n, ext = self._period()
        s = self.viscous_mode()
        out = {"wave_period_reference": T_ref, "wave_period_viscous": 2.0 * math.pi / s.imag,
               "wave_viscous_shift": 2.0 * math.pi / s.imag / T_ref - 1.0, "wave_gamma_viscous": -s.real,
               "wave_amplitude_initial": self._a[0] if self._a else float("nan"), "wave_extrema": float(n)}
        if T > 0:
            out.update({"wave_period": T, "wave_period_error": (T - T_ref) / T_ref})
            mean = float(np.mean(self._a))
            amps = np.array([abs(e[1] - mean) for e in ext])
            times = np.array([e[0] for e in ext])
            if n >= 2 and np.all(amps > 0):
                out["wave_gamma_measured"] = float(-np.polyfit(times, np.log(amps), 1)[0])
        return out

    def summary(self, sim) -> dict:
        return {"wave_extrema": [list(e) for e in self._period()[2]]}


@hookimpl
def porescale_scenes():
    return [CapillaryWave]
