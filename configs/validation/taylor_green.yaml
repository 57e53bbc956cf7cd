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
  scheme: df
  pressure_solver: pyamg_bicgstab
  shifting: xu2009
  params:
    # relative PPE residual 1e-2: decay, L1 and pressure errors are unchanged from 1e-6 to 1e-2
    # (measured, docs/performance.md); a warm start begins near 5e-2, so ~1.6 iterations a step
    pyamg_bicgstab: {tol: 1.0e-2, reuse: same_shape, backend: numba}
time:
  t_end: 2.0
  dt: 0.005
output:
  dir: out/taylor_green
  every: 50
