# The model matrix on a drainage to breakthrough: the five-pillar micro-model of
# configs/kunz2015/mini_drainage.yaml (dp = 1.86 kPa; every throat but the 70 um one below its
# entry pressure) with the time step and PPE settings of the full micro-model drainage
# (configs/kunz2015/dynamic_drainage.yaml: capillary factor 0.7, AMG tol 1e-4, density-invariance
# tol 1e-2).  Each variant changes one model of the reference set (csf + clf with wall-colour
# angles + dfdi, standard projection), as in configs/compare/throat_entry_models.yaml.  Errors:
#   breakthrough_time_error        |t_bt - t_ref| / t_ref
#   breakthrough_saturation_error  |S_w,bt - S_w,ref|
#   volume_balance_error           |net volume in - net volume out| / pore volume
#   invaded_above_entry_pressure   throats invaded whose Eq. 29-30 entry pressure exceeds dp (count)
# against the reference set at dx = 8.33 um (60 across): breakthrough at t = 9.7145 ms, S_w = 0.2982
# (3524 steps, volume balance 1.3e-3, no throat invaded above its entry pressure), from
#   porescale run configs/kunz2015/mini_drainage.yaml --set resolution.dx=8.333333333333333e-6 \
#       [the set: block below] --out out/mini_ref_dx8
# Resolutions: dx = 16.7 and 12.5 um (30 and 40 across the 0.5 mm width; the 70 um throat is 4.2 and
# 5.6 spacings wide).  A variant that does not break through before t_end has no breakthrough errors (its row says so).
#   porescale compare configs/compare/mini_drainage_models.yaml --workers 2 --out out/compare/mini_drainage_models
title: Models on the five-pillar drainage to breakthrough (dp = 1.86 kPa)
base: ../kunz2015/mini_drainage.yaml
set:
  time.t_end: 0.03
  time.capillary_factor: 0.7
  models.params.pyamg_bicgstab: {tol: 1.0e-4, amg: rs, smoother: gs_fb, reuse: remap, backend: numba, fallback: direct}
  models.params.dfdi: {density_tol: 1.0e-2}
  scene.params.reference_breakthrough: [9.7145e-3, 0.2982]
  output.every: 100000
axes:
  variant:
    - {value: reference}
    - {value: hu_adams, set: {models.surface_tension: hu_adams}}
    - {value: pairwise,
       set: {models.surface_tension: pairwise, models.contact_line: null, models.params.clf: null}}
    - {value: clf_local, set: {models.params.clf.angle: local}}
    - {value: incremental, set: {models.params.dfdi.projection: incremental}}
    - {value: df, set: {models.scheme: df, models.params.dfdi: null}}
  resolution.dx: [16.666666666666668e-6, 12.5e-6]
resolution: resolution.dx
metrics: [breakthrough_time_error, breakthrough_saturation_error, volume_balance_error]
