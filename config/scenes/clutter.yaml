# clutter: the desk crowded with small gray and colored objects (many shadows and contact edges).
description: a table crowded with small objects of several colors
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
  - { name: sphere_big, albedo: [0.75, 0.75, 0.75], shape: { type: sphere, center: [0.25, 0.1, 0.55], radius: 0.15 } }
  - { name: sphere_red, albedo: [0.7, 0.15, 0.1], shape: { type: sphere, center: [-0.05, -0.2, 0.46], radius: 0.06 } }
  - { name: sphere_green, albedo: [0.15, 0.6, 0.2], shape: { type: sphere, center: [0.35, -0.22, 0.45], radius: 0.05 } }
  - { name: box_blue, albedo: [0.15, 0.25, 0.6], shape: { type: box, center: [-0.28, -0.08, 0.51], size: [0.18, 0.18, 0.22], yaw_deg: 20.0 } }
  - { name: box_flat, albedo: [0.8, 0.7, 0.3], shape: { type: box, center: [0.05, 0.2, 0.42], size: [0.25, 0.15, 0.04], yaw_deg: -30.0 } }
  - { name: box_tall, albedo: [0.55, 0.55, 0.55], shape: { type: box, center: [-0.38, 0.2, 0.55], size: [0.08, 0.08, 0.3], yaw_deg: 10.0 } }
  - { name: cylinder, albedo: [0.65, 0.65, 0.65], shape: { type: cylinder, base: [-0.12, 0.22, 0.4], radius: 0.06, height: 0.25 } }
  - { name: can, albedo: [0.2, 0.5, 0.7], shape: { type: cylinder, base: [0.15, -0.2, 0.4], radius: 0.035, height: 0.12 } }
  - { name: box_floor, albedo: [0.55, 0.55, 0.55], shape: { type: box, center: [0.75, 0.55, 0.15], size: [0.3, 0.3, 0.3], yaw_deg: -15.0 } }
