# The demo (./arlight demo): the built-in synthetic sequence played through the graph without
# losing a frame. sensor.path is set by the demo to the rendered (or cached) sequence.
sensor:
  source: tum
  rate: fixed
  fixed_rate_hz: 5.0        # the CPU depth filter takes ~0.1-0.2 s a frame on 2 cores
  reliable: true            # reliable camera topics: the observer and the filter get every frame
  wait_for_subscribers: 2   # the depth filter and the demo's observer
depth_filter: {}            # the paper's values: merge k=20 λI=7 λD=5 cm, denoise k=8, clean-up k=2
