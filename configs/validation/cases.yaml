# The validation cases of `porescale validate`: each runs one config against its scene's analytic
# reference and compares the scene's reference errors with bounds.  `quick` overrides make the
# coarse variant of `porescale validate --quick` (all cases together < 10 min on 2 cores);
# `quick_bounds` replace `bounds` there (coarser resolution, larger discretisation error).
# Every bound is a project target or the paper's value; the measured values and their discussion
# are in the hand-written fragments docs/validation/*.md.
cases:
  - name: rotating_disk
    title: "Kinematic demo: rigid rotation of a free disk (one revolution)"
    config: ../demo/rotating_disk.yaml
    quick: [scene.params.particles_per_radius=10]
    # the Bonet-Lok gradient is exact for a linear field (round-off ~1e-15); trajectory / dx
    bounds: {vorticity_error_max: 1.0e-10, divergence_max: 1.0e-10, position_error_max: 1.0e-3}
  - name: hydrostatic
    title: "Hydrostatic box: closed box of water at rest under gravity"
    config: ../kunz2015/hydrostatic.yaml
    quick: [scene.params.particles_across=20, time.max_steps=200]
    # target: pressure error / (rho g H) < 5e-3, speed / sqrt(g H) < 1e-3 after 2000 steps
    bounds: {pressure_error: 5.0e-3, max_speed_ratio: 1.0e-3}
  - name: poiseuille
    title: "Poiseuille flow between plates from rest (Kunz Sect. 4.1.1)"
    config: ../kunz2015/poiseuille.yaml
    quick: [scene.params.particles_across=16, time.t_end=0.004, "output.times=[]"]
    # velocity: the paper's 0.5 % mean error at 7500 particles; pressure profile: bounded at 1 % to
    # catch regressions (the target 0.01 % holds at t* = 4.17, not at every step). Measured at 50
    # across, t* = 4.17: 0.115 % and 0.0035 % (docs/validation/10-single-phase.md)
    bounds: {velocity_error_mean: 0.005, pressure_profile_error: 0.01}
    # 16 across, t* = 1.66: measured 1.09 % and 0.071 % (pointwise 0.074 %;
    # tests/test_walls_open_boundaries.py)
    quick_bounds: {velocity_error_mean: 0.02, pressure_profile_error: 0.02}
  - name: taylor_green
    title: "Taylor-Green vortex, Re = 100"
    config: taylor_green.yaml
    quick: [scene.params.particles_per_side=30, time.t_end=0.5]
    # decay / L1 velocity error, dfdi config: measured 0.40-0.51 % / 0.58-0.64 % at 50 x 50 (six
    # runs) and 0.32 % / 1.1 % for the quick 30 x 30 to t = 0.5 (PySPH at 50 x 50: 0.57 % / 4.8 %);
    # bounds 2 % on both (3 % on both for the quick variant)
    bounds: {decay_error: 0.02, velocity_l1_error: 0.02}
    quick_bounds: {decay_error: 0.03, velocity_l1_error: 0.03}
  - name: table1_b080
    title: "Kunz Table 1: duct b = 80 um, a = 100 um (Hele-Shaw drag)"
    config: ../kunz2015/table1_b080.yaml
    quick: [scene.params.particles_across=20]
    # Table 1 target: kappa within 2 % of the reduced model
    bounds: {kappa_rel_error: 0.02, profile_rel_l2_error: 0.03}
  - name: table1_b160
    title: "Kunz Table 1: duct b = 160 um, a = 100 um (Hele-Shaw drag)"
    config: ../kunz2015/table1_b160.yaml
    quick: [scene.params.particles_across=20]
    bounds: {kappa_rel_error: 0.02, profile_rel_l2_error: 0.03}
  - name: table1_b500
    title: "Kunz Table 1: duct b = 500 um, a = 100 um (Hele-Shaw drag)"
    config: ../kunz2015/table1_b500.yaml
    # no coarse variant: at 20 across (dx = 25 um, a/4) the profile error is 3.4 %, and the full
    # 40-across run takes only ~60 steps
    quick: []
    bounds: {kappa_rel_error: 0.02, profile_rel_l2_error: 0.03}
  - name: table1_b160_plates
    title: "Kunz Table 1: plates b = 160 um (no drag)"
    config: ../kunz2015/table1_b160_plates.yaml
    quick: [scene.params.particles_across=20]
    bounds: {kappa_rel_error: 0.02, profile_rel_l2_error: 0.03}
  - name: static_drop
    title: "Static drop (PySPH's periodic rod): Laplace jump and spurious currents"
    config: ../two_phase/static_drop.yaml
    quick: [time.t_end=0.2]
    # target: the reference (csf + dfdi, incremental projection) keeps Ca = mu |v|max / sigma below
    # 1e-3; jump within 2 % once settled.  Measured at 50 across: jump +1.6 %, Ca 4.7e-4 at t = 0.5
    # (C = 0.04, no ramp); with the drop config's C = 0.3 and csf normal_ramp = 0.1, Ca <= 5.8e-4 over
    # steps 500-1e4 (docs/validation/20-two-phase.md, "Why the spurious speed grows")
    bounds: {laplace_error_mean_late: 0.02, capillary_number: 1.0e-3}
  - name: laplace
    title: "Laplace: a square drop relaxes to a circle, jump sigma / R"
    config: ../two_phase/laplace.yaml
    quick: [scene.params.particles_across=30, time.t_end=0.3]
    # target: within 2 % of sigma / R at R / dx >= 20 (60 across)
    bounds: {laplace_error_mean_late: 0.02}
    quick_bounds: {laplace_error_mean_late: 0.05}
  - name: capillary_wave
    title: "Capillary wave: the period of a standing interface wave against Lamb's dispersion relation"
    config: ../two_phase/capillary_wave.yaml
    quick: [time.t_end=1.2]
    # target: the period within 2 % of omega^2 = sigma k^3 / (rho_w coth kd + rho_n coth kd); not
    # met: the wave is +17 % slow at 40 across and +10 % at 80 (docs/validation/23-capillary-time-step.md)
    bounds: {wave_period_error: 0.02}
    # the quick run holds the measured +17.4 % as a regression bound (tests/test_capillary_wave.py)
    quick_bounds: {wave_period_error: 0.19}
  - name: flat_interface
    title: "Flat interface at rest: no jump"
    config: ../two_phase/flat_interface.yaml
    quick: [time.t_end=0.05]
    # |p_n - p_w| dx / sigma: zero curvature gives round-off; 1e-6 catches any spurious normal force
    bounds: {pressure_jump_over_sigma_per_dx: 1.0e-6}
  - name: wall_drop
    title: "Sessile drop on a flat wall, theta0 = 45 deg (CSF + CLF, circle-fit angle)"
    config: ../two_phase/wall_drop.yaml
    quick: [time.t_end=0.05]
    # target: the fitted angle within 3 deg of theta0 at the long-time state; measured 2.35 deg at
    # t = 3 (47.35 deg; 1.8 deg averaged over t >= 2.1), 20 across 2R, 2501 steps, 85 CPU s: the
    # reference set with the CSF on the CLF's wall-colour normals (docs/validation/21-contact-line.md)
    bounds: {contact_angle_error_deg: 3.0}
  - name: capillary_rise
    title: "Capillary rise between plates (Kunz Sect. 4.1.2) against the reduced model, xi = 0.041 Pa s"
    config: ../two_phase/capillary_rise.yaml
    quick: [scene.params.particles_across=10, time.t_end=0.03]
    # |h_w - h_model| / (h_model - h_w0) at the end: measured 0.034 (12 across, t = 0.15 s, 2497
    # steps) and 0.141 (10 across, t = 0.03 s: early in the rise the 0.01-s lag weighs more)
    bounds: {h_w_error_over_rise: 0.1}
    quick_bounds: {h_w_error_over_rise: 0.25}
  - name: throat_entry_pressure
    title: "Entry pressure of a 160 um throat (Kunz Eq. 29-30): a meniscus held at rest by the PI control"
    config: ../kunz2015/throat_entry_pressure.yaml
    quick: [scene.params.particles_across=10, time.t_end=4.0e-3, scene.params.average_after=2.0e-3]
    # p_c = sigma cos(theta0) (2/b + 2/a) = 1263.95 Pa; measured at 16 across +1.4 % (pressure offset,
    # apparent in-plane angle 42.9 deg) and +1.5 % (treatment force), +0.5 % at 10 across (force;
    # tests/test_throat_entry_pressure.py; docs/validation/30-drainage.md); bound 3 %
    # (an apparent angle within ~4.5 deg of theta0)
    bounds: {p_c_rel_error: 0.03}
  - name: quasistatic_throat
    title: "Quasistatic protocol (Kunz Sect. 4.2.3) on one throat: every relaxed state at the Eq. 29-30 p_c"
    config: ../kunz2015/quasistatic_throat.yaml
    quick: []
    # two relaxed states after 5 % drainage steps: measured +2.3 % (1292.8 / 1293.8 Pa, 4 ms of
    # relaxation; +2.8 % after 2 ms). Bound 4 %: the held static meniscus reads up to +1.8 %
    # (throat_entry_pressure) and the receding one relaxes slowly; the spread between the states
    # (their S_w differ) must stay below 1 % (measured 0.08 %; a second run: +2.57 %, 0.23 %)
    bounds: {p_c_relaxed_rel_error_max: 0.04, p_c_relaxed_spread: 0.01}
  - name: mini_drainage
    title: "Dynamic drainage of a five-pillar micro-model to breakthrough (Kunz Sect. 4.2.2 fluids, dp, depth)"
    config: ../kunz2015/mini_drainage.yaml
    # quick: 400 steps at dx = 12.5 um (the front is still in the first pores; volume balance only)
    quick: [resolution.dx=12.5e-6, time.max_steps=400]
    # incompressible: the volume in at the inlet equals the volume out at the outlet (measured at
    # breakthrough, dx = 10 um: 2.2590e-7 vs 2.2580e-7 m^2, 3e-4 of the pore volume; bound 1 %);
    # no throat whose Eq. 29-30 entry pressure exceeds the largest p_in - p_out may be invaded
    # (the 70 um throat: 1889 Pa against 1860 Pa; measured: none)
    bounds: {volume_balance_error: 0.01, invaded_above_entry_pressure: 0.0}
