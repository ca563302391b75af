"""``controller_tick: fused`` for the baselines: a baseline's controller Diagram as one
LeafSystem running its step (docs/algorithm.md, section 23)."""

from __future__ import annotations

from typing import Optional

from pydrake.systems.framework import BasicVector

from rmfc.systems.baselines.operational_space_controller import TaskSpaceController, step_reads
from rmfc.systems.sensors.zero_order_sampler import Sampling
from rmfc.systems.stages.wrist_gravity_model import WristGravityStep


class FusedBaselineTick(TaskSpaceController):
    """A baseline's controller Diagram as one system: the servo sampler's state, the
    baseline's step (``TaskSpaceController``'s: what it holds between ticks as discrete
    state, at its instants) on that sample, and with ``gravity`` the observed wrench.

    .. pydrake_system::

        name: FusedBaselineTick
        input_ports:
        - estimated_state
        - X_WC_desired (as the step reads them)
        - V_WC_desired
        - A_WC_desired
        - force_command
        - wrist_wrench (with gravity)
        output_ports:
        - actuation
        - F_S_observed (with gravity)

    The ports are the controller Diagram's of the same names. ``estimated_state`` is
    sampled every ``servo.period`` from ``servo.offset`` (the Diagram's ``servo_encoders``),
    and the step takes the sample. ``F_S_observed`` = ``wrist_wrench`` - F_gw at the newest
    state (``gravity``, the controller's load), as the Diagram's ``wrench_observed`` adds
    the reading and the negated F_gw; a step that reads ``F_S_observed`` takes that.

    Args:
        plant: the controller's MultibodyPlant.
        step: the baseline's step (``TaskSpaceStep``'s protocol: ``reads``, ``held``).
        servo: the servo sampler's ``Sampling``.
        gravity: F_gw's step (``WristGravityStep``) for ``F_S_observed``, or None.
    """

    #: No F_aw to start from the robot's torques (``StartBumpless``): none is held.
    applied_state = None

    def __init__(self, plant, step, servo: Sampling, gravity: Optional[WristGravityStep] = None):
        if gravity is None and "F_S_observed" in step_reads(step):
            raise ValueError("FusedBaselineTick: the step reads F_S_observed, which needs gravity")
        super().__init__(plant, step)
        self._gravity = gravity
        self._x_servo = self.DeclareDiscreteState(BasicVector(servo.initial_value))
        self.DeclarePeriodicDiscreteUpdateEvent(servo.period, servo.offset, self._sample)
        if gravity is not None:
            self._wrench = self.DeclareVectorInputPort("wrist_wrench", 6)
            self.DeclareVectorOutputPort("F_S_observed", 6, lambda c, o: o.SetFromVector(self._observed(c)),
                                         {self._state.ticket(), self._wrench.ticket()})

    def _declare_input(self, name: str) -> tuple:
        # F_o is computed here, from the wrist wrench and the state, as the Diagram wires it.
        if name == "F_S_observed":
            return self._observed, self.all_input_ports_ticket()
        return super()._declare_input(name)

    def _x(self, context):
        return context.get_discrete_state(self._x_servo).value()

    def _x_ticket(self):
        return self.all_state_ticket()

    def _sample(self, context, discrete_state):
        discrete_state.set_value(self._x_servo, self._state.Eval(context))

    def _observed(self, context):
        # a - b is a + (-b) in IEEE arithmetic: the Diagram's sum of the reading and -F_gw.
        return self._wrench.Eval(context) - self._gravity(self._plant_context, self._state.Eval(context))
