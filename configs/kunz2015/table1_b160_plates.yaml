# Kunz et al. (2015) Sect. 4.2.1, Table 1: row 4, b = 160 um, no Hele-Shaw drag (plates; 1/s_1 = b^2/(pi^2 nu) = 2.6 ms)
# Periodic channel of width b = 160.0e-6 m between Morris no-slip walls, driven by dp = -10 Pa over
# l = b/3 (applied as the equivalent body force), no depth (plates: no Hele-Shaw drag).
# Reference: the reduced model (2D Stokes across b + Hele-Shaw drag, Eq. 25),
#   kappa_reduced = a^2/12 [1 - tanh(x)/x], x = sqrt(3) b/a   (b^2/12 for plates);
# print all rows with: python -m porescale.references.duct
# t_end = 2.1e-2 s: about 8 relaxation times 1/s_1 of the slowest mode from rest,
#   s_1 = nu pi^2 / b^2 + 12 nu / a^2, so the start-up transient is below 1e-3 of the mean velocity.
# Shifting (Xu et al. 2009, as Kunz): without it the plate case (Re ~ 64, shear displacement of
#   thousands of spacings by t_end) disorders and blows up.
scene:
  name: duct_permeability
  params: {width: 160.0e-6, depth: null, dp: -10.0, particles_across: 40, wall_layers: 5}
resolution:
  h_over_dx: 2.1
models:
  kernel: wendland_c2
  correction: bonet_lok
  scheme: df
  pressure_solver: pyamg_bicgstab
  boundaries: [morris_wall]
  shifting: xu2009
  params:
    # 1 + d_B/d_A <= 1 + 4.5/0.5 = 10 for a flat wall with 5 layers: no clamp (the plugin default,
    # stated here because the result depends on it).  Morris's clamp 1.5 under-enforces no-slip
    # (an O(dx) slip): kappa +2.2 % (b = 160 um), +3.0 % (80 um) at 40 across
    morris_wall: {beta_max: 10.0}
    xu2009: {C: 0.04}
    # relative PPE residual (1e-8 changes kappa_sim by < 1e-4 relative for b = 160 um)
    pyamg_bicgstab: {tol: 1.0e-6}
time:
  t_end: 2.1e-2
output:
  dir: out/kunz2015/table1_b160_plates
  every: 1000
