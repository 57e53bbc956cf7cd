# The stability suite of `porescale stability`: stiff and extreme cases run over a matrix of model
# combinations.  Each case is a shipped config with overrides (`set`) that make it the case; every
# case's own models are the two-phase reference set (dfdi with the projection `auto`, csf, clf with the
# wall-colour angle, xu2009 shifting, bonet_lok, wendland_c2, pyamg_bicgstab), so the row
# `reference` is the case as written.  A row is a model combination: overrides applied on top of
# the case; `needs` names the model kinds a row changes (a case without them shows "n/a").
#
#   porescale stability            (every case, every row it lists; docs/stability.md)
#   porescale stability --quick    (the cases marked quick, reference row only; < 5 min)
#
# A case may carry `reference: {metric: NAME, bound: B}`: the scene's reference error NAME at the
# end of the run, compared with B (a project target).  `dt: {limit: NAME, factor: F}` runs with a
# fixed time step F times the named stability limit at t = 0 (as the engine computes it, with its
# default safety factor), with `time.allow_unstable_dt`.

reference_set:
  - models.kernel=wendland_c2
  - models.correction=bonet_lok
  - models.scheme=dfdi
  - models.pressure_solver=pyamg_bicgstab
  - models.shifting=xu2009
  - 'models.params.pyamg_bicgstab={"tol": 1.0e-6, "reuse": "same_shape", "backend": "numba"}'
  - 'models.params.dfdi={"projection": "auto"}'

rows:
  reference: {set: [], title: "the reference set"}
  df: {set: [models.scheme=df, models.params.dfdi=null], needs: [], title: "divergence-free projection only"}
  di: {set: [models.scheme=di, models.params.dfdi=null], needs: [], title: "density-invariant projection only"}
  standard: {set: ['models.params.dfdi={"projection": "standard"}'], title: "dfdi, standard projection everywhere"}
  incremental: {set: ['models.params.dfdi={"projection": "incremental"}'], title: "dfdi, incremental projection everywhere"}
  hu_adams: {set: [models.surface_tension=hu_adams, models.params.csf=null], needs: [surface_tension],
             title: "Hu-Adams stress (plugin porescale-hu-adams)"}
  pairwise: {set: [models.surface_tension=pairwise, models.params.csf=null], needs: [surface_tension],
             title: "pairwise force (plugin porescale-pairwise)"}
  csf_at_interface: {set: [models.params.csf.at_interface=true], needs: [surface_tension],
                     title: "csf with the curvature moved to the interface (at_interface)"}
  clf_local: {set: ['models.params.clf={"angle": "local"}'], needs: [contact_line],
              title: "contact-line angle from the local colour normal"}
  direct: {set: [models.pressure_solver=direct, models.params.pyamg_bicgstab=null], title: "sparse LU PPE solver"}
  ilu_bicgstab: {set: [models.pressure_solver=ilu_bicgstab, models.params.pyamg_bicgstab=null],
                 title: "ILU + BiCGStab PPE solver"}

# named lists of rows
groups:
  two_phase: [reference, df, standard, hu_adams, pairwise]
  solvers: [reference, direct, ilu_bicgstab]

