# Quasistatic drainage (Kunz et al. 2015, Sect. 4.2.3) of the small micro-model of
# mini_drainage.yaml: the inlet pressure is PI-controlled to a mean inflow velocity of 1e-2 m/s
# (the scene's dp = 1 kPa is only its starting value); each time S_w of the porous part has
# dropped by 5 %, the set point is 0 for t_relax = 4e-3 s and p_c = p_in - p_out, averaged over
# the last 20 % of the relaxation (average_fraction), is recorded with S_w
# (summary.json -> controllers.quasistatic_drainage.relaxed_states); after 6 relaxations the run
# stops.  Kunz relax for 1e-2 s; 4e-3 s is 3,100 steps: on one throat (quasistatic_throat.yaml)
# 4 ms relaxed to +2.3 % of Eq. 29-30 and 2 ms to +2.8 %, so the points sit a few per cent high.
# Cost (measured, one thread): 42,120 steps to t = 54.5 ms, 5066 s CPU (1.4 h), 5895 s wall
# (docs/validation/30-drainage.md, section 6b).
# Gains (docs/models.md, Controllers): R ~ 9e3 Pa s/m (the dynamic run: ~460 Pa above p_c drove
# 5 cm/s), rho L ~ 1.7 kg/m^2, dt ~ 1.3e-6 s: dt (k_p + R) / (rho L) ~ 0.015; integral time 2 ms.
# Geometry, fluids and models: mini_drainage.yaml (its header).
scene:
  name: micromodel_drainage
  params: {geometry: pillars, length: 0.8e-3, width: 0.5e-3, inflow_length: 0.3e-3,
           pillars: [[170.0e-6, 250.0e-6, 100.0e-6], [420.0e-6, 150.0e-6, 60.0e-6], [420.0e-6, 375.0e-6, 55.0e-6],
                     [650.0e-6, 140.0e-6, 65.0e-6], [650.0e-6, 360.0e-6, 55.0e-6]],
           dp: 1.0e3, p_out: 1.0e3, sigma: 0.055, theta0: 45.0,
           rho_w: 1800.0, mu_w: 4.7e-3, rho_n: 1000.0, mu_n: 1.0e-3}
resolution:
  dx: 10.0e-6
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
  diagnostics: [interfacial_areas]
  controllers: [quasistatic_drainage]
  params:
    # fallback: a PPE that a fresh AMG + BiCGStab leaves above tol is solved once by sparse LU
    # (the five-pillar drainage at dx = 8.33 um stopped at step 4284 without it; docs/validation/30-drainage.md)
    pyamg_bicgstab: {tol: 1.0e-6, reuse: same_shape, backend: numba, fallback: direct}
    clf: {angle: wall_colour}
    hele_shaw: {depth: 100.0e-6, implicit: false}
    vertical_curvature: {depth: 100.0e-6, theta0_deg: 45.0}
    interfacial_areas: {depth: 100.0e-6, theta0: 45.0, region: porous}
    quasistatic_drainage: {boundary: inlet, reference: outlet, setpoint: 1.0e-2, kp: 1.0e4, ki: 5.0e6,
                           delta_s: 0.05, t_relax: 4.0e-3, stages: 6}
time:
  t_end: 0.2
output:
  dir: out/kunz2015/mini_quasistatic
  every: 500
