# The demo (./arlight demo): the built-in synthetic sequence played through the graph without
# losing a frame. sensor.path is set by the demo to the rendered (or cached) sequence.
sensor:
  source: tum
  rate: as_fast_as_possible # paced by the graph itself (pace_on), not by the recording's clock
  pace_on: compositor/image # the next frame goes out when an AR frame comes back…
  max_in_flight: 2          # …with at most 2 frames in the graph: bounded latency, nothing queued
  qos: lossless             # reliable keep-all camera topics: the observer and the filter get every frame
  wait_for_subscribers: 3   # fusion, the depth filter and the demo's observer (on camera/depth/image)
depth_filter: {}            # the paper's values (merge k=20 λI=7 λD=5 cm, denoise k=8, clean-up k=2) + merge.trusted_fill
fusion: {}                  # 256³ voxels over the 2×2×2 m workspace, ICP from the true first pose
transfer:                   # N = 64 directions, r = 0.25 m, continuous K (eq 8): for the fit and the AR frame
  reference_albedo: 0.6     # the desk scene's real surfaces (floor 0.5, table 0.6, spheres 0.65–0.75)
illumination: {}            # directional + sky/ground ambient readout
compositor: {}              # the default virtual sphere on the desk, full resolution, shadow rays, indirect light
