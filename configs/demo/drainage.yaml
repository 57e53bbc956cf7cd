# The default demo (`make demo`): water drives FC-43 out of a three-pillar micro-model (1-3 min).
# A small two-phase drainage with the reference model set of
# configs/kunz2015/mini_drainage.yaml (dfdi + csf + clf + bonet_lok +
# morris_wall + mirrored_dirichlet + hele_shaw + vertical_curvature + xu2009 shifting) and Kunz's
# fluids, depth (a = 100 um), contact angle (45 deg) and drive (dp = 1.86 kPa, Sect. 4.2.2).  Only
# the geometry, the resolution and the run length are smaller: water (non-wetting) pushes FC-43
# (wetting) through three pillars in a 0.64 mm x 0.5 mm porous part behind a 0.2 mm inflow
# channel, at dx = 20 um (25 spacings across; 1990 particles, walls and ghosts included), until
# breakthrough at the outlet (~1200 steps, ~4.5 ms).
# Pillars [x, y, r] (um, x from the start of the porous part):
#   column A: (170, 250, 100)                 gaps to the walls 150 / 150
#   column B: (420, 120, 60), (420, 380, 60)  gaps 60 / 140 / 60 (bottom wall, between, top wall)
#   A to B: two 122 um throats.
# Entry pressures by Eq. 29-30, sigma cos(theta0) (2/b + 2/a) (printed, without a run, by
# python -m porescale.analysis.throat_occupancy --config configs/demo/drainage.yaml):
#   150 um: 1296 Pa, 140 um: 1333 Pa, 122 um: 1417 Pa  -> below dp = 1860 Pa: five throats can open;
#   60 um: 2074 Pa                                        -> above dp: the two wall gaps of column B
#                                                            stay closed (capillary barriers).
# Measured in five runs (not bit-reproducible; python -m porescale.analysis.throat_occupancy
# out/demo/drainage): breakthrough at 4.43-4.64 ms after 1211-1267 steps, S_w = 0.30-0.33, and
# every time 5 of the 7 throats invaded (the five below dp), the two 60 um ones not.
# This is a coarse picture: the throats are 3-7.5 spacings wide and the interface (about 4h =
# 170 um) is as wide as a throat; configs/kunz2015/mini_drainage.yaml is the same physics at
# dx = 10 um (five pillars, 18 CPU minutes).
scene:
  name: micromodel_drainage
  params: {geometry: pillars, length: 0.64e-3, width: 0.5e-3, inflow_length: 0.2e-3,
           pillars: [[170.0e-6, 250.0e-6, 100.0e-6], [420.0e-6, 120.0e-6, 60.0e-6], [420.0e-6, 380.0e-6, 60.0e-6]],
           dp: 1.86e3, p_out: 1.0e3, sigma: 0.055, theta0: 45.0,
           rho_w: 1800.0, mu_w: 4.7e-3, rho_n: 1000.0, mu_n: 1.0e-3}
resolution:
  dx: 20.0e-6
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
  controllers: [breakthrough_stop]
  params:
    pyamg_bicgstab: {tol: 1.0e-6, reuse: same_shape, backend: numba, fallback: direct}
    clf: {angle: wall_colour}
    hele_shaw: {depth: 100.0e-6, implicit: false}
    vertical_curvature: {depth: 100.0e-6, theta0_deg: 45.0}
    interfacial_areas: {depth: 100.0e-6, theta0: 45.0, region: porous}
    breakthrough_stop: {boundary: outlet, distance: 3.0}
time:
  t_end: 0.03
output:
  dir: out/demo/drainage
  every: 100
