# Surface-tension models on the Laplace test: a square drop (side 0.6) in a unit periodic
# box relaxes to a circle, R = side / sqrt(pi) = 0.3385; the jump is compared with sigma / R = 2.954.
#   porescale compare configs/compare/laplace_surface_tension.yaml
# Needs the plugin packages porescale-hu-adams and porescale-pairwise installed (`make install`).
# 3 models (hu_adams: default traceless stress and isotropic: full) x 3 resolutions (30, 45, 60 across: R/dx = 10.2, 15.2, 20.3), reference setup (dfdi,
# bonet_lok, xu2009 shifting; incremental projection as in configs/two_phase/static_drop.yaml), to t = 0.6 s: the jump oscillates with the n = 4 capillary mode (period
# ~0.23 s, still +-3 % at t = 0.3); laplace_error_mean_late is the mean jump over t in [0.3, 0.6],
# about 1.3 periods.  About 35 min on 2 shared cores.
title: Surface tension on the Laplace test (square drop relaxing to a circle)
base_config:
  scene: {name: laplace, params: {side: 0.6}}
  resolution: {h_over_dx: 2.1}
  models:
    kernel: wendland_c2
    correction: bonet_lok
    scheme: dfdi
    pressure_solver: pyamg_bicgstab
    shifting: xu2009
    params:
      dfdi: {projection: incremental}
      pyamg_bicgstab: {tol: 1.0e-2, reuse: same_shape, backend: numba}
  time: {t_end: 0.6}
  output: {every: 100000}
axes:
  models.surface_tension:
    - csf
    - hu_adams
    - {value: hu_adams, label: hu_adams_full, set: {models.params.hu_adams.isotropic: full}}
    - pairwise
  scene.params.particles_across: [30, 45, 60]
resolution: scene.params.particles_across
metrics: [laplace_error_mean_late, laplace_error, capillary_number]
