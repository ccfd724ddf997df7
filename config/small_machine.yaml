# Reduced settings for small machines: the paper dropped the D''' pass on mobile hardware.
sensor:
  source: tum
  rate: real_time
depth_filter:
  cleanup: {enabled: false}
