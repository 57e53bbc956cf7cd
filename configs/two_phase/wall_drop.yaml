# A drop of the wetting phase on a flat wall (closed box, wall particles on all sides) relaxes to
# the circular cap of Young's angle theta0; the angle is measured by a circle fit of the interface
# away from the wall.  Unit system: sigma = 1 N/m, rho = 1 kg/m^3, mu = 0.2 Pa s in both phases,
# R = 0.25 m (Ohnesorge mu / sqrt(rho sigma R) = 0.4), 20 particles across 2 R.
# Reference model set: CSF + CLF, DFDI, Xu shifting, Bonet-Lok, Morris walls.  The CLF reads the
# angle from the Young-consistent wall colours and the CSF uses the same normals next to the wall
# (csf.contact_line_normals): with the fluid-only normals the CSF's curvature next to the wall
# gives a spurious line force that drove the 45-deg drop to 50-51 deg (docs/models.md).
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
    clf: {angle: wall_colour}
time:
  t_end: 3.0   # 60 mu R / sigma, 2500 steps: the long-time angle (docs/validation/21-contact-line.md)
output:
  dir: out/wall_drop
  every: 100
