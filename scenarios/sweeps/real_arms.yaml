# RMFC and OSC on an arm from example-robot-data, with no load and a 1 kg and a 3 kg cube.
#   rmfc sweep real_arms                  # the Panda (7 joints)
#   rmfc sweep real_arms --base ur5 --out out/real_arms_ur5
name: real_arms
base: panda
grid:
  payload.mass: [0.0, 1.0, 3.0]
variants:
  - {controller.kind: rmfc}
  # OSC: the base's RMFC blocks (the Panda's delay-tolerant estimator and null-space
  # term) back to their defaults first, which OSC has no slot for.
  - {controller.estimator: "!ForceConvergent {}", controller.null_space: "!NoNullSpace {}", controller.kind: osc}
run_name: "{s.name}_{s.controller.kind}_{s.payload.mass:g}kg"
