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
    pyamg_bicgstab: {tol: 1.0e-6, reuse: same_shape}
time:
  t_end: 0.2
output:
  dir: out/flat_interface
  every: 200
