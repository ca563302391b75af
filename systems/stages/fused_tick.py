"""The paper's controller in one tick: the five stages' steps and the servo sampler's,
in the stage Diagram's order and at its instants, on one plant context
(``controller_tick: fused``; docs/algorithm.md, section 23)."""

from __future__ import annotations

from pydrake.math import RigidTransform
from pydrake.systems.framework import BasicVector

from rmfc.leaf_system import LeafSystem
from rmfc.systems.sensors.zero_order_sampler import Sampling
from rmfc.systems.stages.force_convergent_estimator import ForceCompareAdd
from rmfc.systems.stages.jacobian_transpose_map import JacobianTransposeStep
from rmfc.systems.stages.mass_centre_error import MassCentreErrorStep
from rmfc.systems.stages.mass_centre_servo import MassCentreServoStep
from rmfc.systems.stages.paul_trajectory_source import DeclareDesiredMotionInputPorts
from rmfc.systems.stages.wrist_gravity_model import WristGravityStep


class RmfcTick:
    """The steps of the servo sampler and of the five stages, run as the stage Diagram
    runs them, with one plant context (a scratch cache: the state lives with the caller).

    The instants, as in the Diagram: at each servo tick, every ``servo.period`` at
    ``servo.offset``, the state is sampled and ``desired`` gives F_mw (stages 1 and 2);
    at each of ``compare_add.offsets`` into each servo period,
    ``F_aw <- compare_add(F_aw, F_mw, observed(...))`` (stages 3 and 4); ``actuation``
    (stage 5) whenever the plant asks. Stages 1 and 2 run once a servo tick: their
    inputs, the servo's sample and the path's (sampled at the servo ticks), are held
    until the next, so the Diagram's cache of them recomputes only then too. Units and
    frames are the stages'.

    Args:
        plant: the controller's MultibodyPlant model (kinematics only).
        servo: the servo sampler's ``Sampling`` (period, offset, its held value at first).
        error, servo_law, gravity, compare_add, jacobian_transpose: the stages' steps.
    """

    def __init__(self, plant, servo: Sampling, error: MassCentreErrorStep, servo_law: MassCentreServoStep,
                 gravity: WristGravityStep, compare_add: ForceCompareAdd, jacobian_transpose: JacobianTransposeStep):
        self.servo, self.compare_add = servo, compare_add
        self._error, self._servo_law, self._gravity, self._jt = error, servo_law, gravity, jacobian_transpose
        self._plant_context = plant.CreateDefaultContext()  # scratch cache only, for every step

    def desired(self, x_servo, X_WC_d: RigidTransform, V_WC_d, A_WC_d):
        """F_mw: the servo's wrench at S for its sampled state and the path's sample."""
        return self._servo_law(*self._error(self._plant_context, x_servo, X_WC_d, V_WC_d, A_WC_d))

    def observed(self, x, F_S_measured):
        """F_o: the reading less F_gw at the newest state."""
        return self.compare_add.observed(F_S_measured, self._gravity(self._plant_context, x))

    def actuation(self, x, F_aw):
        """The joint torques, J_S(q)^T F_aw in actuator order."""
        return self._jt(self._plant_context, x, F_aw)


class FusedRmfcTick(LeafSystem):
    """The paper's controller as one system: ``RmfcTick``'s steps, with the servo's
    sample, its F_mw and F_aw as discrete state.

    .. pydrake_system::

        name: FusedRmfcTick
        input_ports:
        - estimated_state
        - wrist_wrench
        - X_WC_desired
        - V_WC_desired
        - A_WC_desired
        output_ports:
        - actuation
        - F_S_desired
        - F_S_observed
        - F_S_applied

    The ports are the controller Diagram's of the same names. State groups: the servo's
    sample (the stage Diagram's ``servo_encoders`` state, group 0), F_mw of that sample
    and the path's (group 1; set at initialization and at each servo tick), and F_aw
    (the ``estimator`` state, group 2, ``applied_state``).

    Args:
        tick: the ``RmfcTick`` to run.
        num_states: 2n, the size of ``estimated_state``.
        num_actuators: the size of ``actuation``.
    """

    def __init__(self, tick: RmfcTick, num_states: int, num_actuators: int):
        super().__init__()
        self.tick = tick
        self._x = self.DeclareVectorInputPort("estimated_state", num_states)
        self._F_meas = self.DeclareVectorInputPort("wrist_wrench", 6)
        self._X_WC_d, self._V_WC_d, self._A_WC_d = DeclareDesiredMotionInputPorts(self)
        servo, compare_add = tick.servo, tick.compare_add
        self._x_servo = self.DeclareDiscreteState(BasicVector(servo.initial_value))
        self._F_mw = self.DeclareDiscreteState(6)
        self._F_aw = self.applied_state = self.DeclareDiscreteState(BasicVector(compare_add.initial))
        self.DeclareInitializationDiscreteUpdateEvent(self._initialize)
        self.DeclarePeriodicDiscreteUpdateEvent(servo.period, servo.offset, self._servo_tick)
        for offset in compare_add.offsets:
            self.DeclarePeriodicDiscreteUpdateEvent(compare_add.period, offset, self._compare_add)
        self.DeclareVectorOutputPort(
            "actuation", num_actuators, self._calc_actuation,
            {self._x.ticket(), self.discrete_state_ticket(self._F_aw)},
        )
        self.DeclareStateOutputPort("F_S_desired", self._F_mw)
        self._observed = self.DeclareVectorOutputPort(
            "F_S_observed", 6, self._calc_observed, {self._x.ticket(), self._F_meas.ticket()},
        )
        self.DeclareStateOutputPort("F_S_applied", self._F_aw)

    def _desired(self, context, x_servo):
        return self.tick.desired(x_servo, self._X_WC_d.Eval(context), self._V_WC_d.Eval(context),
                                 self._A_WC_d.Eval(context))

    def _initialize(self, context, discrete_state):
        discrete_state.set_value(self._F_mw, self._desired(context, context.get_discrete_state(self._x_servo).value()))

    def _servo_tick(self, context, discrete_state):
        x = self._x.Eval(context)
        discrete_state.set_value(self._x_servo, x)
        discrete_state.set_value(self._F_mw, self._desired(context, x))

    def _compare_add(self, context, discrete_state):
        F_aw, F_mw = (context.get_discrete_state(group).value() for group in (self._F_aw, self._F_mw))
        discrete_state.set_value(self._F_aw, self.tick.compare_add(F_aw, F_mw, self._observed.Eval(context)))

    def _calc_actuation(self, context, output):
        output.SetFromVector(self.tick.actuation(self._x.Eval(context), context.get_discrete_state(self._F_aw).value()))

    def _calc_observed(self, context, output):
        output.SetFromVector(self.tick.observed(self._x.Eval(context), self._F_meas.Eval(context)))
