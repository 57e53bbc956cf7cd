# Kunz et al. (2015) Sect. 4.1.1: pressure-driven Poiseuille flow between plates, from rest.
# D = 160 um, L = 3D, 7500 particles (50 across D), Dirichlet pressure inlet/outlet by mirrored
# ghosts, Morris no-slip walls.  t* = t u_max / D; the paper compares at t* = 0.67, 1.46, 4.17.
scene:
  name: poiseuille
  params: {D: 160.0e-6, dp: 9.964, particles_across: 50}
resolution:
  h_over_dx: 2.1
models:
  kernel: wendland_c2
  correction: bonet_lok
  scheme: df
  pressure_solver: pyamg_bicgstab
  boundaries: [morris_wall, mirrored_dirichlet]
  params:
    pyamg_bicgstab: {tol: 1.0e-8}
time:
  t_end: 0.0100436   # t* = 4.17 with u_max = 0.06643 m/s
output:
  dir: out/poiseuille
  every: 200
  times: [0.0016137, 0.0035165, 0.0100436]   # t* = 0.67, 1.46, 4.17 (u_max = 0.06643 m/s, D = 160 um)
