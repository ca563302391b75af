# Switch single RMFC stages off: the force loop (!Feedforward: F_mw + F_gw, !NoEstimator:
# F_mw) and the paper's damping rule (!UnitDamping: zeta = 1).
# `rmfc sweep scenarios/sweeps/ablations.yaml`.
name: ablations
grid:
  payload.mass: [0.0, 1.0, 3.0, 8.0]
  controller.estimator: [!ForceConvergent {}, !Feedforward {}, !NoEstimator {}]
  controller.servo.damping: [!PaperZeta {}, !UnitDamping {}]
