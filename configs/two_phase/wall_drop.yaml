# A drop of the wetting phase on a flat wall (closed box, wall particles on all sides) relaxes to
# the circular cap of Young's angle theta0; the angle is measured by a circle fit of the interface
# away from the wall.  Unit system: sigma = 1 N/m, rho = 1 kg/m^3, mu = 0.2 Pa s in both phases,
# R = 0.25 m (Ohnesorge mu / sqrt(rho sigma R) = 0.4), 20 particles across 2 R.
# Reference model set: CSF + CLF, DFDI, Xu shifting, Bonet-Lok, Morris walls.
scene:
  name: wall_drop
  params: {radius: 0.25, theta0: 45.0, sigma: 1.0, rho_w: 1.0, rho_n: 1.0, mu_w: 0.2, mu_n: 0.2, particles_across: 20}
resolution:
  h_over_dx: 2.1
models:
  kernel: wendland_c2
  correction: bonet_lok
  scheme: dfdi
  pressure_solver: pyamg_bicgstab
  surface_tension: csf
  contact_line: clf
  shifting: xu2009
  boundaries: [morris_wall]
  params:
    pyamg_bicgstab: {tol: 1.0e-6, reuse: same_shape}
time:
  t_end: 0.3   # 6 mu R / sigma: later the 45-deg drop drifts (docs/validation/21-contact-line.md)
output:
  dir: out/wall_drop
  every: 100
