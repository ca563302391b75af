# A baseline on the paper's scenario: Khatib's operational-space controller on the full model (robosuite's OSC).
# The same arm, path, payload belief and servo gains as RMFC; every key not given keeps
# the paper's value. `rmfc run osc`; `rmfc sweep baselines` compares all of them.
name: osc
controller: !Osc {}
