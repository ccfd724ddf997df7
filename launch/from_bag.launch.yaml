# The stages downstream of a recording: a bag of camera topics (the demo's bag/, or one recorded
# from a live sensor with `arlight record`) replayed into fusion → depth_filter → illumination → compositor.
#   arlight launch launch/from_bag.launch.yaml bag:=out/demo/bag [rate:=0.5]
# Bag topics are absolute names, so these files run in the root namespace. The replay holds the
# first message until fusion and the depth filter subscribe.
launch:
  - arg: {name: bag, description: "rosbag2 bag folder with the camera topics"}
  - arg: {name: rate, default: "1.0", description: "replay speed (0 = as fast as subscribers take them)"}
  - arg: {name: config, default: "$(dirname)/../config/demo.yaml", description: "parameter file"}
  - node: {pkg: arlight, exec: compositor, args: "--config $(var config)"}
  - node: {pkg: arlight, exec: illumination, args: "--config $(var config)"}
  - node: {pkg: arlight, exec: depth_filter, args: "--config $(var config)"}
  - node: {pkg: arlight, exec: fusion, args: "--config $(var config)"}
  - node:
      pkg: arlight
      exec: replay
      name: replay
      args: "$(var bag) --rate $(var rate) --wait-for-subscribers 1 --topics /camera/color/image_raw /camera/color/camera_info /camera/depth/image /camera/depth/camera_info /ground_truth/pose"
