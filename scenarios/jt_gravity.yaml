# A baseline on the paper's scenario: J^T PD with the model's gravity
# (FZI cartesian_controllers / Franka style).
# The same arm, path, payload belief and servo gains as RMFC; every key not given keeps
# the paper's value. `rmfc run jt_gravity`; `rmfc sweep baselines` compares all of them.
name: jt_gravity
controller: !JtGravity {}
