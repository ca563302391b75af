# The paper's scenario with wn = 20 rad/s instead of rmfc's 10 (the paper gives no wn; both are our choices).
# `rmfc paper --scenario scenarios/spec_wn20.yaml` runs the grid with it: the loaded
# cases track about twice as tightly, but with no load (zeta = 42.5, Kv dt = 3.4 > 2)
# the servo is unstable; see scenarios/spec_wn20_noload_long.yaml.
name: spec_wn20
controller:
  wn: 20.0
