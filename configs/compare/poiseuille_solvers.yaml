# PPE solvers on Kunz Sect. 4.1.1 Poiseuille flow, coarse: error against run time.
#   porescale compare configs/compare/poiseuille_solvers.yaml
# 4 solvers x 3 resolutions (10, 14, 20 particles across D), to t = 0.004 s (t* = 1.66, where the
# start-up transient still changes: the error is against the transient series solution).  Every
# solver at its default relative tolerance 1e-8 (models.params cleared: the base config sets
# parameters for pyamg_bicgstab only).  A few minutes on 2 cores.
title: PPE solvers on Poiseuille flow (Kunz Sect. 4.1.1, coarse, t* = 1.66)
base: ../kunz2015/poiseuille.yaml
set:
  time.t_end: 0.004
  output.every: 100000
  output.times: []
  models.params: {}
axes:
  models.pressure_solver: [pyamg_bicgstab, pyamg, direct, ilu_bicgstab]
  scene.params.particles_across: [10, 14, 20]
resolution: scene.params.particles_across
metrics: [velocity_error_mean, pressure_profile_error]
