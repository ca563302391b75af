# A serial chain of 12 revolute joints (models/chain12.urdf, `rmfc.models.make_chain(12)`:
# axes z, y, y, ..., 1.2 m long, 16.2 kg) under RMFC, no load. `rmfc run scenarios/chain12.yaml`.
# The path of the iiwa-like arm's scenario (iiwa_like.yaml): tool down, up 5 cm, 8 cm
# sideways with a 16.3 deg turn about the vertical, down 5 cm.
# Stage 5 is J^T only: the chain's 6 redundant degrees of freedom are not
# commanded by RMFC; a null-space term is a separate block.
name: chain12

plant:
  model: ../models/chain12.urdf
  # IK guess (rad) for P1: the chain bent into a half circle, 0 on the z joints and
  # 3 pi / (2 n) on each y joint.
  initial_q: [0.0, 0.3927, 0.3927, 0.0, 0.3927, 0.3927, 0.0, 0.3927, 0.3927, 0.0, 0.3927, 0.3927]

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
