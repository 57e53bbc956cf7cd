# Kunz et al. (2015) Sect. 4.2.2: dynamic drainage of the micro-model at a fixed pressure difference.
# Water (non-wetting, 1000 kg/m^3, 1.0e-3 Pa s) in a 0.98 mm inflow channel is pushed at
# dp = p_in - p_out = 1.86 kPa into a 2.5 mm x 1 mm random-pillar micro-model (porosity 0.6, pillar
# radii 80-160 um, throats >= 60 um; seed 3; Kunz Fig. 1 is not published as data) filled with
# Fluorinert FC-43 (wetting, 1800 kg/m^3, 4.7e-3 Pa s); sigma = 0.055 N/m, theta0 = 45 deg, no gravity.
# The 100 um depth enters through the Hele-Shaw drag (Eq. 25) and the vertical curvature
# 2 cos(theta0)/a (Eq. 29-30, +778 Pa on the capillary pressure).  Mirrored-ghost Dirichlet inlet /
# outlet (Eq. 22-23), Morris no-slip walls on the plates and the pillars.
#
# Resolution: coarse, 86 spacings across the width (dx = 11.6 um, 4 x Kunz's 2.9 um): 18,343 fluid
# (7,224 water, 11,119 FC-43) + 8,505 wall particles (3,110 plate rows, 5,395 pillar rims) + ~1,400
# mirrored ghosts (Kunz: 1200 x 362 particles).  Cost: dt = 4.5e-6 s (the capillary limit
# 0.7 sqrt(rho h^3 / (2 pi sigma))), so 0.1 s of flow is ~2.2e4 steps; docs/performance.md ("The
# micro-model drainage") has the measured cost per step and the projected wall time.  Try it with
# --set time.max_steps=20, or at particles_across: 40 (dx = 25 um, ~4,600 fluid particles; S_w
# 1 -> 0.980 in the first 2 ms).
# Diagnostics: S_w (wetting saturation of the porous part), inflow_velocity, p_in, p_out; and
# interfacial_areas over the porous part: L_wn_h, A_wn, A_ws, F, a_wn (Eq. 31-36) and p_c at the
# interfaces of the continuous phases (Sect. 4.2.2).  The run stops at breakthrough (Fig. 9).
# Post-processing: python -m porescale.analysis.drainage_report OUT_DIR PREFIX (pc-Sw-awn curves).
# Geometry: the seed-3 stand-in has throats of 60-248 um, 28 of them closed at 1.86 kPa, and its easiest
# path from inlet to outlet is held by a 60 um throat (entry pressure 2070 Pa: at 1.86 kPa the front
# stops before the outlet; `porescale geometry micromodel --seed 3`, last line).  The shipped
# reference layout has the paper's statistics (mean pore diameter 160 um, throats 80-257 um, porosity
# 0.725; docs/validation/31-micromodel-geometry.md); select it with
#   --set scene.params.geometry=pillars --set scene.params.pillars_file=kunz2015_reference
# or, below, geometry: pillars, pillars_file: kunz2015_reference (the seed and the random-pillar
# parameters are then unused; length and width are the file's).
scene:
  name: micromodel_drainage
  params: {geometry: random_pillars, seed: 3, length: 2.5e-3, width: 1.0e-3, inflow_length: 0.98e-3,
           porosity: 0.6, radius_min: 80.0e-6, radius_max: 160.0e-6, min_throat: 60.0e-6,
           dp: 1.86e3, p_out: 1.0e3, sigma: 0.055, theta0: 45.0,
           rho_w: 1800.0, mu_w: 4.7e-3, rho_n: 1000.0, mu_n: 1.0e-3, particles_across: 86}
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
  diagnostics: [interfacial_areas]
  controllers: [breakthrough_stop]
  params:
    # fallback: a PPE that a fresh AMG + BiCGStab leaves above tol is solved once by sparse LU
    # (the five-pillar drainage at dx = 8.33 um stopped at step 4284 without it; docs/validation/30-drainage.md).
    # Ruge-Stuben AMG with forward/backward Gauss-Seidel and tol 1e-4, the density-invariance solve
    # at 1e-2: chosen by measurement, same invaded fraction to 4 digits over the first 2 ms; the
    # hierarchy carried over inserted and removed particles (remap: no rebuild in 2 ms, against
    # 380 of 1232 solves with same_shape) (docs/performance.md, "The micro-model drainage")
    pyamg_bicgstab: {tol: 1.0e-4, amg: rs, smoother: gs_fb, reuse: remap, backend: numba, fallback: direct}
    dfdi: {density_tol: 1.0e-2}
    # the wall-drop reference set: contact-line normals from the wall colours (docs/validation/21)
    clf: {angle: wall_colour}
    # explicit drag: exact steady state under a pressure drive (the implicit one over-drives the
    # flux by 1 + c dt, 0.5 % here; docs/models.md); stable for dt < 2/c = 0.64 ms
    hele_shaw: {depth: 100.0e-6, implicit: false}
    vertical_curvature: {depth: 100.0e-6, theta0_deg: 45.0}
    interfacial_areas: {depth: 100.0e-6, theta0: 45.0, region: porous}
    # a front that has moved S_w by less than 2e-3 in 5 ms counts as stopped (Kunz stopped 1.678 kPa at a barrier)
    breakthrough_stop: {boundary: outlet, distance: 3.0, stall_time: 5.0e-3, stall_saturation: 2.0e-3}
time:
  t_end: 0.1
  # 2.8 x Morris's 0.25: stable on the static drop, the capillary wave and this drainage; 1 - S_w
  # within 1.8 % of C = 0.5 over the first 2 ms at 86 across (C = 1.0: 5.5 % at 0.25 ms)
  # (docs/validation/23-capillary-time-step.md)
  capillary_factor: 0.7
output:
  dir: out/kunz2015/dynamic_drainage
  every: 500
