# No load at wn = 20 rad/s (our choice; the paper gives no wn), held 16 s after the motion: the oscillation at
# about 3.3 Hz grows (peak error per 2 s window rises from 4.3 mm at 6 s to 10.4 mm at
# 18 s). With rmfc's default wn = 10 the same run decays. `rmfc run` this file.
name: spec_wn20_noload_long
controller:
  wn: 20.0
payload:
  mass: 0.0
trajectory:
  settle_time: 16.0
