# A TUM RGB-D folder (or any folder in that layout: our synthetic datasets, the Mitsuba reference).
# Set sensor.path here or on the command line: arlight node sensor --config config/tum.yaml
#   --ros-args -p path:=/data/rgbd_dataset_freiburg1_xyz
# Every key below is also a ROS parameter of its node; absent keys take the paper's values.
sensor:
  source: tum
  rate: real_time
  speed: 1.0
  intrinsics_preset: auto   # fr1/fr2/fr3 from the folder name; calibration.yaml in the folder wins
depth_filter:
  merge: {k: 20, lambda_i: 7.0, lambda_d: 0.05, trusted_fill: true}   # trusted_fill: false = eqs 1–3 exactly
  denoise: {k: 8, lambda_i: 7.0, subsample: 5}
  cleanup: {k: 2, enabled: true}
compositor:
  # Virtual objects live in the world frame of fusion (its first pose: ground_truth/pose of the
  # dataset, else fusion.initial_pose); place them on a surface of your scene.
  objects:
    - name: ball
      shape: {type: sphere, radius: 0.05}
      albedo: [0.8, 0.8, 0.8]
      t_world_object: {translation: [0.0, 0.0, 0.05]}
  mode: full                # fast: OursFast (4×4 grid, bicubic upsampling)
  shadows: directional      # sh: the paper's eq 13 path
