# The 7-joint KUKA iiwa 14-like arm (models/iiwa_like.urdf) under RMFC, no load.
# `rmfc run scenarios/iiwa_like.yaml`. The path of the control point C, in W (the floor
# under joint 1), with the tool pointing down: up 5 cm, 8 cm sideways while turning
# 16.3 deg about the vertical (cos 0.96, sin 0.28), down 5 cm. The chains'
# scenarios (chain12/24/48.yaml) use the same path.
# Stage 5 is J^T only: the arm's one redundant degree of freedom (its self-motion) is
# not commanded by RMFC; a null-space term is a separate block.
name: iiwa_like

plant:
  model: ../models/iiwa_like.urdf
  # IK guess (rad) for P1: shoulder forward, elbow bent back, wrist bent down, q1 = q3 =
  # q5 = q7 = 0 (elbow up, in the x-z plane).
  initial_q: [0.0, 0.45, 0.0, -1.25, 0.0, 1.45, 0.0]

trajectory:
  length_unit: m
  set_points:
    - name: P1
      rows: [[-1, 0, 0, 0.55], [0, 1, 0, 0.0], [0, 0, -1, 0.40]]
    - name: P2
      rows: [[-1, 0, 0, 0.55], [0, 1, 0, 0.0], [0, 0, -1, 0.45]]
    - name: P3
      rows: [[-0.96, -0.28, 0, 0.55], [-0.28, 0.96, 0, 0.08], [0, 0, -1, 0.45]]
    - name: P4
      rows: [[-0.96, -0.28, 0, 0.55], [-0.28, 0.96, 0, 0.08], [0, 0, -1, 0.40]]
