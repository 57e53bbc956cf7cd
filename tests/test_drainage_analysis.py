"""The resistance models of Kunz Sect. 5 (Eq. 37-38) applied to a saturation history."""

import numpy as np
import pytest

from porescale.analysis.drainage import ML_PER_MIN, resistance_time, volume_flux


def _linear_history(q_ml_min=0.88, pore_volume=2.5e-3 * 1e-3 * 1e-4 * 0.6, n=201):
    """S_w falling from 1 at the constant flux q (0.88 ml/min: Kunz's simulated single-phase flux)."""
    q = q_ml_min * ML_PER_MIN
    t_end = 0.5 * pore_volume / q  # half the pore volume displaced
    t = np.linspace(0.0, t_end, n)
    return t, 1.0 - q * t / pore_volume, q, pore_volume


def test_volume_flux_of_a_linear_history_is_the_flux():
    """Central differences are exact on a linear function (up to rounding, 1e-12)."""
    t, s, q, vp = _linear_history()
    assert np.allclose(volume_flux(t, s, vp), q, rtol=1e-9)


def test_rsp_alone_stretches_time_by_one_plus_a():
    """Eq. 37: 1/V_RSP = (1 + a)/V_SIM, so every interval lasts (1 + a) times longer (2.75 for
    Kunz's a = 1.75, the measured/simulated single-phase flux ratio 0.88/0.32)."""
    t, s, _, vp = _linear_history()
    t_mod = resistance_time(t, s, vp, a=1.75)
    assert np.allclose(t_mod, 2.75 * t, rtol=1e-12, atol=0.0)


def test_rcl_power_law_at_constant_flux():
    """Eq. 38 at a constant simulated flux Q (in ml/min): the stretch is
    Q [(1 + a)/Q + b ((1 + a)/Q)^c] = (1 + a) + b (1 + a)^c Q^(1 - c), exactly, for every interval.
    With Kunz's b = 7.8e-3, c = 2.5 and Q = 0.88 ml/min: 2.75 + 0.1185 = 2.8685."""
    t, s, q, vp = _linear_history()
    a, b, c = 1.75, 7.8e-3, 2.5
    qu = q / ML_PER_MIN
    stretch = (1 + a) + b * (1 + a) ** c * qu ** (1 - c)
    assert stretch == pytest.approx(2.8685, abs=2e-4)
    t_mod = resistance_time(t, s, vp, a=a, b=b, c=c)
    assert np.allclose(t_mod, stretch * t, rtol=1e-9)
    # a slower simulated process is slowed down more by the contact-line resistance (c > 1)
    t2, s2, q2, _ = _linear_history(q_ml_min=0.088)
    st2 = resistance_time(t2, s2, vp, a=a, b=b, c=c)[-1] / t2[-1]
    assert st2 > stretch


def test_stalled_intervals_keep_the_rsp_stretch():
    """Where the saturation does not fall there is no displacement to slow down: (1 + a)."""
    t = np.linspace(0, 1, 11)
    s = np.where(t < 0.5, 1.0 - 0.1 * t, 0.95)
    t_mod = resistance_time(t, s, 1.0, a=1.0, b=1e-3, c=2.0)
    assert np.allclose(np.diff(t_mod)[-3:], 2.0 * 0.1)


def test_relaxed_states_rebuilt_from_diagnostics():
    """A synthetic quasistatic record as the engine writes it, dt = 1: the relaxation starts at the
    end of step 10 (qs_relaxing = 1 from step 10), the state is recorded at step 29 (stage 0 -> 1,
    relaxing 0 again; t_relax = 19); the second relaxation runs from step 40 to the state at 59.
    With average_fraction 0.25 the controller samples at steps with t - t0 >= 14.25, i.e. 25-29
    and 55-59, the plane pressure before its update: the diagnostics' dp one step earlier
    (100 + step for the first relaxation, 300 for the second)."""
    from porescale.analysis.drainage import relaxed_states_from_diagnostics

    n = 70
    t = np.arange(n, dtype=float)
    relaxing = np.zeros(n)
    relaxing[10:29] = 1.0
    relaxing[40:59] = 1.0
    stage = np.zeros(n)
    stage[29:] = 1.0
    stage[59:] = 2.0
    s_w = np.linspace(1.0, 0.8, n)
    dp = 100.0 + t
    dp[39:60] = 300.0
    out = relaxed_states_from_diagnostics(t, stage, relaxing, s_w, dp, t_relax=19.0, average_fraction=0.25)
    assert [o["stage"] for o in out] == [1, 2]
    assert out[0]["p_c"] == pytest.approx(np.mean(100.0 + np.arange(24, 29)))
    assert out[1]["p_c"] == pytest.approx(300.0) and out[1]["S_w"] == pytest.approx(s_w[59])
