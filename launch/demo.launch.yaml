# The demo's graph (`./arlight demo` loads this file): every stage node that exists, the sensor
# playing a TUM-layout folder losslessly, and the recorder writing the run into a bag.
#   arlight launch launch/demo.launch.yaml path:=target/demo-cache/<sequence> bag:=out/demo/bag
launch:
  - arg: {name: path, description: "TUM-layout folder to play (the demo renders one)"}
  - arg: {name: bag, description: "bag folder the recorder creates"}
  - arg: {name: config, default: "$(dirname)/../config/demo.yaml", description: "parameter file"}
  - arg: {name: subscribers, default: "4", description: "listeners of camera/depth/image the sensor waits for: fusion, depth_filter, recorder and the demo's observer"}
  - node: {pkg: arlight, exec: compositor, args: "--config $(var config)"}
  - node: {pkg: arlight, exec: illumination, args: "--config $(var config)"}
  - node: {pkg: arlight, exec: depth_filter, args: "--config $(var config)"}
  - node: {pkg: arlight, exec: fusion, args: "--config $(var config)"}
  - node:
      pkg: arlight
      exec: record
      name: recorder
      # The camera, ground truth, pose and light topics; the G-buffers (~7 MB a frame each) are
      # left out: replaying the camera topics into the stages makes them again.
      args: "-o $(var bag) --compression zstd camera/color/image_raw camera/color/camera_info camera/depth/image camera/depth/camera_info ground_truth/pose ground_truth/light /tf fusion/pose fusion/status illumination/light illumination/dominant_direction illumination/environment compositor/image"
  - node:
      pkg: arlight
      exec: sensor
      args: "--config $(var config)"
      param:
        - {name: path, value: "$(var path)"}
        - {name: wait_for_subscribers, value: "$(var subscribers)"}
