# Reduced settings for small machines: the paper dropped the D''' pass on mobile hardware.
# D''s depth guard relies on D''' running after it, so it is off here too.
sensor:
  source: tum
  rate: real_time
fusion:
  volume: {resolution: 128}
depth_filter:
  denoise: {depth_guard: false}
  cleanup: {enabled: false}
illumination:
  mode: fast
compositor:
  mode: fast                # the paper's OursFast: transfer on a 4×4 grid, upsampled
  shadow_rays: 4
