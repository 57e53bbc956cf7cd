# A circular drop at rest in a periodic unit box (PySPH's periodic equilibrium rod): R = 0.25,
# sigma = 1, rho = 1 and nu = 0.05 in both phases, 50 x 50 particles; 2D Laplace jump 4.0.
# Reference model set of Kunz et al. (2015): CSF, DFDI, Xu shifting, Bonet-Lok.
scene:
  name: static_drop
  params: {box: 1.0, radius: 0.25, sigma: 1.0, rho_w: 1.0, rho_n: 1.0, mu_w: 0.05, mu_n: 0.05, particles_across: 50}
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
    # static drop over 1e4 steps (docs/validation/20-two-phase.md, "Why the spurious speed grows"):
    # the shift per step is C |v|max dt, the rate at which the steady spurious circulation disorders
    # the band, so C sets the equilibrium disorder (C = 0.04: smallest pair distance 0.65 dx, Ca up
    # to 1.7e-3); normal_ramp weights particles into the curvature sums continuously (the bursts
    # followed band-count changes; the force itself is not ramped, so the Laplace jump is unchanged).
    # Either alone still bursts above Ca = 1e-3; together Ca <= 5.8e-4 over steps 500-1e4.
    xu2009: {C: 0.3}
    csf: {normal_ramp: 0.1}
    # the relative residual of the increment: jump and Ca agree to 3 digits from 1e-6 to 1e-2 (static drop, t = 0.5)
    pyamg_bicgstab: {tol: 1.0e-2, reuse: same_shape, backend: numba}
time:
  t_end: 2.0
output:
  dir: out/static_drop
  every: 200
