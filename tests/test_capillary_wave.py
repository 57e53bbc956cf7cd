"""The capillary wave (scene ``capillary_wave``, configs/two_phase/capillary_wave.yaml): its
reference and its period against the dispersion relation.

Reference: the inviscid finite-depth dispersion relation omega^2 = sigma k^3 / (rho_1 coth(k d_1)
+ rho_2 coth(k d_2)) (Lamb, *Hydrodynamics*, 1932, §267 with the depths of §231), and the viscous
normal mode of ``porescale.references.capillary_wave`` (Lamb §348-351; Chandrasekhar 1961, ch. X;
Prosperetti, Phys. Fluids 24, 1217, 1981, for the initial-value problem) that bounds the viscous
shift of the period in the scene (0.23 % at nu = 1e-5).
"""

from __future__ import annotations

import json
import math
import time
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
CONFIG = ROOT / "configs" / "two_phase" / "capillary_wave.yaml"


def test_inviscid_reference_limits():
    """Lamb §267: deep layers give sigma k^3 / (rho_1 + rho_2); coth(k d) -> 1 at k d = 20; the
    default scene (k d = pi / 2) has T = 0.5891 s."""
    from porescale.references.capillary_wave import inviscid_omega, inviscid_period

    k = 2.0 * math.pi
    assert inviscid_omega(k, 1.0, 1.0, 2.0) == pytest.approx(math.sqrt(k ** 3 / 3.0), rel=1e-14)
    assert inviscid_omega(k, 1.0, 1.0, 2.0, 20.0 / k, 20.0 / k) == pytest.approx(math.sqrt(k ** 3 / 3.0), rel=1e-12)
    assert inviscid_period(1.0, 1.0, 1.0, 1.0, 0.25, 0.25) == pytest.approx(0.58912, abs=1e-5)


def test_viscous_normal_mode_limits():
    """The viscous normal mode (Chandrasekhar 1961, ch. X, here with free-slip mirror planes):
    * nu -> 0 (1e-10): the inviscid omega within 1e-4 and gamma -> 0;
    * a free surface (rho_2 = 1e-6 rho_1, mu_2 -> 0) at eps = nu k^2 / omega = 2.5e-4: Lamb's
      (§348) gamma = 2 nu k^2 within 3 % (its next correction is O(sqrt(eps)) relative, 1.6 %
      here) and no frequency shift beyond 1e-3;
    * two equal fluids: the interfacial vortical layer (Lamb §351) damps at gamma / omega ~ 0.39
      sqrt(eps), and shifts the frequency by about as much (within 10 % of gamma / omega at
      eps = 3.7e-5), which is what bounds the scene's viscous shift: 0.23 % at the default nu = 1e-5.
    """
    from porescale.references.capillary_wave import inviscid_omega, viscous_normal_mode

    k = 2.0 * math.pi
    w0 = inviscid_omega(k, 1.0, 1.0, 1.0, 0.25, 0.25)
    s = viscous_normal_mode(k, 1.0, 1.0, 1.0, 1e-10, 1e-10, 0.25, 0.25)
    assert abs(s.imag / w0 - 1.0) < 1e-4 and -s.real < 1e-4 * w0

    nu = 1e-4
    wf = inviscid_omega(k, 1.0, 1.0, 1e-6)
    s = viscous_normal_mode(k, 1.0, 1.0, 1e-6, nu, 1e-12)
    assert -s.real == pytest.approx(2.0 * nu * k * k, rel=0.03)
    assert abs(s.imag / wf - 1.0) < 1e-3

    s = viscous_normal_mode(k, 1.0, 1.0, 1.0, 1e-5, 1e-5, 0.25, 0.25)
    eps = 1e-5 * k * k / w0
    gamma = -s.real / w0
    assert gamma == pytest.approx(0.39 * math.sqrt(eps), rel=0.03)
    shift = 2.0 * math.pi / s.imag / (2.0 * math.pi / w0) - 1.0
    assert shift == pytest.approx(gamma, rel=0.1)
    assert 0.0 < shift < 0.003


