# Kunz et al. (2015) Sect. 4.1.2 (Fig. 6-7): capillary rise of Fluorinert FC-43 (wetting, 1800 kg/m^3,
# 4.7e-3 Pa s) against water (non-wetting, 1000 kg/m^3, 1.0e-3 Pa s) between two plates d = 1.55 mm
# apart, H = 9.3 mm, theta0 = 45 deg, sigma = 0.055 N/m, gravity; p_bottom = rho_n g H = 91.2 Pa,
# p_top = 0 (mirrored ghosts).  Coarse: 12 particles across the gap (dx = 129 um), ~2500 steps.
# Start: mean w level h_w0 = 3.1 mm (H / 3), static meniscus arc, hydrostatic pressure, at rest.
scene:
  name: capillary_rise
  params: {height: 9.3e-3, gap: 1.55e-3, h_w0: 3.1e-3, theta0: 45.0, sigma: 0.055, rho_w: 1800.0, rho_n: 1000.0,
           mu_w: 4.7e-3, mu_n: 1.0e-3, g: 9.81, p_top: 0.0, particles_across: 12}
resolution:
  h_over_dx: 2.1
models:
  kernel: wendland_c2
  correction: bonet_lok
  scheme: dfdi
  pressure_solver: pyamg_bicgstab
  surface_tension: csf
  contact_line: clf
  shifting: xu2009
  boundaries: [morris_wall, mirrored_dirichlet]
  params:
    pyamg_bicgstab: {tol: 1.0e-6, reuse: same_shape}
time:
  t_end: 0.15
output:
  dir: out/capillary_rise
  every: 200
