"""The RMFC controller in one tick: its blocks' steps and the servo sampler's, in the
stage Diagram's order and at its instants, on one plant context
(``controller_tick: fused``; docs/algorithm.md, section 23). ``fused_system`` wraps it
in one LeafSystem."""

from __future__ import annotations

from typing import Optional

from pydrake.math import RigidTransform

from rmfc.systems.sensors.zero_order_sampler import Sampling
from rmfc.systems.stages.force_convergent_estimator import ForceCompareAdd
from rmfc.systems.stages.jacobian_transpose_map import JacobianTransposeStep
from rmfc.systems.stages.mass_centre_error import MassCentreErrorStep
from rmfc.systems.stages.wrist_gravity_model import WristGravityStep


class RmfcTick:
    """The steps of the servo sampler and of the controller's blocks, run as the stage
    Diagram runs them, with one plant context (a scratch cache: the state lives with the
    caller).

    The instants, as in the Diagram: at each servo tick, every ``servo.period`` at
    ``servo.offset``, the state is sampled and ``errors`` and ``desired`` give F_mw
    (stages 1 and 2); a servo with state (``!Pid``'s integral z) updates it at its own
    instants, and F_mw with it; at each of ``compare_add.offsets`` into each servo period,
    ``F_aw <- next_applied(F_aw, F_mw, observed(...), ...)`` (stages 3 and 4); ``actuation``
    (stage 5, plus the null-space term when there is one) whenever the plant asks.
    Stages 1 and 2 run once a servo tick: their inputs, the servo's sample and the path's
    (sampled at the servo ticks), are held until the next, so the Diagram's cache of them
    recomputes only then too. With ``in_flight`` (the delay-tolerant loop's aligner and
    applied-wrench model), F_o and the compare-add read the aligned sample of the
    aligner's instants instead of the newest. ``tare`` and ``online`` tick at their own
    instants; the tared reading is what F_o reads, and a weighed or estimated load is
    the one the gravity model (and a load-matched gain) takes. A force task hands the
    face's normal of F_mw over to its command, and damps F_aw on its way to J^T. Units
    and frames are the blocks'.

    Args:
        plant: the controller's MultibodyPlant model (kinematics only).
        servo: the servo sampler's ``Sampling`` (period, offset, its held value at first).
        error, servo_law, gravity, compare_add, jacobian_transpose: the stages' steps;
            ``servo_law`` with an ``integral`` (``MassCentrePidStep``) takes its state;
            ``compare_add`` an ``OpenLoopStep`` for the open loop (F_aw of F_mw and F_gw).
        in_flight: (``AlignSamples``, ``AppliedWrenchStep``) for a compare-add against the
            wrench in flight (``InFlightCompareAdd``), else None.
        null_space: the null-space term's step (``NullSpaceStep``), or None.
        tare: the sensor tare's step (``TareStep``), or None.
        online: the online payload estimator's step (``OnlinePayloadStep``), or None.
        force_task: the force task's step (``HybridForceStep``), or None.
    """

    def __init__(self, plant, servo: Sampling, error: MassCentreErrorStep, servo_law,
                 gravity: WristGravityStep, compare_add: ForceCompareAdd, jacobian_transpose: JacobianTransposeStep,
                 in_flight: Optional[tuple] = None, null_space=None, tare=None, online=None, force_task=None):
        self.servo, self.servo_law, self.compare_add, self.in_flight = servo, servo_law, compare_add, in_flight
        self.tare, self.online, self.force_task = tare, online, force_task
        self._error, self._gravity, self._jt, self._null_space = error, gravity, jacobian_transpose, null_space
        self._plant, self._n = plant, plant.num_positions()
        self._plant_context = plant.CreateDefaultContext()  # scratch cache only, for every step
        self._held_q = self._held_v = None  # the bytes of the q and v it holds, when known

    def _at(self, x, velocities: bool = False):
        """The scratch context at the q of the state (array) ``x`` = [q; v], and its v with
        ``velocities``: each set only if it holds other values (bit for bit), since setting
        them again throws away the kinematics Drake cached of them, and a tick's steps
        often read one q (F_gw and the wrench in flight the aligned one)."""
        n = self._n
        q = x[:n].tobytes()
        if q != self._held_q:
            self._plant.SetPositions(self._plant_context, x[:n])
            self._held_q = q
        v = x[n:].tobytes() if velocities else self._held_v
        if v != self._held_v:
            self._plant.SetVelocities(self._plant_context, x[n:])
            self._held_v = v
        return self._plant_context

    def _handed(self):
        """The scratch context for a step that sets its state itself: then what it holds
        is unknown."""
        self._held_q = self._held_v = None
        return self._plant_context

    def errors(self, x_servo, X_WC_d: RigidTransform, V_WC_d, A_WC_d) -> tuple:
        """(X_me, Xdot_me, Xddot_md) of the servo's sampled state and the path's sample."""
        return self._error.at_context(self._at(x_servo, velocities=True), X_WC_d, V_WC_d, A_WC_d)

    def desired(self, errors, servo_state: tuple, x_servo, force_command, task_held=None, V_WC_d=None):
        """F_mw: the servo's wrench at S for the errors (and its state ``servo_state``),
        with a force task the face's normal handed over to ``force_command`` at the
        servo's sampled state ``x_servo`` (and the groups the task holds, ``task_held``;
        the path's velocity ``V_WC_d``, for its friction feedforward)."""
        F = self.servo_law(*errors, *servo_state)
        if self.force_task is None:
            return F
        return self.force_task.desired(self._handed(), F, x_servo, force_command, task_held, V_WC_d)

    def task_damping(self, x_servo, force_command, V_WC_d, task_held=None):
        """The force task's damping, added to F_aw on its way to J^T."""
        return self.force_task.damping(self._handed(), x_servo, force_command, V_WC_d, task_held)

    def task_update(self, task_held: dict, x_servo, force_command, F_o) -> dict:
        """The force task's groups after a servo tick (``HybridForceStep.update``)."""
        return self.force_task.update(self._handed(), task_held, x_servo, force_command, F_o)

    def gravity(self, x, mass_com=None):
        """F_gw at the state ``x``, for the load ``mass_com`` = [m_e; p_SM_S] when one is
        weighed or estimated."""
        return self._gravity.at_context(self._at(x), mass_com)

    def observed(self, x, F_S_measured, mass_com=None):
        """F_o: the reading less F_gw at the state ``x`` of the reading."""
        return self.compare_add.observed(F_S_measured, self.gravity(x, mass_com))

    def next_applied(self, F_aw, F_mw, F_o, x, tau, m_e=None):
        """The compare-add's next F_aw; with ``in_flight``, against the wrench in flight of
        the aligned state ``x`` and reported torques ``tau``; with ``m_e`` (kg), for that
        weighed mass (``LoadMatchedCompareAdd``)."""
        if self.in_flight is not None:
            return self.compare_add(F_aw, F_mw, F_o, *self.in_flight[1].at_context(self._at(x), tau))
        return self.compare_add(F_aw, F_mw, F_o) if m_e is None else self.compare_add(F_aw, F_mw, F_o, m_e)

    def tare_tick(self, held: dict, raw, x) -> dict:
        """The tare's groups after a tick (``TareStep``), of the raw reading at ``x``."""
        return self.tare(self._handed(), held, raw, x)

    def estimate_load(self, held: dict, x, F_S_measured) -> dict:
        """The online estimator's groups a tick changes (``OnlinePayloadStep``)."""
        return self.online(self._handed(), held, x, F_S_measured)

    def actuation(self, x, F_aw):
        """The joint torques, J_S(q)^T F_aw in actuator order (F_aw with a force task's
        damping), plus the null-space term."""
        tau = self._jt.at_context(self._at(x), F_aw)
        return tau if self._null_space is None else tau + self._null_space(self._handed(), x)
