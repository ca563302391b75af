# Redundancy: the null-space block off and on (both projectors), with and without a load.
#   rmfc sweep scenarios/sweeps/redundancy.yaml                      # the 7-joint iiwa-like arm
#   rmfc sweep scenarios/sweeps/redundancy.yaml --base scenarios/chain24.yaml --out out/redundancy_chain24
name: redundancy
base: iiwa_like          # a shipped scenario, by name (or a path relative to this file)
grid:
  payload.mass: [0.0, 3.0]
  controller.null_space: [!NoNullSpace {}, !SimpleNullSpace {}, !DynamicNullSpace {}]
