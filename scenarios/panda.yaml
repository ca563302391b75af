# A Franka Emika Panda (7 joints) from example-robot-data, under RMFC, holding a 1 kg cube.
# `rmfc run panda`. The URDF has no wrist sensor, no transmissions and a floating base;
# this section says how the station completes it:
#   - panda_link0 is welded to W (the floor under joint 1);
#   - joints 1-7 are driven, with the URDF's effort limits (87 N m, 12 N m at the wrist);
#     the fingers are welded closed;
#   - a 35 mm wrist F/T sensor sits on the flange (panda_link8), and the Panda hand
#     (0.73 kg, fingers 2 x 15 g) is mounted on it, turned -45 deg about z as in the URDF.
#     S is the hand's frame, on the sensor's tool face.
# The path of the control point C (between the fingertips) in W, tool pointing down: up
# 5 cm, 8 cm sideways while turning 16.3 deg about the vertical, down 5 cm.
name: panda

plant:
  model: package://example-robot-data/robots/panda_description/urdf/panda.urdf
  base_frame: panda_link0
  actuated_joints: [panda_joint1, panda_joint2, panda_joint3, panda_joint4, panda_joint5, panda_joint6, panda_joint7]
  hand_body: panda_hand
  sensor_link: panda_link8
  sensor_pose: [0.0, 0.0, 0.035, 0.0, 0.0, -0.7853981633974483]
  # IK guess (rad) for P1: the Panda's ready pose, elbow up.
  initial_q: [0.0, -0.3, 0.0, -2.2, 0.0, 1.9, 0.785]

payload:
  mass: 1.0
  p_SP: [0.0, 0.0, 0.1542]  # m: the cube's face at the fingertips (0.1034 m), centre 2 in beyond

controller: !Rmfc
  p_SC: [0.0, 0.0, 0.1034]  # m: the Panda's TCP, between the fingertips
  # A loop for a real link (docs/lcm.md, "A real Panda"): Drake's Franka driver follows a
  # command a tick after the status it answers, at best, and the paper's compare-add
  # diverges with two ticks of delay; the delay-tolerant one pairs each reading with the
  # wrench in flight.
  estimator: !DelayTolerant {}
  # The redundant joint's self-motion held: left free, the Jacobian transpose leaves it
  # undamped, and the joints reach 7.6 rad/s (the URDF's limits are 2.175 and 2.61 rad/s)
  # while the control point tracks to 1.7 mm.
  null_space: !SimpleNullSpace {}

trajectory:
  length_unit: m
  set_points:
    - name: P1
      rows: [[1, 0, 0, 0.50], [0, -1, 0, 0.0], [0, 0, -1, 0.30]]
    - name: P2
      rows: [[1, 0, 0, 0.50], [0, -1, 0, 0.0], [0, 0, -1, 0.35]]
    - name: P3
      rows: [[0.96, 0.28, 0, 0.50], [0.28, -0.96, 0, 0.08], [0, 0, -1, 0.35]]
    - name: P4
      rows: [[0.96, 0.28, 0, 0.50], [0.28, -0.96, 0, 0.08], [0, 0, -1, 0.30]]
