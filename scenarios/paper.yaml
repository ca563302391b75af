# The paper's scenario (Park, Bae, Park; docs/algorithm.md, section 10), written out in
# full. It is identical to the built-in default `rmfc.scenario.Scenario()`, which a test
# checks. Every key is optional: a missing key keeps its default, an unknown key is an
# error. Values the paper leaves open are marked (open).
name: paper

plant:
  # The Stanford arm (JPL/Scheinman) with the hand welded beyond the wrist sensor.
  model: package://rmfc/stanford_arm.urdf  # a URL, or a file path relative to this file
  base_frame: base      # welded to the world, which is the task frame W
  hand_body: hand       # welded beyond the wrist sensor; its body frame is S (= flange E)
  torque_limits: []     # N m (N for joint 3) per actuator; [] = the model's effort limits
  # s, the MultibodyPlant's discrete step; must divide sensor.period. Halving it changes
  # the peak error by well under 5 % (tests/test_closed_loop.py).
  time_step: 0.00025
  # IK starting guess (rad; joint 3 in m) for the first set point: picks the branch with
  # the shoulder to the right and the wrist bent about -100 deg, on which all four set
  # points lie with about 30 deg of margin on joint 5.
  initial_q: [-0.35, 1.75, 0.74, -0.70, -1.75, -1.90]

trajectory:
  # Set points of the control point C in W (the DH base frame 0, at the foot of the
  # 0.412 m pedestal). Each row is [n_i, o_i, a_i, p_i] of the homogeneous matrix:
  # rotation columns n, o, a and the position p, in length_unit.
  length_unit: inch
  set_points:
    - name: POSC1
      rows: [[0, 1, 0, 30], [0.6, 0, 0.8, 10], [0.8, 0, -0.6, 2]]
    - name: POSC2
      rows: [[0, 1, 0, 30], [0.6, 0, 0.8, 10], [0.8, 0, -0.6, 4]]
    # The paper prints POSC3 with rows [-0.8, 0, -0.6] and [-0.6, 0, -0.8]: not a
    # rotation (det -0.28), and rmfc refuses it. Corrected to POSC4's rotation, so that
    # 3 -> 4 is a pure 2-inch descent mirroring 1 -> 2.
    - name: POSC3
      rows: [[0, 1, 0, 30], [0.8, 0, -0.6, -10], [-0.6, 0, -0.8, 4]]
    - name: POSC4
      rows: [[0, 1, 0, 30], [0.8, 0, -0.6, -10], [-0.6, 0, -0.8, 2]]
  segment_time: 1.0      # T, s per segment (open)
  transition_time: 0.2   # tau, s: each transition lasts 2 tau around its set point (open)
  settle_time: 1.5       # s after the motion; "final" error is taken at its end (open)

payload:
  # The 4 x 4 x 4 inch solid cube beyond the hand. mass 0 = no load (hand only, 0.5 kg);
  # `rmfc paper` runs 0, 1, 3 (aluminium) and 8 kg (steel) (open: "different masses").
  mass: 0.0
  edge: 0.1016                  # m
  p_SP: [0.0, 0.0, 0.1108]      # m, cube centre in the sensor frame S: 0.06 + 0.0508
  rpy_SP: [0.0, 0.0, 0.0]       # rad, cube orientation in S
  inertia: []                   # kg m^2, principal moments about the cube centre; [] = solid cube
  # What RMFC uses as the load: configured (this section); the other sources are listed
  # in docs/scenario.md (`payload.source`).
  source: configured

# The controller's kind is its tag: !Rmfc (the default, also when untagged) or a baseline,
# each listed in docs/scenario.md (`controller`). A key of another kind is an error.
controller: !Rmfc
  N: 2                   # compare-add steps per servo period, 1 .. servo_period/sensor.period
  servo_period: 0.002    # s, dt (open)
  # rad/s (open; the paper gives no wn). 20 leaves the no-load case unstable: the paper's
  # zeta = (m_a + m_e)/m_e = 42.5 gives Kv dt = 2 zeta wn dt = 3.4 > 2. 10 gives 1.7.
  wn: 10.0
  m_g: 0.0               # kg, drives' reflected mass in m_a = sum m_i + m_g (open)
  p_SC: [0.0254, 0.0254, 0.1616]  # m, control point C in S (= E), with E's orientation
  # Each slot's block, chosen by its tag (a script can swap any: MakeRmfcController(blocks=...)).
  # Here the paper's; every slot's tags and their keys are listed in docs/scenario.md.
  servo: !Pd {damping: !PaperZeta {}}   # stage 2; its damping zeta = (m_a + m_e)/m_e
  estimator: !ForceConvergent           # stage 4
    add_gain: 1.0        # gain of the compare-add step (not in the paper)
  tare: !NoTare {}       # no tare (the paper's)
  null_space: !NoNullSpace {}           # redundancy (n > 6): none (the paper's arm has 6 joints)
  load_error:            # how wrongly every controller knows the payload (the plant keeps the truth)
    mass_factor: 1.0
    com_offset: [0.0, 0.0, 0.0]   # m, in S
    inertia_factor: 1.0

sensor:
  # physical: the wrench the plant's sensor weld transmits; the other models are listed
  # in docs/scenario.md (`sensor.model`).
  model: physical
  period: 0.001          # s, dS: encoders and wrist sensor are sampled every dS
  # Faults, all off: six numbers each, [moment (N m); force (N)] in S.
  noise_sigma: []        # white noise, standard deviation per axis
  bias: []               # constant offset
  saturation: []         # |reading| cap per axis
  dropout_probability: 0.0  # a lost sample holds the last one (counted)
  seed: 0                # of the noise and dropout draws

monitor:
  # A run that passes either bound stops: "diverged": true, exit code 3.
  max_position_error: 0.1    # m, control point against its desired position
  max_joint_velocity: 10.0   # rad/s (m/s for joint 3)