def test_extrema_period_on_a_damped_cosine():
    """The period from the extrema of a(t): on 0.003 + 0.02 e^{-0.3 t} cos(2 pi t / T) with noise
    of 0.5 % of the amplitude, over 2.3 periods sampled at T / 490 (the scene's step), within
    0.2 % of T; an offset and damping do not bias it (equally spaced extrema)."""
    from porescale.builtin.scenes.capillary_wave import extrema_period

    T = 0.65
    t = np.arange(0.0, 2.3 * T, T / 490)
    rng = np.random.default_rng(1)
    a = 0.003 + 0.02 * np.exp(-0.3 * t) * np.cos(2 * np.pi * t / T) + 1e-4 * rng.standard_normal(t.size)
    Tm, n, ext = extrema_period(t, a, period_guess=0.59)
    assert n == 4 and Tm == pytest.approx(T, rel=2e-3)
    assert extrema_period(t[: t.size // 5], a[: t.size // 5], 0.59)[0] == 0.0  # under half a period: none


def test_period_against_the_dispersion_relation(tmp_path):
    """The coarse wave (40 across, a = 0.02 = 0.8 dx, t = 1.2 s: the extrema at T/2, T, 3T/2) with
    the reference model set of the static drop oscillates with a period within 19 % of Lamb's
    inviscid relation, and is longer than it.

    Measured (one thread, the config as shipped, to t = 1.4 s): +17.0 % at 40 across, +11.9 % at
    60 (and +20.4 % at 32, +10.4 % at 80 from two extrema); this test's run to 1.2 s: +17.4 %.
    All far above the viscous shift (+0.23 %).  The error is the method's, a third of it the
    xu2009 shifting at the drop's C = 0.3 (C = 0.04: +10.8 % at 40 across;
    docs/validation/23-capillary-time-step.md), so no resolution that fits a unit test comes near
    the relation; what the test can hold is the number measured here.  The bound 19 % is that
    +17.4 % plus 1.6 points: repeated runs of the same config to 1.4 s gave +16.8 %, +17.0 % and
    +17.7 % (pyamg's AMG setup draws an unseeded random vector), so 19 % is 1.3 points above the
    largest value seen.  It fails for the regressions measured while
    building the case: 32 instead of 40 across (+20.4 %), the standard instead of the incremental
    projection (+21.0 %, run to 1.1 s), a run without shifting (blow-up at t = 0.67 s, status
    failed); and it would for a surface tension that lost its curvature (no oscillation: fewer
    than 3 extrema).
    Runtime about 35-50 s on one thread (1000 steps, 1600 particles)."""
    from porescale.config import load_config
    from porescale.engine import Simulation

    res = load_config(CONFIG, ["time.t_end=1.2", "output.every=100000"])
    sim = Simulation(res, out_dir=tmp_path / "wave")
    t0 = time.perf_counter()
    summary = sim.run()
    wall = time.perf_counter() - t0
    assert summary["status"] == "finished"
    ref = summary["reference_errors"]
    assert ref["wave_extrema"] >= 3
    assert ref["wave_period_reference"] == pytest.approx(0.58912, abs=1e-5)
    err = ref["wave_period_error"]
    assert 0.0 < err < 0.19, f"period {ref['wave_period']:.4f} s vs {ref['wave_period_reference']:.4f} s: {err:+.2%}"
    # the same number is in the run's diagnostics table (the last row's running estimate)
    from porescale.io import open_run

    d = open_run(tmp_path / "wave" / "run.h5").diagnostics
    assert float(d["wave_period_error"][-1]) == pytest.approx(err, rel=1e-9)
    assert abs(float(d["wave_amplitude"][0]) - 0.0258) < 5e-4  # the lattice's first mode of a = 0.02
    print(f"capillary wave: period error {err:+.3%}, {int(d['step'][-1])} steps, {wall:.1f} s")
    json.dumps(ref)  # finite, serialisable
