# desk_dynamic: the desk scene with a paddle (a thin board on a handle, a hand stand-in) sweeping
# through the view above the table at 0.4 m/s, casting a moving shadow.
description: the desk scene with a paddle moving through the view
reference_point: [0.0, 0.0, 0.45]
environment_radiance: [0.08, 0.08, 0.08]
lamp:
  size: [0.5, 0.5]
  radiance: [40.0, 40.0, 40.0]
  distance: 2.0
objects:
  - { name: floor, albedo: [0.5, 0.5, 0.5], shape: { type: plane, center: [0.0, 0.0, 0.0], size: [6.0, 6.0] } }
  - { name: table_top, albedo: [0.6, 0.6, 0.6], shape: { type: box, center: [0.0, 0.0, 0.38], size: [1.0, 0.7, 0.04] } }
  - { name: table_leg0, albedo: [0.6, 0.6, 0.6], shape: { type: box, center: [0.45, 0.3, 0.18], size: [0.05, 0.05, 0.36] } }
  - { name: table_leg1, albedo: [0.6, 0.6, 0.6], shape: { type: box, center: [-0.45, 0.3, 0.18], size: [0.05, 0.05, 0.36] } }
  - { name: table_leg2, albedo: [0.6, 0.6, 0.6], shape: { type: box, center: [0.45, -0.3, 0.18], size: [0.05, 0.05, 0.36] } }
  - { name: table_leg3, albedo: [0.6, 0.6, 0.6], shape: { type: box, center: [-0.45, -0.3, 0.18], size: [0.05, 0.05, 0.36] } }
  - { name: sphere, albedo: [0.75, 0.75, 0.75], shape: { type: sphere, center: [0.18, 0.05, 0.6], radius: 0.2 } }
  - { name: box_blue, albedo: [0.15, 0.25, 0.6], shape: { type: box, center: [-0.28, -0.08, 0.51], size: [0.18, 0.18, 0.22], yaw_deg: 20.0 } }
  - { name: cylinder, albedo: [0.65, 0.65, 0.65], shape: { type: cylinder, base: [-0.12, 0.22, 0.4], radius: 0.06, height: 0.25 } }
  - { name: box_floor, albedo: [0.55, 0.55, 0.55], shape: { type: box, center: [0.75, 0.55, 0.15], size: [0.3, 0.3, 0.3], yaw_deg: -15.0 } }
  - { name: paddle, albedo: [0.8, 0.6, 0.45], velocity: [0.4, 0.0, 0.0], shape: { type: box, center: [-0.6, -0.15, 0.75], size: [0.12, 0.02, 0.16] } }
  - { name: paddle_handle, albedo: [0.8, 0.6, 0.45], velocity: [0.4, 0.0, 0.0], shape: { type: cylinder, base: [-0.6, -0.15, 0.83], radius: 0.015, height: 0.3 } }
