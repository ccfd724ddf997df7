# The whole graph on the built-in synthetic scene, rendered as it plays (no files needed; the
# path tracer takes ~1.5 s a frame on 2 cores — for real-time playback render a folder once with
# `arlight synth` and use tum.launch.yaml).
#   arlight launch launch/synthetic.launch.yaml [scene:=sphere] [light:=switch]
#   ros2 launch launch/synthetic.launch.yaml        (where launch_ros and the arlight package are installed)
launch:
  - arg: {name: config, default: "$(dirname)/../config/synthetic.yaml", description: "parameter file (sections sensor, fusion, depth_filter, illumination, compositor)"}
  - arg: {name: scene, default: desk, description: "built-in scene: desk, sphere, clutter, desk_dynamic, plant_leaves_view"}
  - arg: {name: light, default: front_left, description: "lamp placement: left, front_left, front, front_right, right, switch"}
  - arg: {name: namespace, default: "", description: "namespace of every node and topic"}
  - node:
      pkg: arlight
      exec: fusion
      namespace: "$(var namespace)"
      args: "--config $(var config)"
  - node:
      pkg: arlight
      exec: depth_filter
      namespace: "$(var namespace)"
      args: "--config $(var config)"
  - node:
      pkg: arlight
      exec: illumination
      namespace: "$(var namespace)"
      args: "--config $(var config)"
  - node:
      pkg: arlight
      exec: compositor
      namespace: "$(var namespace)"
      args: "--config $(var config)"
  - node:
      pkg: arlight
      exec: sensor
      namespace: "$(var namespace)"
      args: "--config $(var config)"
      param:
        - {name: path, value: "$(var scene)"}
        - {name: synthetic.light, value: "$(var light)"}
        - {name: qos, value: lossless}
        - {name: wait_for_subscribers, value: 2}
