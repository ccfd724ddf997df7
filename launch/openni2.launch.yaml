# The whole graph on a live OpenNI2 device (PrimeSense, Xtion, Structure; Kinect v1 with its
# driver): camera topics with the sensor-data QoS, real-time.
#   arlight launch launch/openni2.launch.yaml [device:=<URI>]
launch:
  - arg: {name: config, default: "$(dirname)/../config/demo.yaml", description: "parameter file (its sensor section is overridden below)"}
  - arg: {name: device, default: "", description: "OpenNI2 device URI; empty = the first device"}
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
        - {name: source, value: openni2}
        - {name: path, value: "$(var device)"}
        - {name: rate, value: real_time}
        - {name: qos, value: reliable}
        - {name: wait_for_subscribers, value: 0}
