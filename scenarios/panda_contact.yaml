# The Panda wiping a table: a force task (docs/contact.md) on the Franka Emika Panda of
# `scenarios/panda.yaml` (its plant section: the URDF from example-robot-data, completed with
# a wrist sensor on the flange and the hand on it), the hand alone, tool pointing down. A
# 1 cm probe at the TCP, between the fingertips, presses a table top with 10 N, wipes 10 cm
# sideways along it at 5 cm/s and lets go. `rmfc run panda_contact`.
name: panda_contact

plant:
  model: package://example-robot-data/robots/panda_description/urdf/panda.urdf
  base_frame: panda_link0
  actuated_joints: [panda_joint1, panda_joint2, panda_joint3, panda_joint4, panda_joint5, panda_joint6, panda_joint7]
  hand_body: panda_hand
  sensor_link: panda_link8
  sensor_pose: [0.0, 0.0, 0.035, 0.0, 0.0, -0.7853981633974483]
  # IK guess (rad) for the start: the Panda's ready pose, elbow up.
  initial_q: [0.0, -0.3, 0.0, -2.2, 0.0, 1.9, 0.785]

controller: !Rmfc
  p_SC: [0.0, 0.0, 0.1034]  # m: the Panda's TCP, between the fingertips
  # The contact task's servo (scenarios/contact.yaml), stiffer: wn 70 halves the wipe's
  # lag of wn 50 (0.36 against 0.63 mm); from wn 90 the force ripples.
  wn: 70.0
  servo: !Pid
    damping: !CappedZeta {zeta_max: 4}
    integral_time: 0.05
  # The Panda's redundant joint held near the start posture: left free, the self-motion
  # runs panda_joint2 into its limit at the end of the ramp, and the probe bounces off.
  null_space: !DynamicNullSpace {}

trajectory:
  length_unit: m
  set_points:
    - name: above
      rows: [[1, 0, 0, 0.50], [0, -1, 0, 0.0], [0, 0, -1, 0.30]]
  settle_time: 0.5

contact: !Surface
  position: [0.5, 0.0, 0.27]  # the table top, 2 cm below the probe
  size: [0.6, 0.8, 0.05]
  friction: 0.3
  force: 10.0
  approach_speed: 0.02
  slide: [0.0, 0.1]
  slide_speed: 0.05
