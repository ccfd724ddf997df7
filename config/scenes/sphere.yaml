# sphere: one diffuse sphere on a floor, the light-probe case (its brightest normal points at the lamp).
description: one diffuse sphere on a floor (light probe)
reference_point: [0.0, 0.0, 0.45]
environment_radiance: [0.08, 0.08, 0.08]
lamp:
  size: [0.5, 0.5]
  radiance: [40.0, 40.0, 40.0]
  distance: 2.0
objects:
  - { name: floor, albedo: [0.5, 0.5, 0.5], shape: { type: plane, center: [0.0, 0.0, 0.0], size: [6.0, 6.0] } }
  - { name: sphere, albedo: [0.8, 0.8, 0.8], shape: { type: sphere, center: [0.0, 0.0, 0.45], radius: 0.3 } }
