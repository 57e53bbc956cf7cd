# The quasistatic protocol of Kunz Sect. 4.2.3 on a single throat, where the relaxed capillary
# pressure has an analytic value: the meniscus of throat_entry_pressure.yaml (water/FC-43, b = 160
# um, a = 100 um, theta0 = 45 deg, no gravity) is displaced by the PI control at 1 cm/s out through
# the wetting (bottom) plane until S_w has dropped by 5 %, relaxed at set point 0 for 4 ms, and
# p_c = p_top - p_bottom (averaged over the last 1 ms) is recorded; twice.  In a straight throat every relaxed state must carry
# the same p_c = sigma cos(theta0) (2/b + 2/a) = 1264 Pa (Eq. 29-30), whatever S_w.
# Measured: 1292.8 and 1293.8 Pa at S_w = 0.450 and 0.413 (+2.3 %; with 2 ms of
# relaxation 1299.1 / 1298.5 Pa, +2.8 %: the receding meniscus relaxes slowly); the held static
# meniscus of throat_entry_pressure.yaml reads +0.5 % (10 across) to +1.4 % (16 across).
# Cost: 10 across, ~1100 particles, dt = 2.6e-6 s, 6201 steps, 151 s on one core.
scene:
  name: static_meniscus
  params: {height: 640.0e-6, gap: 160.0e-6, h_w0: 320.0e-6, theta0: 45.0, sigma: 0.055, rho_w: 1800.0,
           rho_n: 1000.0, mu_w: 4.7e-3, mu_n: 1.0e-3, g: 0.0, p_top: 0.0, p_bottom: -1264.0,
           particles_across: 10}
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
  boundaries: [morris_wall, mirrored_dirichlet]
  dimension_reduction: [hele_shaw, vertical_curvature]
  controllers: [quasistatic_drainage]
  params:
    pyamg_bicgstab: {tol: 1.0e-6, reuse: same_shape}
    clf: {angle: wall_colour}
    hele_shaw: {depth: 100.0e-6}
    vertical_curvature: {depth: 100.0e-6, theta0_deg: 45.0}
    # drainage of the wetting phase = outflow through the bottom plane: a negative inflow set point
    quasistatic_drainage: {boundary: bottom, reference: top, setpoint: -1.0e-2, kp: 2.0e4, ki: 4.0e7,
                           window: 4, delta_s: 0.05, t_relax: 4.0e-3, stages: 2, average_fraction: 0.25}
time:
  t_end: 0.03
output:
  dir: out/kunz2015/quasistatic_throat
  every: 1000
