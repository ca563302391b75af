# Every N up to servo_period / sensor_period: with a 5 ms servo period N runs 1..5.
# `rmfc sweep scenarios/sweeps/sweep_N.yaml` plots error vs N (error_vs_N.png).
name: sweep_N
grid:
  payload.mass: [1.0, 3.0, 8.0]
  controller.N: [1, 2, 3, 4, 5]
variants:
  - {controller.servo_period: 0.005}
