# RMFC against the controllers our users would otherwise reach for, on the paper's
# scenario at every load: `rmfc sweep scenarios/sweeps/baselines.yaml` (writes out/baselines/).
name: baselines
grid:
  payload.mass: [0.0, 1.0, 3.0, 8.0]
variants:
  - {controller.kind: rmfc, controller.N: 1}
  - {controller.kind: rmfc, controller.N: 2}
  - {controller.kind: osc}                      # Khatib OSC, full model (robosuite's OSC)
  - {controller.kind: jt_gravity}               # J^T PD + model gravity (FZI / Franka style)
  - {controller.kind: joint_inverse_dynamics}   # IK + Drake's InverseDynamicsController
