# A closed 1 mm x 1 mm box of water at rest under gravity (Morris no-slip walls, 5 layers).
# Reference: p = rho g (H - y) + const, v = 0.  2000 steps.
scene:
  name: hydrostatic
  params: {width: 1.0e-3, height: 1.0e-3, particles_across: 40}
resolution:
  h_over_dx: 2.1
models:
  kernel: wendland_c2
  correction: bonet_lok
  scheme: df
  pressure_solver: pyamg_bicgstab
  boundaries: [morris_wall]
  params:
    pyamg_bicgstab: {tol: 1.0e-8}
time:
  t_end: 10.0
  max_steps: 2000
output:
  dir: out/hydrostatic
  every: 200
