# A Universal Robots UR5 (6 joints) from example-robot-data, under RMFC, holding a 1 kg
# cube. `rmfc run ur5`. The URDF welds base_link to its own `world` link and has no wrist
# sensor and no hand; this section says how the station completes it:
#   - base_link is welded to W (the floor under the shoulder), replacing the URDF's world joint;
#   - the six joints are driven through the URDF's transmissions and effort limits
#     (150 N m, 28 N m at the wrist);
#   - a 35 mm wrist F/T sensor sits on the tool flange (tool0, 82.3 mm beyond wrist 3),
#     and rmfc's 0.5 kg hand (models/wrist_hand.urdf, the Stanford arm's) is mounted on
#     it. S is the hand's frame, on the sensor's tool face; the cube and the control
#     point C sit where they do on the Stanford arm's hand.
# The path of C in W, tool pointing down: up 5 cm, 8 cm sideways while turning 16.3 deg
# about the vertical, down 5 cm.
name: ur5

plant:
  model: package://example-robot-data/robots/ur_description/urdf/ur5_robot.urdf
  base_frame: base_link
  hand_model: package://rmfc/wrist_hand.urdf
  hand_body: hand
  sensor_link: wrist_3_link
  sensor_pose: [0.0, 0.1173, 0.0, -1.5707963267948966, 0.0, 0.0]
  # IK guess (rad) for P1: shoulder up, elbow up, wrist down.
  initial_q: [0.0, -1.2, 1.6, -1.97, -1.57, 0.0]

payload:
  mass: 1.0

# A loop for a real link (docs/lcm.md, "A real Panda"): a driver follows a command a tick
# after the status it answers, at best; the paper's compare-add then has one tick of margin
# here, the delay-tolerant one two (benchmarks/delay_margin.py).
controller: !Rmfc
  estimator: !DelayTolerant {}

trajectory:
  length_unit: m
  set_points:
    - name: P1
      rows: [[1, 0, 0, 0.40], [0, -1, 0, 0.20], [0, 0, -1, 0.25]]
    - name: P2
      rows: [[1, 0, 0, 0.40], [0, -1, 0, 0.20], [0, 0, -1, 0.30]]
    - name: P3
      rows: [[0.96, 0.28, 0, 0.40], [0.28, -0.96, 0, 0.28], [0, 0, -1, 0.30]]
    - name: P4
      rows: [[0.96, 0.28, 0, 0.40], [0.28, -0.96, 0, 0.28], [0, 0, -1, 0.25]]
