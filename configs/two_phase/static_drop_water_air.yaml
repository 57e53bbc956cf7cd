# A water drop in air at rest (density ratio 1000, viscosity ratio 100): R = 1 mm in a periodic
# 4 mm box, sigma = 0.072 N/m, 50 x 50 particles; Laplace jump sigma / R = 72 Pa.  The drop is the
# non-wetting phase n.  Standard projection: the incremental one grows spurious currents at this
# density ratio (measured: Ca 1.4e-2 after 300 steps against 1.1e-3 standard).
scene:
  name: static_drop
  params: {box: 4.0e-3, radius: 1.0e-3, sigma: 0.072, rho_w: 1.0, rho_n: 1000.0, mu_w: 1.0e-5, mu_n: 1.0e-3,
           particles_across: 50}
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
    pyamg_bicgstab: {tol: 1.0e-6, reuse: same_shape}
    # the density-scaled delta puts the force on the water side of the band, where each particle's
    # own curvature 1/r is larger than 1/R, so the jump comes out high by <s>/R (~0.4 h/R).
    # at_interface moves each particle's curvature to the interface, kappa / (1 + s kappa); two
    # Shepard passes of kappa over the band keep Ca low. Mean jump over steps 200-3000 at R/dx = 12.5:
    # +9.3 % (neither), +5.8 % (smoothing), -1.9 % (both) (docs/stability.md, "Water in air")
    csf: {curvature_smoothing: 2, at_interface: true}
time:
  t_end: 1.0
  max_steps: 10000
output:
  dir: out/static_drop_water_air
  every: 1000
