# The model matrix on the quantity that decides a drainage's invasion path: the capillary pressure a
# meniscus holds at rest in a throat (Kunz Eq. 29-30), against the reference set (csf + clf with
# wall-colour angles + dfdi, standard projection).  A water/FC-43 meniscus in a 160 um throat
# (depth 100 um, theta0 = 45 deg) is held at rest by the PI control of the wetting-side pressure
# (configs/kunz2015/throat_entry_pressure.yaml).  Errors:
#   p_c_rel_error     the held p_c (averaged over 2-4 ms) against sigma cos(theta0) (2/b + 2/a) = 1263.95 Pa
#   capillary_number  the spurious speed at rest, max(mu) <max |v|> / sigma over the same window
# Each variant changes one model of the reference set: hu_adams or pairwise surface tension (pairwise
# brings its own wetting through solid pair forces, so no clf), the CLF angle from the local colour
# normal (Kunz) instead of the wall colours, the incremental projection, the divergence-free scheme
# alone (no density-invariant correction).  Two resolutions: 10 and 16 across the throat.
#   porescale compare configs/compare/throat_entry_models.yaml --workers 2 --out out/compare/throat_entry_models
title: Models on the entry pressure of a throat (held p_c at rest, Eq. 29-30)
base: ../kunz2015/throat_entry_pressure.yaml
set:
  time.t_end: 4.0e-3
  time.capillary_factor: 0.7
  scene.params.average_after: 2.0e-3
  models.params.pyamg_bicgstab: {tol: 1.0e-4, reuse: same_shape, backend: numba, fallback: direct}
  output.every: 100000
axes:
  variant:
    - {value: reference}
    - {value: hu_adams, set: {models.surface_tension: hu_adams}}
    - {value: pairwise,
       set: {models.surface_tension: pairwise, models.contact_line: null, models.params.clf: null}}
    - {value: clf_local, set: {models.params.clf.angle: local}}
    - {value: incremental, set: {models.params.dfdi.projection: incremental}}
    - {value: df, set: {models.scheme: df}}
  scene.params.particles_across: [10, 16]
resolution: scene.params.particles_across
metrics: [p_c_rel_error, capillary_number]
