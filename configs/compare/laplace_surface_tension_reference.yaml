# The same matrix as laplace_surface_tension.yaml with the drop configs' shifting and CSF settings
# (configs/two_phase/laplace.yaml: Xu C = 0.3 for every model, csf normal_ramp 0.1; the
# ramp is a csf parameter, so it is set on the csf variant only).
#   porescale compare configs/compare/laplace_surface_tension_reference.yaml --workers 2
title: Surface tension on the Laplace test, drop settings (Xu C = 0.3, csf normal_ramp 0.1)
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
      xu2009: {C: 0.3}
      pyamg_bicgstab: {tol: 1.0e-2, reuse: same_shape, backend: numba}
  time: {t_end: 0.6}
  output: {every: 100000}
axes:
  models.surface_tension:
    - {value: csf, label: csf, set: {models.params.csf.normal_ramp: 0.1}}
    - hu_adams
    - {value: hu_adams, label: hu_adams_full, set: {models.params.hu_adams.isotropic: full}}
    - pairwise
  scene.params.particles_across: [30, 45, 60]
resolution: scene.params.particles_across
metrics: [laplace_error_mean_late, laplace_error, capillary_number]
