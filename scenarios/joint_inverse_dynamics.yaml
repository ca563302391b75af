# A baseline on the paper's scenario: IK to joint references, then Drake's InverseDynamicsController.
# The same arm, path, payload belief and servo gains as RMFC; every key not given keeps
# the paper's value. `rmfc run joint_inverse_dynamics`; `rmfc sweep baselines` compares all of them.
name: joint_inverse_dynamics
controller: !JointInverseDynamics {}
