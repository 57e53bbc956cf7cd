# Decaying Taylor-Green vortex, periodic unit box, U = 1, Re = 100, 50 x 50 particles, to t = 2.
# Reference: max |v| = U exp(-8 pi^2 t / Re).  Work in progress for issue 3 (ISPH engine).
scene:
  name: taylor_green
  params: {U: 1.0, Re: 100.0, particles_per_side: 50}
resolution:
  h_over_dx: 2.1
models:
  kernel: wendland_c2
  correction: bonet_lok
  scheme: df
  pressure_solver: pyamg_bicgstab
  params:
    # relative PPE residual: the projection error is dominated by the O(1e-2) discretisation
    # error, and with a near-divergence-free source 1e-8 sits at the round-off floor (seen: a
    # solve stalling at 1.6e-8 in a fresh environment)
    pyamg_bicgstab: {tol: 1.0e-6}
time:
  t_end: 2.0
  dt: 0.005
output:
  dir: out/taylor_green
  every: 50
