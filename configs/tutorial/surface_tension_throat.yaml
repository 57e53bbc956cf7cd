# Matrix: csf and hu_adams on the entry pressure of one throat, coarse (docs/tutorial.md, section 9).
# The entry pressure (Kunz Eq. 29-30) decides which throats a drainage invades.  Here a water/FC-43
# meniscus in a 160 um throat (depth 100 um, theta0 = 45 deg) is held at rest by the PI controller;
# the scene's error p_c_rel_error is the held p_c, averaged over t > average_after, against
# sigma cos(theta0) (2/b + 2/a) = 1263.95 Pa.  The reference config
# (configs/kunz2015/throat_entry_pressure.yaml: 16 across, 5 ms) is coarsened here to 8 across
# (dx = 20 um) and 3 ms so that the two runs take well under a minute on two cores:
#   porescale compare configs/tutorial/surface_tension_throat.yaml --out out/tutorial/compare
# hu_adams is the separately installed package plugins/porescale-hu-adams; add pairwise (or another
# installed model: `porescale plugins --kind surface_tension`) as a third value of the axis.
title: Surface tension models on the entry pressure of a throat (coarse, 8 across, 3 ms)
base: ../kunz2015/throat_entry_pressure.yaml
set:
  time.t_end: 3.0e-3
  scene.params.average_after: 2.0e-3
  output.every: 100000
axes:
  models.surface_tension: [csf, hu_adams]
  scene.params.particles_across: [8]
resolution: scene.params.particles_across
metrics: [p_c_rel_error]
