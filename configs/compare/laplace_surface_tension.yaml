# Surface-tension models on the static-drop Laplace test: pressure jump error against run time.
#   porescale compare configs/compare/laplace_surface_tension.yaml
# NOT RUNNABLE YET: the two-phase scene `laplace` and the surface-tension plugins csf, hu_adams and
# pairwise are being built (issue: two-phase).  Until then `porescale compare` stops with
# "scene.name: unknown scene 'laplace'".  When they land, check the scene's parameter names and
# its reference error names against this file (metrics: below lists every reference error with
# "error" in its name when it is left out).
title: Surface tension on a static drop (Laplace pressure)
base_config:
  scene: {name: laplace}
  resolution: {h_over_dx: 2.1}
  models:
    kernel: wendland_c2
    correction: bonet_lok
    scheme: df
    pressure_solver: pyamg_bicgstab
    shifting: xu2009
  time: {t_end: 1.0e-3}
  output: {every: 100000}
axes:
  models.surface_tension: [csf, hu_adams, pairwise]
  resolution.dx: [1.0e-5, 6.67e-6, 5.0e-6]
resolution: resolution.dx
