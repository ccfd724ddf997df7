# The demo (./arlight demo): the built-in synthetic sequence played through the graph without
# losing a frame. sensor.path is set by the demo to the rendered (or cached) sequence.
sensor:
  source: tum
  rate: fixed
  fixed_rate_hz: 5.0        # lossless QoS: slower stages queue frames, none is dropped
  qos: lossless             # reliable keep-all camera topics: the observer and the filter get every frame
  wait_for_subscribers: 3   # fusion, the depth filter and the demo's observer (on camera/depth/image)
depth_filter: {}            # the paper's values: merge k=20 λI=7 λD=5 cm, denoise k=8, clean-up k=2
fusion: {}                  # 256³ voxels over the 2×2×2 m workspace, ICP from the true first pose
illumination: {}            # N = 64 directions, directional + sky/ground ambient readout
