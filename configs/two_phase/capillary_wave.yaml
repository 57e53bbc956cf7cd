# A standing capillary wave, no gravity (scene capillary_wave, porescale/builtin/scenes/capillary_wave.py):
# a layer of the wetting phase, height / 2 thick, in the non-wetting phase, in a box periodic in x
# and y, one wavelength wide (lambda = 1 m, height 1 m, 40 x 40 particles).  The two interfaces
# start at rest at y = 3/4 + a cos(k x) and y = 1/4 - a cos(k x), a = 0.02 m = 0.8 dx (k a = 0.126;
# the lattice staircase carries a first Fourier mode of 0.0258 m = 1.03 dx), and move in
# anti-phase, so each sees layers of depth d = 1/4 bounded by mirror planes.  Reference (Lamb,
# Hydrodynamics, §267, finite depths): omega^2 = sigma k^3 / (rho_w coth(k d) + rho_n coth(k d)),
# T = 0.5891 s for sigma = 1, rho = 1.  nu = 1e-5 in both phases: the viscous normal mode
# (Chandrasekhar 1961, ch. X; Prosperetti 1981) is 0.23 % slower, gamma = 0.025 1/s.
# t_end = 1.4 s: the extrema at T/2, T, 3T/2 give the period (diagnostic wave_period, summary
# reference_errors.wave_period_error).
# Reference model set of the static drop, with its parameters (xu2009 C = 0.3, csf normal_ramp
# 0.1, incremental dfdi, pyamg_bicgstab numba / same_shape, tol 1e-2).  Measured, one thread: the
# SPH wave is slow, +20.4 % / +17.0 % / +11.9 % / +10.4 % at 32 / 40 / 60 / 80 across; the first
# half-period barely changes from 60 to 80 across, so most of the error is not the spacing but
# the shifting (xu2009 C = 0.04: +10.8 % at 40 across, +5.8 % at 60, but at 60 across it grows
# unstable after t = 1.1 s; no shifting: blow-up at t = 0.67 s).  docs/validation/23-capillary-time-step.md.
scene:
  name: capillary_wave
  params: {wavelength: 1.0, height: 1.0, amplitude: 0.02, sigma: 1.0, rho_w: 1.0, rho_n: 1.0,
           mu_w: 1.0e-5, mu_n: 1.0e-5, particles_across: 40}
resolution:
  h_over_dx: 2.1
models:
  kernel: wendland_c2
  correction: bonet_lok
  scheme: dfdi
  pressure_solver: pyamg_bicgstab
  surface_tension: csf
  shifting: xu2009
  params:
    dfdi: {projection: incremental}
    xu2009: {C: 0.3}
    csf: {normal_ramp: 0.1}
    pyamg_bicgstab: {tol: 1.0e-2, reuse: same_shape, backend: numba}
time:
  t_end: 1.4
output:
  dir: out/capillary_wave
  every: 200