cases:
  # -- density and viscosity ratios -------------------------------------------------------------
  - name: drop_water_air
    title: "Water drop in air: density ratio 1000, viscosity ratio 100, R/dx = 12.5, 250 steps (bound 5 %: the jump's start-up transient is still in it; the settled jump is the next case)"
    config: ../two_phase/static_drop_water_air.yaml
    set: [time.max_steps=250]
    rows: [reference, df, incremental, hu_adams, pairwise]
    reference: {metric: laplace_error, bound: 0.05}
    quick: true
  - name: drop_water_air_settled
    title: "Water drop in air, R/dx = 12.5, 3000 steps (about one capillary period of the jump's oscillation): mean jump over the second half within 3 %"
    config: ../two_phase/static_drop_water_air.yaml
    set: [time.max_steps=3000]
    rows: [reference]
    reference: {metric: laplace_error_mean_late, bound: 0.03}
  - name: drop_viscosity_inverse
    title: "Density ratio 1000 with viscosity ratio 1/100 (the light phase 100 times more viscous), R/dx = 12.5"
    config: ../two_phase/static_drop_water_air.yaml
    set: [time.max_steps=250, scene.params.mu_w=1.0e-3, scene.params.mu_n=1.0e-5]
    rows: [reference, df, incremental]
    reference: {metric: laplace_error, bound: 0.05}
  - name: wall_drop_water_air
    title: "Wall drop, density ratio 1000, viscosity ratio 100, theta0 = 60 deg"
    config: ../two_phase/wall_drop.yaml
    set: [scene.params.rho_w=1000.0, scene.params.rho_n=1.0, scene.params.mu_w=0.2, scene.params.mu_n=2.0e-3,
          scene.params.theta0=60.0, time.t_end=0.5, time.max_steps=250]
    rows: [reference, incremental, clf_local]
    expect_failure: "density ratio 1000 next to walls (outside the bound of 'Two fluids of very different density next to walls'; the run warns)"
  - name: drop_density_10
    title: "Static drop (40 across), density ratio 10, equal viscosities"
    config: ../two_phase/static_drop.yaml
    set: [scene.params.particles_across=40, scene.params.rho_n=10.0, time.t_end=1.0, time.max_steps=300]
    rows: [reference, standard, incremental, csf_at_interface]
    reference: {metric: laplace_error, bound: 0.05}
  - name: drop_density_100
    title: "Static drop (40 across), density ratio 100, equal viscosities"
    config: ../two_phase/static_drop.yaml
    set: [scene.params.particles_across=40, scene.params.rho_n=100.0, time.t_end=1.0, time.max_steps=300]
    rows: [reference, standard, incremental, csf_at_interface]
    reference: {metric: laplace_error, bound: 0.05}
    expect_failure: "the Laplace jump high by ~<s>/R at a large density ratio with the curvature at the particles; the row csf_at_interface (the curvature at the interface) meets the bound (see 'Water in air')"
  - name: wall_drop_density_1.8
    title: "Wall drop, density ratio 1.8 (Fluorinert / water), theta0 = 45 deg"
    config: ../two_phase/wall_drop.yaml
    set: [scene.params.rho_w=1.8, time.t_end=1.0, time.max_steps=300]
    rows: [reference, incremental]
  # -- strong capillarity -----------------------------------------------------------------------
  - name: drop_la_1e3
    title: "Static drop, Laplace number La = sigma rho 2R / mu^2 = 1e3"
    config: ../two_phase/static_drop.yaml
    set: [scene.params.particles_across=40, scene.params.mu_w=0.02236, scene.params.mu_n=0.02236,
          time.t_end=1.0, time.max_steps=300]
    rows: [reference, standard]
    reference: {metric: laplace_error, bound: 0.05}
  - name: drop_la_1e5
    title: "Static drop, La = 1e5"
    config: ../two_phase/static_drop.yaml
    set: [scene.params.particles_across=40, scene.params.mu_w=2.236e-3, scene.params.mu_n=2.236e-3,
          time.t_end=1.0, time.max_steps=300]
    rows: two_phase
    reference: {metric: laplace_error, bound: 0.05}
    quick: true
  - name: throat_low_ca
    title: "Meniscus held in one throat below its entry pressure (Ca -> 0), 16 across"
    config: ../kunz2015/throat_entry_pressure.yaml
    set: [time.max_steps=250]
    rows: [reference, clf_local]
  # -- wetting extremes -------------------------------------------------------------------------
  - name: wall_drop_5
    title: "Wall drop, theta0 = 5 deg"
    config: ../two_phase/wall_drop.yaml
    set: [scene.params.theta0=5.0, time.t_end=0.6, time.max_steps=250]
    rows: [reference, clf_local]
  - name: wall_drop_10
    title: "Wall drop, theta0 = 10 deg"
    config: ../two_phase/wall_drop.yaml
    set: [scene.params.theta0=10.0, time.t_end=0.6, time.max_steps=250]
    rows: [reference, clf_local]
    quick: true
  - name: wall_drop_170
    title: "Wall drop, theta0 = 170 deg"
    config: ../two_phase/wall_drop.yaml
    set: [scene.params.theta0=170.0, time.t_end=0.6, time.max_steps=250]
    rows: [reference, clf_local]
  - name: wall_drop_175
    title: "Wall drop, theta0 = 175 deg"
    config: ../two_phase/wall_drop.yaml
    set: [scene.params.theta0=175.0, time.t_end=0.6, time.max_steps=250]
    rows: [reference, clf_local]
  # -- driving pressure and coarse throats on the five-pillar model ------------------------------
  - name: pillars_dp_5778
    title: "Five-pillar drainage, dp = 5.778 kPa, dx = 12.5 um"
    config: ../kunz2015/mini_drainage.yaml
    set: [resolution.dx=12.5e-6, scene.params.dp=5.778e3, time.max_steps=300]
    rows: [reference, incremental]
  - name: pillars_dp_23112
    title: "Five-pillar drainage, dp = 4 x 5.778 = 23.1 kPa, dx = 12.5 um"
    config: ../kunz2015/mini_drainage.yaml
    set: [resolution.dx=12.5e-6, scene.params.dp=23.112e3, time.max_steps=300]
    rows: [reference, incremental]
  - name: pillars_throat_4dx
    title: "Five-pillar drainage at dx = 100/7 um: the narrowest throats (55-60 um) about 4 particles across"
    config: ../kunz2015/mini_drainage.yaml
    set: [resolution.dx=1.4285714285714286e-05, scene.params.dp=5.778e3, time.max_steps=300]
    rows: [reference]
  - name: pillars_throat_3dx
    title: "Five-pillar drainage at dx = 20 um: the narrowest throats 3 particles across"
    config: ../kunz2015/mini_drainage.yaml
    set: [resolution.dx=20.0e-6, scene.params.dp=5.778e3, time.max_steps=300]
    rows: [reference]
    quick: true
  # -- smoothing length -------------------------------------------------------------------------
  - name: drop_h1.3
    title: "Static drop (La = 200, 40 across) at h/dx = 1.3"
    config: ../two_phase/static_drop.yaml
    set: [scene.params.particles_across=40, resolution.h_over_dx=1.3, time.t_end=0.5, time.max_steps=250]
    rows: [reference, df]
    reference: {metric: laplace_error, bound: 0.05}
  - name: drop_h1.6
    title: "Static drop at h/dx = 1.6"
    config: ../two_phase/static_drop.yaml
    set: [scene.params.particles_across=40, resolution.h_over_dx=1.6, time.t_end=0.5, time.max_steps=250]
    rows: [reference, df]
    reference: {metric: laplace_error, bound: 0.05}
  - name: drop_h3.0
    title: "Static drop at h/dx = 3.0"
    config: ../two_phase/static_drop.yaml
    set: [scene.params.particles_across=40, resolution.h_over_dx=3.0, time.t_end=0.5, time.max_steps=250]
    rows: [reference, df]
    reference: {metric: laplace_error, bound: 0.05}
  # -- long time and disorder -------------------------------------------------------------------
  - name: hydrostatic_jitter
    title: "Hydrostatic box, fluid positions jittered by 20 % of dx"
    config: ../kunz2015/hydrostatic.yaml
    set: [scene.params.particles_across=20, scene.params.perturb=0.2, time.max_steps=250]
    rows: [reference, df, di, direct]
    reference: {metric: pressure_error, bound: 0.05}
    quick: true
  - name: taylor_green_jitter
    title: "Taylor-Green vortex (Re = 100, 30 x 30), positions jittered by 20 % of dx"
    config: ../validation/taylor_green.yaml
    set: [scene.params.particles_per_side=30, scene.params.perturb=0.2, time.t_end=0.5, time.dt=null]
    rows: [reference, df, di, solvers]
    reference: {metric: decay_error, bound: 0.05}
  # -- time step multiples of each explicit limit -------------------------------------------------
  - {name: dt_cfl_x0.5, title: "Taylor-Green (Re = 1e4, 30 x 30), dt = 0.5 x the CFL limit",
     config: ../validation/taylor_green.yaml, dt: {limit: cfl, factor: 0.5},
     set: [scene.params.particles_per_side=30, scene.params.Re=1.0e4, time.t_end=0.5, time.max_steps=300],
     rows: [reference], reference: {metric: decay_error, bound: 0.05}}
  - {name: dt_cfl_x1, title: "... dt = 1 x the CFL limit", config: ../validation/taylor_green.yaml,
     dt: {limit: cfl, factor: 1.0}, set: [scene.params.particles_per_side=30, scene.params.Re=1.0e4, time.t_end=0.5,
     time.max_steps=300], rows: [reference], reference: {metric: decay_error, bound: 0.05}}
  - {name: dt_cfl_x2, title: "... dt = 2 x the CFL limit", config: ../validation/taylor_green.yaml,
     dt: {limit: cfl, factor: 2.0}, set: [scene.params.particles_per_side=30, scene.params.Re=1.0e4, time.t_end=0.5,
     time.max_steps=300], rows: [reference], reference: {metric: decay_error, bound: 0.05}, expect_failure: "2x the CFL limit: stable, but the decay error is past 5 %"}
  - {name: dt_cfl_x4, title: "... dt = 4 x the CFL limit", config: ../validation/taylor_green.yaml,
     dt: {limit: cfl, factor: 4.0}, set: [scene.params.particles_per_side=30, scene.params.Re=1.0e4, time.t_end=0.5,
     time.max_steps=300], rows: [reference], reference: {metric: decay_error, bound: 0.05}, expect_failure: "4x the CFL limit"}
  - {name: dt_viscous_x0.5, title: "Poiseuille flow from rest (Kunz Sect. 4.1.1, 16 across, t* = 1.66), dt = 0.5 x the viscous limit",
     config: ../kunz2015/poiseuille.yaml, dt: {limit: viscous, factor: 0.5},
     set: [scene.params.particles_across=16, time.t_end=0.004, "output.times=[]", time.max_steps=400],
     rows: [reference], reference: {metric: velocity_error_mean, bound: 0.02}}
  - {name: dt_viscous_x1, title: "... dt = 1 x the viscous limit",
     config: ../kunz2015/poiseuille.yaml, dt: {limit: viscous, factor: 1.0},
     set: [scene.params.particles_across=16, time.t_end=0.004, "output.times=[]", time.max_steps=400],
     rows: [reference], reference: {metric: velocity_error_mean, bound: 0.02}}
  - {name: dt_viscous_x2, title: "... dt = 2 x the viscous limit",
     config: ../kunz2015/poiseuille.yaml, dt: {limit: viscous, factor: 2.0},
     set: [scene.params.particles_across=16, time.t_end=0.004, "output.times=[]", time.max_steps=400],
     rows: [reference], reference: {metric: velocity_error_mean, bound: 0.02}, expect_failure: "2x the viscous limit: stable over the run, the velocity error past 2 %"}
  - {name: dt_viscous_x4, title: "... dt = 4 x the viscous limit",
     config: ../kunz2015/poiseuille.yaml, dt: {limit: viscous, factor: 4.0},
     set: [scene.params.particles_across=16, time.t_end=0.004, "output.times=[]", time.max_steps=400],
     rows: [reference], reference: {metric: velocity_error_mean, bound: 0.02}, expect_failure: "4x the viscous limit"}
  - {name: dt_capillary_x0.5, title: "Static drop (La = 200, 30 across: R/dx = 7.5, whose own jump error is 4.8 %), dt = 0.5 x the capillary limit",
     config: ../two_phase/static_drop.yaml, dt: {limit: capillary, factor: 0.5},
     set: [scene.params.particles_across=30, time.t_end=1.0, time.max_steps=250], rows: [reference],
     reference: {metric: laplace_error, bound: 0.05}}
  - {name: dt_capillary_x1, title: "... dt = 1 x the capillary limit", config: ../two_phase/static_drop.yaml,
     dt: {limit: capillary, factor: 1.0}, set: [scene.params.particles_across=30, time.t_end=1.0, time.max_steps=250],
     rows: [reference], reference: {metric: laplace_error, bound: 0.05}}
  - {name: dt_capillary_x2, title: "... dt = 2 x the capillary limit", config: ../two_phase/static_drop.yaml,
     dt: {limit: capillary, factor: 2.0}, set: [scene.params.particles_across=30, time.t_end=1.0, time.max_steps=250],
     rows: [reference], reference: {metric: laplace_error, bound: 0.05}, expect_failure: "2x the capillary limit: stable, the jump 5.1 % (0.3 points over the 0.5x run) just past the 5 % bound"}
  - {name: dt_capillary_x4, title: "... dt = 4 x the capillary limit", config: ../two_phase/static_drop.yaml,
     dt: {limit: capillary, factor: 4.0}, set: [scene.params.particles_across=30, time.t_end=1.0, time.max_steps=250],
     rows: [reference], reference: {metric: laplace_error, bound: 0.05}, expect_failure: "4x the capillary limit: stable on the drop, the jump 1.1 points off the 0.5x run (the capillary wave runs away here)"}
  - {name: dt_drag_x0.5, title: "Duct b = 80 um, depth 3 um (explicit Hele-Shaw drag, stiffer than viscosity; 20 across), dt = 0.5 x the drag limit",
     config: ../kunz2015/table1_b080.yaml, dt: {limit: hele_shaw_explicit, factor: 0.5},
     set: [scene.params.particles_across=20, scene.params.depth=3.0e-6, time.max_steps=300,
          'models.params.hele_shaw={"depth": 3.0e-6, "implicit": false}'], rows: [reference],
     reference: {metric: kappa_rel_error, bound: 0.05}}
  - {name: dt_drag_x1, title: "... dt = 1 x the drag limit", config: ../kunz2015/table1_b080.yaml,
     dt: {limit: hele_shaw_explicit, factor: 1.0}, set: [scene.params.particles_across=20, scene.params.depth=3.0e-6, time.max_steps=300,
          'models.params.hele_shaw={"depth": 3.0e-6, "implicit": false}'],
     rows: [reference], reference: {metric: kappa_rel_error, bound: 0.05}}
  - {name: dt_drag_x2, title: "... dt = 2 x the drag limit", config: ../kunz2015/table1_b080.yaml,
     dt: {limit: hele_shaw_explicit, factor: 2.0}, set: [scene.params.particles_across=20, scene.params.depth=3.0e-6, time.max_steps=300,
          'models.params.hele_shaw={"depth": 3.0e-6, "implicit": false}'],
     rows: [reference], reference: {metric: kappa_rel_error, bound: 0.05}, expect_failure: "2x the drag limit is the explicit drag's stability bound 2/c"}
  - {name: dt_drag_x4, title: "... dt = 4 x the drag limit", config: ../kunz2015/table1_b080.yaml,
     dt: {limit: hele_shaw_explicit, factor: 4.0}, set: [scene.params.particles_across=20, scene.params.depth=3.0e-6, time.max_steps=300,
          'models.params.hele_shaw={"depth": 3.0e-6, "implicit": false}'],
     rows: [reference], reference: {metric: kappa_rel_error, bound: 0.05}, expect_failure: "4x the drag limit: beyond the stability bound 2/c"}
  # -- long time ---------------------------------------------------------------------------------
  - name: drop_1e4_steps
    title: "Static drop as shipped (La = 200, R/dx = 12.5) for 1e4 steps"
    config: ../two_phase/static_drop.yaml
    set: [time.t_end=1.0e3, time.max_steps=10000, output.every=1000]
    rows: [reference]
    reference: {metric: laplace_error, bound: 0.03}
