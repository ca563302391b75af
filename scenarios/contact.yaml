# A force task: the Stanford arm's probe presses a face with 10 N, slides 10 cm along it
# at 5 cm/s and lets go (docs/contact.md). The probe, a 1 cm sphere, sits at the control
# point C, 20 cm out along the hand's axis; the hand points straight down.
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
