# The paper's scenario with the 8 kg steel cube, the heaviest load of its grid: the
# case `rmfc robot` / `rmfc control` are measured on against `rmfc run` (docs/lcm.md).
# Every key not given keeps the paper's value.
name: paper_8kg
payload:
  mass: 8.0
