# Kunz et al. (2015) Sect. 4.2.3: quasistatic drainage of the micro-model (the same scene as
# dynamic_drainage.yaml).  The inlet pressure is PI-controlled to a mean inflow velocity of
# v_dyn = 1e-2 m/s (the scene's dp = 1 kPa is only the starting value of p_in - p_out), the
# outlet is fixed at p = 1.0 kPa; each time S_w of the porous part has dropped by 5 %, the set
# point is 0 for 1e-2 s (relaxation) and p_c = p_in - p_out, averaged over the last 20 % of the
# relaxation, is recorded with S_w (the simulated pc-Sw points, summary.json ->
# controllers.quasistatic_drainage); after 8 relaxations the run stops.  Kunz start from a model
# "fully wetted with Fluorinert"; here the inflow channel holds the water from the start (the
# scene), the porous part is fully wetted.
#
# Geometry, fluids and resolution as in dynamic_drainage.yaml:
# Water (non-wetting, 1000 kg/m^3, 1.0e-3 Pa s) in a 0.98 mm inflow channel is pushed into a
# 2.5 mm x 1 mm random-pillar micro-model (porosity 0.6, pillar
# radii 80-160 um, throats >= 60 um; seed 3; Kunz Fig. 1 is not published as data) filled with
# Fluorinert FC-43 (wetting, 1800 kg/m^3, 4.7e-3 Pa s); sigma = 0.055 N/m, theta0 = 45 deg, no gravity.
# The 100 um depth enters through the Hele-Shaw drag (Eq. 25) and the vertical curvature
# 2 cos(theta0)/a (Eq. 29-30, +778 Pa on the capillary pressure).  Mirrored-ghost Dirichlet inlet /
# outlet (Eq. 22-23), Morris no-slip walls on the plates and the pillars.
#
# Resolution: coarse, 86 spacings across the width (dx = 11.6 um, 4 x Kunz's 2.9 um): 18,343 fluid
# (7,224 water, 11,119 FC-43) + 8,505 wall particles (3,110 plate rows, 5,395 pillar rims) + ~1,400
# mirrored ghosts (Kunz: 1200 x 362 particles).  Cost: dt = 1.6e-6 s (the capillary limit
# 0.25 sqrt(rho h^3 / (2 pi sigma))), so 0.1 s of flow is ~6e4 steps; a step takes 0.44 s on one
# core with the numba AMG back end (0.75 s with pyamg's own cycle; measured over 60 steps), i.e.
# ~7.5 h for 0.1 s.  Try it with --set time.max_steps=20 (~30 s), or at
# particles_across: 40 (dx = 25 um, ~4,500 particles, ~6 steps/s).
# Diagnostics: S_w (wetting saturation of the porous part), inflow_velocity, p_in, p_out; and
# interfacial_areas over the porous part: L_wn_h, A_wn, A_ws, F, a_wn (Eq. 31-36) and p_c at the
# interfaces of the continuous phases (Sect. 4.2.2).
# Post-processing: python -m porescale.analysis.drainage_report OUT_DIR PREFIX (pc-Sw-awn curves).
# Geometry: the seed-3 stand-in has throats of 60-248 um (the paper: 80-500 um).  The shipped
# reference layout has the paper's statistics (mean pore diameter 160 um, throats 80-257 um, porosity
# 0.725; docs/validation/31-micromodel-geometry.md); select it with
#   --set scene.params.geometry=pillars --set scene.params.pillars_file=kunz2015_reference
# or, below, geometry: pillars, pillars_file: kunz2015_reference (the seed and the random-pillar
# parameters are then unused; length and width are the file's).
scene:
  name: micromodel_drainage
  params: {geometry: random_pillars, seed: 3, length: 2.5e-3, width: 1.0e-3, inflow_length: 0.98e-3,
           porosity: 0.6, radius_min: 80.0e-6, radius_max: 160.0e-6, min_throat: 60.0e-6,
           dp: 1.0e3, p_out: 1.0e3, sigma: 0.055, theta0: 45.0,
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
  controllers: [quasistatic_drainage]
  params:
    # fallback: a PPE that a fresh AMG + BiCGStab leaves above tol is solved once by sparse LU
    # (the five-pillar drainage at dx = 8.33 um stopped at step 4284 without it; docs/validation/30-drainage.md)
    pyamg_bicgstab: {tol: 1.0e-6, reuse: remap, backend: numba, fallback: direct}
    # the wall-drop reference set: contact-line normals from the wall colours (docs/validation/21)
    clf: {angle: wall_colour}
    # explicit drag: exact steady state under a pressure drive (the implicit one over-drives the
    # flux by 1 + c dt, 0.5 % here; docs/models.md); stable for dt < 2/c = 0.64 ms
    hele_shaw: {depth: 100.0e-6, implicit: false}
    vertical_curvature: {depth: 100.0e-6, theta0_deg: 45.0}
    interfacial_areas: {depth: 100.0e-6, theta0: 45.0, region: porous}
    # gains (docs/models.md, Controllers): R ~ 2.5e4 Pa s/m (Hele-Shaw through the inflow channel and
    # the pores), rho L ~ 8 kg/m^2, dt ~ 1.6e-6 s: dt (k_p + R) / (rho L) ~ 0.01, integral time 2.5 ms
    # measure: displacement -- the inflow is the particles' motion through the inflow channel, which
    # carries the density-invariant correction; their velocity alone under-reads it (at 50 across it
    # turned negative while the inlet kept inserting; docs/validation/33-pressure-sweep.md)
    quasistatic_drainage: {boundary: inlet, reference: outlet, setpoint: 1.0e-2, kp: 2.5e4, ki: 1.0e7,
                           delta_s: 0.05, t_relax: 1.0e-2, stages: 8, measure: displacement}
time:
  t_end: 0.5
output:
  dir: out/kunz2015/quasistatic_drainage
  every: 500
