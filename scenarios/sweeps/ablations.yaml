# Switch single RMFC stages off: the force loop (feedforward: F_mw + F_gw, none: F_mw)
# and the paper's damping rule (unit: zeta = 1). `rmfc sweep scenarios/sweeps/ablations.yaml`.
name: ablations
grid:
  payload.mass: [0.0, 1.0, 3.0, 8.0]
  controller.estimator: [force_convergent, feedforward, none]
  controller.damping: [paper_zeta, unit]
