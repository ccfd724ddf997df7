# Replace every stage but one: a bag that holds Gr (`filter/gbuffer`) and the auxiliary buffers
# (`fusion/aux_gbuffers`), recorded from a live graph, replayed into the illumination node alone
# — or into your own node in its place.
#   arlight record filter/gbuffer fusion/aux_gbuffers -o gr_bag   (while a graph runs)
#   arlight launch launch/illumination_from_bag.launch.yaml bag:=gr_bag
launch:
  - arg: {name: bag, description: "rosbag2 bag folder with filter/gbuffer and fusion/aux_gbuffers"}
  - arg: {name: rate, default: "1.0", description: "replay speed (0 = as fast as subscribers take them)"}
  - arg: {name: config, default: "$(dirname)/../config/demo.yaml", description: "parameter file"}
  - node: {pkg: arlight, exec: illumination, args: "--config $(var config)"}
  - node:
      pkg: arlight
      exec: replay
      name: replay
      args: "$(var bag) --rate $(var rate) --wait-for-subscribers 1 --topics /filter/gbuffer /fusion/aux_gbuffers"
