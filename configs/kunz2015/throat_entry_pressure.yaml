# The entry pressure of a throat (Kunz et al. 2015, Eq. 27-30): a water/Fluorinert meniscus held at
# rest in a throat of width b = 160 um (the micro-model's mean pore size) between the wetting
# (FC-43, bottom plane) and the non-wetting (water, top plane) reservoir, horizontal (g = 0), in a
# gap of depth a = 100 um (Hele-Shaw drag, constant vertical curvature).  The PI controller sets
# the bottom-plane pressure so that no fluid flows through it; the pressure difference it holds is
# the capillary pressure of the discrete interface and contact line.  Reference (Eq. 29-30):
#   p_c = sigma cos(theta0) (2/b + 2/a) = 0.055 cos 45 (12500 + 20000) = 1264 Pa,
# of which 778 Pa is the vertical term of Eq. 30.  It is the pressure a drainage must exceed to
# invade such a throat.  Cost: 16 across, ~2000 particles, dt = 1.3e-6 s (capillary limit),
# ~3900 steps to t = 5 ms; p_c is averaged over t > 3 ms.
scene:
  name: static_meniscus
  params: {height: 640.0e-6, gap: 160.0e-6, h_w0: 320.0e-6, theta0: 45.0, sigma: 0.055, rho_w: 1800.0,
           rho_n: 1000.0, mu_w: 4.7e-3, mu_n: 1.0e-3, g: 0.0, p_top: 0.0, p_bottom: -600.0,
           particles_across: 16, average_after: 3.0e-3}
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
  dimension_reduction: [hele_shaw, vertical_curvature]
  controllers: [inlet_velocity_pi]
  params:
    pyamg_bicgstab: {tol: 1.0e-6, reuse: same_shape}
    clf: {angle: wall_colour}
    # explicit drag: exact steady state under a pressure drive (the implicit one carries O(c dt),
    # docs/models.md); stable for dt < 2/c = 0.64 ms, far above the capillary dt
    hele_shaw: {depth: 100.0e-6, implicit: false}
    vertical_curvature: {depth: 100.0e-6, theta0_deg: 45.0}
    # R ~ 2e3 Pa s/m (Hele-Shaw over the two columns), rho L ~ 0.9 kg/m^2: k_p = 2e4 keeps
    # dt (k_p + R) / (rho L) ~ 0.03; integral time k_p / k_i = 0.5 ms (docs/models.md, Controllers)
    inlet_velocity_pi: {boundary: bottom, reference: top, setpoint: 0.0, kp: 2.0e4, ki: 4.0e7, window: 4}
time:
  t_end: 5.0e-3
output:
  dir: out/kunz2015/throat_entry_pressure
  every: 500
