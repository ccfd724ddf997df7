# plant_leaves_view: Fig. 1 (middle) of the paper — a plant's leaves above the table move out of
# the field of view, but their shadow on the table must remain. The "leaves" (flat boxes) float
# 0.4 m from the table toward the front_left lamp and move on toward it at 0.5 m/s: along the
# light's direction, so they leave the view (up and left) within about 1.5 s while their shadow on
# the table stays where it was. Use it with --light front_left.
description: leaves of a plant leave the field of view while their shadow stays on the table
reference_point: [0.0, 0.0, 0.45]
environment_radiance: [0.08, 0.08, 0.08]
lamp:
  size: [0.5, 0.5]
  radiance: [40.0, 40.0, 40.0]
  distance: 2.0
camera: { type: static, eye: [0.1, -1.1, 0.95] }
objects:
  - { name: floor, albedo: [0.5, 0.5, 0.5], shape: { type: plane, center: [0.0, 0.0, 0.0], size: [6.0, 6.0] } }
  - { name: table_top, albedo: [0.6, 0.6, 0.6], shape: { type: box, center: [0.0, 0.0, 0.38], size: [1.0, 0.7, 0.04] } }
  - { name: table_leg0, albedo: [0.6, 0.6, 0.6], shape: { type: box, center: [0.45, 0.3, 0.18], size: [0.05, 0.05, 0.36] } }
  - { name: table_leg1, albedo: [0.6, 0.6, 0.6], shape: { type: box, center: [-0.45, 0.3, 0.18], size: [0.05, 0.05, 0.36] } }
  - { name: table_leg2, albedo: [0.6, 0.6, 0.6], shape: { type: box, center: [0.45, -0.3, 0.18], size: [0.05, 0.05, 0.36] } }
  - { name: table_leg3, albedo: [0.6, 0.6, 0.6], shape: { type: box, center: [-0.45, -0.3, 0.18], size: [0.05, 0.05, 0.36] } }
  - { name: sphere, albedo: [0.75, 0.75, 0.75], shape: { type: sphere, center: [0.18, 0.05, 0.5], radius: 0.1 } }
  - { name: leaf0, albedo: [0.2, 0.5, 0.15], velocity: [-0.2273, -0.2273, 0.383], shape: { type: box, center: [-0.28, -0.18, 0.706], size: [0.3, 0.18, 0.01], yaw_deg: 30.0 } }
  - { name: leaf1, albedo: [0.2, 0.5, 0.15], velocity: [-0.2273, -0.2273, 0.383], shape: { type: box, center: [-0.43, -0.08, 0.716], size: [0.22, 0.12, 0.01], yaw_deg: -20.0 } }
  - { name: leaf2, albedo: [0.2, 0.5, 0.15], velocity: [-0.2273, -0.2273, 0.383], shape: { type: box, center: [-0.13, -0.33, 0.696], size: [0.2, 0.1, 0.01], yaw_deg: 70.0 } }
