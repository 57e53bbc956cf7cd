# A small micro-model for a dynamic drainage that runs to breakthrough in ~18 CPU minutes on one
# thread (measured: 7099 steps, 1064 s CPU, 1145 s wall; docs/validation/30-drainage.md): NOT Kunz's
# geometry (Kunz et al. 2015, Fig. 1, is not published as data), but his fluids, depth, contact
# angle and pressure difference (Sect. 4.2.2) on five hand-placed pillars in a 0.8 mm x 0.5 mm
# porous part (porosity 0.81; 13 throats of 70-196 um, i.e. 7-20 spacings at dx = 10 um) behind a 0.3 mm
# inflow channel of water.  Entry pressures by Eq. 29-30, sigma cos(theta0) (2/b + 2/a):
# b = 70 um: 1.89 kPa, 75 um: 1.81 kPa, 85 um: 1.70 kPa, 100 um: 1.56 kPa, 150 um: 1.30 kPa, so
# dp = 1.86 kPa exceeds the entry pressure of every throat but the narrowest (70 um), which keeps
# the wetting phase behind it; at breakthrough 10 of the 13 throats are invaded (the 75 and 85 um
# ones are not reached).  Pillars [x, y, r] (um), x from the start of the porous part:
#   column A: (170, 250, 100)                 gaps to the walls 150 / 150
#   column B: (420, 150, 60), (420, 375, 55)  gaps 90 / 110 / 70 (bottom wall, between, top wall)
#   column C: (650, 140, 65), (650, 360, 55)  gaps 75 / 100 / 85
#   between the columns: 105-196 um (MicroModel.throat_widths: 70-196 um in all).
# A layout with 60 / 80 / 60 um throats in its first column (entry pressures 2.07 / 1.75 /
# 2.07 kPa) holds the front at that column (S_w 0.78 after 3.3 ms, inflow slowing from 5 to
# 0.7 cm/s): a capillary barrier, not a drainage.
# Resolution: dx = 10 um (50 spacings across the 0.5 mm width), h = 21 um, dt ~ 1.3e-6 s
# (capillary limit), 7,436 particles at the start (walls and ghosts included).
# Everything else as configs/kunz2015/dynamic_drainage.yaml.  Post-processing:
# python -m porescale.analysis.drainage_report OUT_DIR PREFIX (pc-Sw-awn curves).
scene:
  name: micromodel_drainage
  params: {geometry: pillars, length: 0.8e-3, width: 0.5e-3, inflow_length: 0.3e-3,
           pillars: [[170.0e-6, 250.0e-6, 100.0e-6], [420.0e-6, 150.0e-6, 60.0e-6], [420.0e-6, 375.0e-6, 55.0e-6],
                     [650.0e-6, 140.0e-6, 65.0e-6], [650.0e-6, 360.0e-6, 55.0e-6]],
           dp: 1.86e3, p_out: 1.0e3, sigma: 0.055, theta0: 45.0,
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
  controllers: [breakthrough_stop]
  params:
    # fallback: a PPE that a fresh AMG + BiCGStab leaves above tol is solved once by sparse LU
    # (the five-pillar drainage at dx = 8.33 um stopped at step 4284 without it; docs/validation/30-drainage.md)
    pyamg_bicgstab: {tol: 1.0e-6, reuse: same_shape, backend: numba, fallback: direct}
    clf: {angle: wall_colour}
    hele_shaw: {depth: 100.0e-6, implicit: false}
    vertical_curvature: {depth: 100.0e-6, theta0_deg: 45.0}
    interfacial_areas: {depth: 100.0e-6, theta0: 45.0, region: porous}
    breakthrough_stop: {boundary: outlet, distance: 3.0}
time:
  t_end: 0.06
output:
  dir: out/kunz2015/mini_drainage
  every: 500
