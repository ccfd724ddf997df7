# `arlight bench --graph --composed`: the bench's graph with the four processing stages hosted
# by one container process (each still its own node, topics and parameters) and the sensor in
# its own; compare with launch/bench.launch.yaml (every node its own process).
#   arlight launch launch/bench_composed.launch.yaml path:=target/demo-cache/<sequence> mode:=fast
launch:
  - arg: {name: path, description: "TUM-layout folder to play (the bench renders one)"}
  - arg: {name: config, default: "$(dirname)/../config/demo.yaml", description: "parameter file"}
  - arg: {name: mode, default: full, description: "full (the paper's Ours) or fast (OursFast): illumination.mode and compositor.mode"}
  - node_container:
      pkg: arlight
      exec: container
      name: stages
      args: "--config $(var config)"
      composable_node:
        - pkg: arlight
          plugin: arlight::Compositor
          param:
            - {name: mode, value: "$(var mode)"}
        - pkg: arlight
          plugin: arlight::Illumination
          param:
            - {name: mode, value: "$(var mode)"}
        - {pkg: arlight, plugin: arlight::DepthFilter}
        - {pkg: arlight, plugin: arlight::Fusion}
  - node:
      pkg: arlight
      exec: sensor
      args: "--config $(var config)"
      param:
        - {name: path, value: "$(var path)"}
        # fusion and the depth filter on camera/depth/image; the bench's observer listens on
        # camera/color/image_raw before the graph starts.
        - {name: wait_for_subscribers, value: 2}
