# A drainage through your own micro-model, given as a PNG (solid dark): docs/tutorial.md, section 4.
# The image is the porous part only; its top and bottom rows are the walls, the flow goes from left
# to right through an inflow channel (inflow_length) added before it.  The tutorial writes the
# image out/tutorial/my_model.png (0.5 mm x 0.5 mm, 5 um pixels) and runs from the repository root;
# for your own model point `image` at your PNG and set `pixel_size` (metres per pixel), or
#   porescale run configs/tutorial/image_drainage.yaml --set scene.params.image=MY.png \
#       --set scene.params.pixel_size=4e-6
# Physics and models are those of configs/demo/drainage.yaml (Kunz 2015 Sect. 4.2): water
# (non-wetting) pushed at dp = 1.86 kPa into FC-43 (wetting), sigma = 0.055 N/m, theta0 = 45 deg,
# depth a = 100 um (Hele-Shaw drag and vertical curvature), until the water reaches the outlet.
# dx = 20 um is coarse (a 60 um throat is 3 spacings wide, the interface ~170 um thick): the run
# takes about a minute on one core and is a picture of the invasion, not a converged result.
scene:
  name: micromodel_drainage
  params: {geometry: image, image: out/tutorial/my_model.png, pixel_size: 5.0e-6, inflow_length: 0.2e-3,
           dp: 1.86e3, p_out: 1.0e3, sigma: 0.055, theta0: 45.0,
           rho_w: 1800.0, mu_w: 4.7e-3, rho_n: 1000.0, mu_n: 1.0e-3}
resolution:
  dx: 20.0e-6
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
  diagnostics: [interfacial_areas]
  controllers: [breakthrough_stop]
  params:
    pyamg_bicgstab: {tol: 1.0e-6, reuse: same_shape, backend: numba, fallback: direct}
    clf: {angle: wall_colour}
    hele_shaw: {depth: 100.0e-6, implicit: false}
    vertical_curvature: {depth: 100.0e-6, theta0_deg: 45.0}
    interfacial_areas: {depth: 100.0e-6, theta0: 45.0, region: porous}
    breakthrough_stop: {boundary: outlet, distance: 3.0}
time:
  t_end: 0.03
output:
  dir: out/tutorial/drainage
  every: 100
