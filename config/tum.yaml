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
  merge: {k: 20, lambda_i: 7.0, lambda_d: 0.05}
  denoise: {k: 8, lambda_i: 7.0, subsample: 5}
  cleanup: {k: 2, enabled: true}
