"""Post-processing of the drainage runs (Kunz et al. 2015, Sect. 4.2.2-4.2.3 and Sect. 5).

* :func:`resistance_time` -- the additional flow resistances of Sect. 5, applied to a simulated
  saturation history S_w(t): the displaced volume is the same, only the volume flux changes, so
  each interval of the history is stretched by V_sim / V_mod:

      Eq. 37 (RSP):      1 / V_RSP = 1 / V_SIM + a / V_SIM                     (a = 1.75)
      Eq. 38 (RSP+RCL):  1 / V_RSP+RCL = 1 / V_RSP + b (1 / V_RSP)^c         (b = 7.8e-3, c = 2.5)

  Eq. 37 alone is a uniform stretch of time by 1 + a (2.75: the measured/simulated flux ratio of
  single-phase flow, 0.32 vs 0.88 ml/min).  Eq. 38 is not dimensionally homogeneous for c != 1;
  Kunz do not state the unit of the flux.  We read it in ml/min, the unit in which they quote the
  fluxes (``flux_unit``), and say so wherever the result is shown.
* :func:`volume_flux` -- V = -dS_w/dt V_pore from the saturation history (central differences
  on the sampled history, after an optional running mean).
"""

from __future__ import annotations

import numpy as np

#: m^3/s per ml/min
ML_PER_MIN = 1e-6 / 60.0


def volume_flux(t: np.ndarray, s_w: np.ndarray, pore_volume: float, smooth: int = 1) -> np.ndarray:
    """Displaced volume flux -dS_w/dt * pore_volume [m^3/s] at the samples of the history.

    ``pore_volume`` is the pore volume of the region where S_w is measured (area x depth a in a
    2D run with a depth).  ``smooth`` > 1 takes a centred running mean of that many samples of
    S_w first (the SPH saturation moves in steps of one particle volume)."""
    t = np.asarray(t, dtype=float)
    s = np.asarray(s_w, dtype=float)
    if smooth > 1:
        k = np.ones(int(smooth)) / int(smooth)
        pad = int(smooth) // 2
        s = np.convolve(np.pad(s, (pad, int(smooth) - 1 - pad), mode="edge"), k, mode="valid")
    return -np.gradient(s, t) * pore_volume


def resistance_time(t: np.ndarray, s_w: np.ndarray, pore_volume: float, a: float = 1.75, b: float = 0.0,
                    c: float = 2.5, flux_unit: float = ML_PER_MIN, smooth: int = 1,
                    min_flux: float | None = None) -> np.ndarray:
    """The times at which the modified process (Eq. 37, plus Eq. 38 when b > 0) reaches the
    saturations of the simulated history ``s_w(t)``.

    Per interval [t_k, t_k+1] with simulated flux V_SIM (mean of its end points), the modified
    interval is (t_k+1 - t_k) * V_SIM / V_mod, 1/V_mod = (1 + a)/V_SIM + b ((1 + a)/V_SIM)^c
    with the fluxes in ``flux_unit`` for the power law.  Intervals where the simulated flux is not
    positive (the saturation rises or stalls) keep their length times (1 + a): there is no
    displacement whose speed could be changed (``min_flux`` [m^3/s], default 1e-6 of the largest
    flux, is the threshold).
    """
    t = np.asarray(t, dtype=float)
    q = volume_flux(t, s_w, pore_volume, smooth=smooth)
    q_mid = 0.5 * (q[1:] + q[:-1])
    dt = np.diff(t)
    thr = (1e-2 * float(np.max(q)) if q.size and np.max(q) > 0 else 0.0) if min_flux is None else float(min_flux)
    stretch = np.full(dt.shape, 1.0 + a)
    ok = q_mid > thr
    if b > 0.0 and np.any(ok):
        inv_rsp = (1.0 + a) / (q_mid[ok] / flux_unit)  # 1/V_RSP in 1/flux_unit
        inv_mod = inv_rsp + b * inv_rsp ** c
        stretch[ok] = (q_mid[ok] / flux_unit) * inv_mod
    return np.concatenate([[t[0]], t[0] + np.cumsum(dt * stretch)])


def relaxed_states_from_diagnostics(time: np.ndarray, stage: np.ndarray, relaxing: np.ndarray, s_w: np.ndarray,
                                    dp: np.ndarray, t_relax: float, average_fraction: float) -> list[dict]:
    """The relaxed states of a ``quasistatic_drainage`` run rebuilt from its per-step diagnostics
    (``qs_stage``, ``qs_relaxing``, ``qs_S_w``, p_in - p_out), for a run that ended before writing
    its summary.  The engine records a step's diagnostics after the controllers' ``after_step``:
    the first step with ``qs_relaxing`` = 1 is the one whose end started the relaxation
    (t0 = its time), and a state is recorded at the step where ``qs_stage`` increments.  The
    controller samples the plane pressure before it updates it, i.e. the value the diagnostics
    show one step earlier; p_c is the dt-weighted mean of those samples over the steps with
    t - t0 >= (1 - average_fraction) t_relax, as in ``QuasistaticDrainage.after_step``."""
    time = np.asarray(time, dtype=float)
    stage = np.asarray(stage, dtype=float)
    relaxing = np.asarray(relaxing, dtype=float) > 0.5
    dp = np.asarray(dp, dtype=float)
    dts = np.diff(time, prepend=time[0])
    out = []
    for k in np.flatnonzero(np.diff(stage) > 0.5) + 1:
        j = k - 1
        while j > 0 and relaxing[j - 1]:
            j -= 1
        t0 = time[j]
        m = np.arange(j + 1, k + 1)
        m = m[time[m] - t0 >= (1.0 - average_fraction) * t_relax]
        w = dts[m]
        pc = float(np.sum(w * dp[m - 1]) / np.sum(w)) if m.size and np.sum(w) > 0 else float(dp[k - 1])
        out.append({"stage": int(stage[k]), "time": float(time[k]), "S_w": float(s_w[k]), "p_c": pc,
                    "rebuilt_from_diagnostics": True})
    return out
