# Kinematic demo of the core: a free disk of particles in rigid rotation (one revolution).
# Reference: exact trajectory; the SPH velocity gradient with the Bonet-Lok correction is exact
# for this linear velocity field, also at the free edge.  Try --set models.correction=none.
scene:
  name: rotating_disk
  params:
    radius: 1.0e-4
    omega: 100.0
resolution:
  h_over_dx: 2.1
models:
  kernel: wendland_c2
  correction: bonet_lok
  scheme: prescribed_motion
time:
  t_end: 0.0628318530718   # one revolution, 2 pi / omega
  cfl: 0.25
output:
  dir: out/rotating_disk
  every: 20
