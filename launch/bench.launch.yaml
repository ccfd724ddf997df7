# `arlight bench --graph`: the five stage nodes, each its own process, on a TUM-layout folder
# played as fast as the graph takes it (config/demo.yaml: paced on compositor/image, at most 2
# frames in flight). No recorder: the bench measures the stages and their transport only.
#   arlight launch launch/bench.launch.yaml path:=target/demo-cache/<sequence> mode:=fast
launch:
  - arg: {name: path, description: "TUM-layout folder to play (the bench renders one)"}
  - arg: {name: config, default: "$(dirname)/../config/demo.yaml", description: "parameter file"}
  - arg: {name: mode, default: full, description: "full (the paper's Ours) or fast (OursFast): illumination.mode and compositor.mode"}
  - node:
      pkg: arlight
      exec: compositor
      args: "--config $(var config)"
      param:
        - {name: mode, value: "$(var mode)"}
  - node:
      pkg: arlight
      exec: illumination
      args: "--config $(var config)"
      param:
        - {name: mode, value: "$(var mode)"}
  - node: {pkg: arlight, exec: depth_filter, args: "--config $(var config)"}
  - node: {pkg: arlight, exec: fusion, args: "--config $(var config)"}
  - node:
      pkg: arlight
      exec: sensor
      args: "--config $(var config)"
      param:
        - {name: path, value: "$(var path)"}
        # fusion and the depth filter on camera/depth/image; the bench's observer listens on
        # camera/color/image_raw before the graph starts.
        - {name: wait_for_subscribers, value: 2}
