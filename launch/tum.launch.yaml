# The whole graph on a TUM RGB-D folder (rgb.txt, depth.txt; calibration.yaml or a preset;
# groundtruth.txt and lights.json are published as ground truth when present).
#   arlight launch launch/tum.launch.yaml path:=/data/rgbd_dataset_freiburg1_xyz [rate:=fixed]
launch:
  - arg: {name: path, description: "the TUM RGB-D dataset folder"}
  - arg: {name: config, default: "$(dirname)/../config/tum.yaml", description: "parameter file"}
  - arg: {name: rate, default: real_time, description: "real_time, fixed, as_fast_as_possible or single_step"}
  - arg: {name: fixed_rate_hz, default: "5.0", description: "frames per second with rate:=fixed"}
  - arg: {name: qos, default: lossless, description: "camera QoS: lossless (slower stages queue frames instead of losing them), reliable (keep last 10) or sensor_data"}
  - arg: {name: namespace, default: "", description: "namespace of every node and topic"}
  - node: {pkg: arlight, exec: fusion, namespace: "$(var namespace)", args: "--config $(var config)"}
  - node: {pkg: arlight, exec: depth_filter, namespace: "$(var namespace)", args: "--config $(var config)"}
  - node: {pkg: arlight, exec: illumination, namespace: "$(var namespace)", args: "--config $(var config)"}
  - node: {pkg: arlight, exec: compositor, namespace: "$(var namespace)", args: "--config $(var config)"}
  - node:
      pkg: arlight
      exec: sensor
      namespace: "$(var namespace)"
      args: "--config $(var config)"
      param:
        - {name: source, value: tum}
        - {name: path, value: "$(var path)"}
        - {name: rate, value: "$(var rate)"}
        - {name: fixed_rate_hz, value: "$(var fixed_rate_hz)"}
        - {name: qos, value: "$(var qos)"}
        - {name: wait_for_subscribers, value: 2}  # fusion and the depth filter
