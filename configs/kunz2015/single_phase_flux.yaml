# Kunz et al. (2015) Sect. 5: the single-phase flux of dyed water through the micro-model at a fixed
# pressure difference dp = 1.86 kPa (the paper: 0.88 ml/min simulated, 0.32 ml/min measured, so the
# experiment's setup is 2.75 times less permeable than the simulated model; that ratio sets the
# RSP rescaling of S_w(t), Eq. 37).  The reference layout kunz2015_reference (mean pore diameter
# 160 um, throats 80-257 um; docs/validation/31-micromodel-geometry.md), water everywhere
# (single_phase), the 100 um depth through the Hele-Shaw drag (Eq. 25), mirrored-ghost Dirichlet
# inlet / outlet, Morris no-slip walls.  No surface tension, no contact line: the run computes no
# colour field.  Steady after a few drag times rho a^2 / (12 mu) = 0.83 ms; the diagnostic
# volume_flux = inflow_velocity x width x depth [m^3/s] (x 6e7 for ml/min).
scene:
  name: micromodel_drainage
  params: {geometry: pillars, pillars_file: kunz2015_reference, inflow_length: 0.98e-3,
           dp: 1.86e3, p_out: 1.0e3, single_phase: true, rho_n: 1000.0, mu_n: 1.0e-3, particles_across: 60}
resolution:
  h_over_dx: 2.1
models:
  kernel: wendland_c2
  correction: bonet_lok
  scheme: dfdi
  pressure_solver: pyamg_bicgstab
  shifting: xu2009
  boundaries: [morris_wall, mirrored_dirichlet]
  dimension_reduction: [hele_shaw]
  params:
    pyamg_bicgstab: {tol: 1.0e-6, reuse: same_shape, backend: numba, fallback: direct}
    hele_shaw: {depth: 100.0e-6, implicit: false}
time:
  t_end: 5.0e-3
output:
  dir: out/kunz2015/single_phase_flux
  every: 100
