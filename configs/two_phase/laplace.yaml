# A square drop of the non-wetting phase (side 0.6) in a periodic unit box of the wetting phase
# relaxes to a circle of the same area, R = side / sqrt(pi) = 0.3385; 2D Laplace jump sigma / R.
# sigma = 1, rho = 1, mu = 0.05 in both phases; 60 across gives R / dx = 20.3 (target: <= 2 %).
scene:
  name: laplace
  params: {box: 1.0, side: 0.6, sigma: 1.0, rho_w: 1.0, rho_n: 1.0, mu_w: 0.05, mu_n: 0.05, particles_across: 60}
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
  t_end: 1.0
output:
  dir: out/laplace
  every: 200
