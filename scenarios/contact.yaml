# A force task: the Stanford arm's probe presses a table top with 10 N, slides 10 cm along
# it at 5 cm/s and lets go (docs/contact.md). The probe, a 1 cm sphere, sits at the control
# point C, 20 cm out along the hand's axis; the hand points straight down. The table top is
# 3e5 N/m at the probe (a wooden top on its frame: 1e5-1e6 N/m; issue 32's first face the
# fixed damping lost), held with the stiff face's blocks (docs/contact.md, "Stiff faces").
name: contact
trajectory:
  length_unit: m
  set_points:
    - name: above
      rows: [[0, 1, 0, 0.70], [1, 0, 0, 0.20], [0, 0, -1, 0.03]]
  settle_time: 0.5
controller: !Rmfc
  p_SC: [0.0, 0.0, 0.2]
  # A stiffer servo than the paper's (wn = 10), with its zeta capped at 4 and an
  # integral: friction's 3 N acts on the hand's 0.5 kg (docs/contact.md).
  wn: 50.0
  servo: !Pid
    damping: !CappedZeta {zeta_max: 4}
    integral_time: 0.05
contact: !Surface
  position: [0.75, 0.25, 0.0]
  friction: 0.3
  force: 10.0
  approach_speed: 0.02
  slide: [0.1, 0.0]
  slide_speed: 0.05
  stiffness: 3.0e+5
  expected_stiffness: 1.0e+6  # the stiffest top expected: the touch at 2.5 mm/s
  # k̂ is expected_stiffness, not taken on touch (!OnTouch): taken over the ramp's first
  # 0.2 s it is the face's stiffness at 2-5 N, and a hydroelastic face stiffens with the
  # force (docs/contact.md, "Stiff faces").
  stiffness_estimate: !Assumed {}
  normal_damping_law: !FromStiffness {}
  impact: !SlowTouch {}
  # No force integral (!ForceIntegral): the compare-add already integrates the force
  # error, and a second integrator costs the loop its margin (docs/contact.md, "Stiff faces").
  # The face's friction (0.3 x f_d, against the slide) fed forward at C along the desired
  # slide velocity: the servo's integral is bounded to a few N on the hand's 0.5 kg, so
  # without it 20 N lags the slide by 2.8 mm; with it, 0.1 mm (docs/contact.md, "Stiff faces").
  friction_feedforward: !CoulombFeedforward {friction: 0.3}
