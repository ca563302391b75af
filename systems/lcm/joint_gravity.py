"""The joint torques that hold an arm against gravity: what Franka's FCI adds to a command."""

from rmfc.leaf_system import LeafSystem


def gravity_torque(plant, context, B_T, q):
    """``B^T (-tau_g(q))`` (n actuators; N m, N): the actuator torques that hold ``plant``
    and whatever it carries still at q (``context`` a scratch context of it, B_T its
    actuation matrix transposed)."""
    plant.SetPositions(context, q)
    return B_T @ -plant.CalcGravityGeneralizedForces(context)


class JointGravity(LeafSystem):
    """``gravity_torque = B^T (-tau_g(q))``: the actuator torques that hold the arm, and
    whatever the plant carries, still at q.

    .. pydrake_system::

        name: JointGravity
        input_ports:
        - estimated_state
        output_ports:
        - gravity_torque

    Franka's FCI adds this to the torques it is sent, and reports the torques it applied
    without it (``joint_torque_desired``, its tau_J_d). Over Drake's Franka protocol the
    controller therefore subtracts its model's gravity from its command and adds it back
    to what the robot reports; the stand-in robot adds its own (docs/lcm.md).
    ``estimated_state`` is [q; v] (2n); ``gravity_torque`` (n actuators; N m, N).

    Args:
        plant: a MultibodyPlant (the controller's model, or the robot's plant).
    """

    def __init__(self, plant):
        super().__init__()
        self._plant = plant
        self._plant_context = plant.CreateDefaultContext()  # scratch cache only
        self._B_T = plant.MakeActuationMatrix().T
        self._state = self.DeclareVectorInputPort("estimated_state", plant.num_multibody_states())
        self.DeclareVectorOutputPort("gravity_torque", plant.num_actuators(), self._calc,
                                     {self.all_input_ports_ticket()})

    def _calc(self, context, output):
        q = self._state.Eval(context)[: self._plant.num_positions()]
        output.SetFromVector(gravity_torque(self._plant, self._plant_context, self._B_T, q))
