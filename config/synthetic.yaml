# The built-in synthetic desk rendered as it plays (no files needed), for `arlight run` and the
# synthetic launch file: 30 frames, 16 samples per pixel, Kinect-like depth noise, lamp front_left.
# The path tracer takes ~1.5 s a frame on 2 cores; for real-time playback render once with
# `arlight synth` and play the folder with config/tum.yaml.
sensor:
  source: synthetic
  path: desk
  rate: as_fast_as_possible
  synthetic:
    light: front_left
    frames: 30
    spp: 16
    noise: kinect
fusion: {}
depth_filter: {}
transfer:
  reference_albedo: 0.6     # the desk scene's real surfaces (floor 0.5, table 0.6)
illumination: {}
compositor: {}
