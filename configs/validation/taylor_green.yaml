# Decaying Taylor-Green vortex, periodic unit box, U = 1, Re = 100, 50 x 50 particles, to t = 2.
# Reference: max |v| = U exp(-8 pi^2 t / Re).  The peer comparison with PySPH 1.0b2 is in
# docs/performance.md (benchmarks/bench_taylor_green.py).
scene:
  name: taylor_green
  params: {U: 1.0, Re: 100.0, particles_per_side: 50}
resolution:
  h_over_dx: 2.1
models:
  kernel: wendland_c2
  correction: bonet_lok
  # the reference scheme (Hu & Adams 2007 / Kunz: density-invariant correction + divergence-free
  # projection), with the pressure-increment projection and the second-order viscous predictor
  # (docs/models.md; Euler's (nu k^2 dt)^2 / 2 per step is 0.3 % of max |v| by t = 2 here)
  scheme: dfdi
  pressure_solver: pyamg_bicgstab
  shifting: xu2009
  params:
    # increment weight 0.9: the pure increment (1) never damps the pressure modes that the
    # divergence does not see (L1 pressure error 27 % at t = 2); 0.9 damps them in ~10 steps
    dfdi: {projection: incremental, increment_weight: 0.9, viscous_time: ab2}
    # relative PPE residual 1e-2: decay, L1 and pressure errors are unchanged from 1e-6 to 1e-2
    # (measured on this case with the df scheme, docs/performance.md); 1-2 BiCGStab iterations a solve
    pyamg_bicgstab: {tol: 1.0e-2, reuse: same_shape, backend: numba}
time:
  t_end: 2.0
  dt: 0.005
output:
  dir: out/taylor_green
  every: 50
