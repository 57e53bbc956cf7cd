# Two layers at rest in a periodic box (w below y = 0.5, n above): flat interfaces, zero
# curvature, so no surface force and no pressure jump.
scene:
  name: flat_interface
  params: {box: 1.0, sigma: 1.0, rho_w: 1.0, rho_n: 1.0, mu_w: 0.05, mu_n: 0.05, particles_across: 40}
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
    # the relative residual of the increment: jump and Ca agree to 3 digits from 1e-6 to 1e-2 (static drop, t = 0.5)
    pyamg_bicgstab: {tol: 1.0e-2, reuse: same_shape, backend: numba}
time:
  t_end: 0.2
output:
  dir: out/flat_interface
  every: 200
