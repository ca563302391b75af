# The paper's grid: loads {none, 1, 3, 8 kg} x N {1, 2} on the base scenario (default: the
# built-in paper scenario). `rmfc paper` runs it and writes the paper's figures and table;
# `rmfc paper --scenario FILE` runs it on another base.
name: paper
grid:
  payload.mass: [0.0, 1.0, 3.0, 8.0]
  controller.N: [1, 2]
# Each run's name, formatted from its scenario s before the name is set.
run_name: "{s.name}_{s.payload.mass:g}kg_N{s.controller.N}"
