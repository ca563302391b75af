"""``controller_tick: fused``: the RMFC controller as one LeafSystem running ``RmfcTick``
(docs/algorithm.md, section 23)."""

from __future__ import annotations

from typing import Optional

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector, ValueProducer

from rmfc.leaf_system import LeafSystem
from rmfc.systems.robust.load_matched_estimator import LoadMatchedCompareAdd
from rmfc.systems.robust.mass_centre_pid_servo import MassCentrePidStep
from rmfc.systems.stages.fused_tick import RmfcTick
from rmfc.systems.stages.paul_trajectory_source import DeclareDesiredMotionInputPorts
from rmfc.systems.stages.wrist_wrench_feedforward import OpenLoopStep

#: The report inputs, read with ``in_flight`` (the controller's of these names): size.
REPORTS = {"actuation_reported": "n", "state_time": 1, "wrench_time": 1}


class FusedRmfcTick(LeafSystem):
    """The RMFC controller as one system: ``RmfcTick``'s steps, with the servo's sample,
    its F_mw and F_aw (and what the blocks hold between ticks) as discrete state.

    .. pydrake_system::

        name: FusedRmfcTick
        input_ports:
        - estimated_state
        - wrist_wrench
        - X_WC_desired
        - V_WC_desired
        - A_WC_desired
        - actuation_reported (with in_flight)
        - state_time (with in_flight)
        - wrench_time (with in_flight)
        - force_command (with force_task)
        output_ports:
        - actuation
        - F_S_desired
        - F_S_observed
        - F_S_applied
        - load_mass_com (with online)

    The ports are the controller Diagram's of the same names. State groups: the servo's
    sample (the stage Diagram's ``servo_encoders`` state, group 0), F_mw of that sample
    and the path's (group 1; set at initialization, at each servo tick and at each update
    of a servo's state; for a servo that reads a weighed load, ``!Pid`` with ``!Weigh``,
    none: F_mw is a cache of the state, as it changes at the tare's ticks too), and F_aw
    (the ``estimator`` state, ``applied_state``, group 2 but for that servo; with the open
    loop, ``!Feedforward`` and ``!NoEstimator``, none: F_aw is a cache of F_mw and F_gw,
    and ``applied_state`` None);
    then each block's state as the block holds it: the servo's errors and integral z
    (``!Pid``), the last sample compared (``!LoadMatched {skip_stale: true}``), the
    aligner's histories and its aligned wrench, state and torques (``in_flight``), the
    tare's groups (``TareStep.initial``), the online estimator's. A force task's damping
    is a cache entry, as in its block; its groups (a stiff face's k̂ and force integral)
    update in the servo tick, before the tick's F_mw.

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
        self._command = self.DeclareVectorInputPort("force_command", 2) if tick.force_task else None
        servo, compare_add = tick.servo, tick.compare_add
        self._x_servo = self.DeclareDiscreteState(BasicVector(servo.initial_value))
        # A servo that reads a weighed load (!Pid with !Weigh) changes F_mw at each tare
        # tick too: F_mw is then a cache of the state, as the Diagram's servo output is.
        self._weighed_servo = isinstance(tick.servo_law, MassCentrePidStep) and bool(tick.tare) and tick.tare.weigh
        self._F_mw = None if self._weighed_servo else self.DeclareDiscreteState(6)
        self._F_aw = self.applied_state = self._declare_compare_adds(compare_add)
        self.DeclareInitializationDiscreteUpdateEvent(self._initialize)
        self.DeclarePeriodicDiscreteUpdateEvent(servo.period, servo.offset, self._servo_tick)
        self._integral = self._declare_integral(tick.servo_law)
        self._last = (self.DeclareDiscreteState(BasicVector(compare_add.initial_last))
                      if isinstance(compare_add, LoadMatchedCompareAdd) and compare_add.skip_stale else None)
        self._aligned = self._declare_aligner(tick.in_flight, num_actuators)
        self._tare = self._declare_groups(tick.tare, self._tare_tick)
        self._online = self._declare_groups(tick.online, self._estimate_load)
        self._load = self._load_group()
        # The weighed mass feeds a load-matched gain, as the stage Diagram connects it.
        self._weighed_gain = self._tare is not None and tick.tare.weigh and isinstance(compare_add, LoadMatchedCompareAdd)
        # A stiff face's k̂ and force integral: updated in the servo tick, before its F_mw.
        self._task = ({name: self.DeclareDiscreteState(BasicVector(value)) for name, value in tick.force_task.initial.items()}
                      if tick.force_task else {})
        self._damping = self._declare_damping() if tick.force_task else None
        self._observed = self.DeclareVectorOutputPort("F_S_observed", 6, self._calc_observed, self._measured_tickets())
        applied = self._declare_applied()
        self.DeclareVectorOutputPort(
            "actuation", num_actuators, self._calc_actuation,
            {self._x.ticket(), applied} | ({self._damping.ticket()} if self._damping else set()),
        )
        self._declare_desired()
        if self._online:
            self.DeclareVectorOutputPort("load_mass_com", 4, lambda c, o: o.SetFromVector(self._mass_com(c)),
                                         {self.discrete_state_ticket(self._online["phi"])})

    # --- declarations, by what the blocks have --------------------------------------

    def _declare_cached_output(self, name: str, calc, prerequisites: set):
        """A 6-vector output ``name`` from a cache entry of ``calc``; returns the entry."""
        entry = self.DeclareCacheEntry(name, ValueProducer(allocate=lambda: AbstractValue.Make(np.zeros(6)), calc=calc),
                                       prerequisites)
        self.DeclareVectorOutputPort(name, 6, lambda c, o: o.SetFromVector(entry.Eval(c)), {entry.ticket()})
        return entry

    def _state_and_command(self) -> set:
        return {self.all_state_ticket()} | ({self._command.ticket()} if self._command else set())

    def _declare_applied(self):
        """The output F_S_applied: F_aw's state, or for the open loop its cache of F_mw and
        F_gw at the newest state; returns the ticket of either."""
        if self._F_aw is not None:
            self.DeclareStateOutputPort("F_S_applied", self._F_aw)
            return self.discrete_state_ticket(self._F_aw)
        self._applied = self._declare_cached_output("F_S_applied", self._calc_applied,
                                                    {self._x.ticket()} | self._state_and_command())
        return self._applied.ticket()

    def _declare_desired(self):
        """The output F_S_desired: F_mw's state, or its cache for a weighed servo."""
        if self._F_mw is not None:
            self.DeclareStateOutputPort("F_S_desired", self._F_mw)
        else:
            self._desired_cache = self._declare_cached_output("F_S_desired", self._calc_desired,
                                                              self._state_and_command() | {self._V_WC_d.ticket()})

    def _declare_compare_adds(self, compare_add) -> Optional[int]:
        """F_aw's group and the compare-adds of a force loop; None for the open loop
        (``OpenLoopStep``), whose F_aw is no state."""
        if isinstance(compare_add, OpenLoopStep):
            return None
        for offset in compare_add.offsets:
            self.DeclarePeriodicDiscreteUpdateEvent(compare_add.period, offset, self._compare_add)
        return self.DeclareDiscreteState(BasicVector(compare_add.initial))

    def _declare_integral(self, servo_law) -> Optional[tuple]:
        """(errors, z) groups and z's update, for a servo with an integral; else None."""
        if not isinstance(servo_law, MassCentrePidStep):
            return None
        integral = servo_law.integral
        groups = self.DeclareDiscreteState(18), self.DeclareDiscreteState(BasicVector(integral.initial_value))
        self.DeclarePeriodicDiscreteUpdateEvent(integral.period, integral.offset, self._integrate)
        return groups

    def _declare_aligner(self, in_flight, num_actuators: int) -> Optional[tuple]:
        """The report inputs, and the aligner's groups and filing, with ``in_flight``:
        returns the groups of the aligned (wrench, state, torques), else None."""
        if in_flight is None:
            return None
        aligner = in_flight[0]
        self._reports = [self.DeclareVectorInputPort(name, num_actuators if size == "n" else size)
                         for name, size in REPORTS.items()]
        wrenches, statuses, paired = aligner.initial
        self._histories = self.DeclareDiscreteState(BasicVector(wrenches)), self.DeclareDiscreteState(BasicVector(statuses))
        self.DeclarePeriodicDiscreteUpdateEvent(aligner.period, aligner.offset, self._file)
        return tuple(self.DeclareDiscreteState(BasicVector(value)) for value in paired[:3])

    def _declare_groups(self, step, update) -> Optional[dict]:
        """A block's groups (name -> group, of ``step.initial``) and its periodic update,
        for a step with ``initial``, ``period`` and ``offset``; None without the step."""
        if step is None:
            return None
        groups = {name: self.DeclareDiscreteState(BasicVector(value)) for name, value in step.initial.items()}
        self.DeclarePeriodicDiscreteUpdateEvent(step.period, step.offset, update)
        return groups

    def _declare_damping(self):
        """The force task's damping, a cache of the servo's sample and the command, as the
        task's own: the command and the path change at the source's ticks, before the
        servo's."""
        sampled = {self.discrete_state_ticket(self._x_servo), self._command.ticket(), self._V_WC_d.ticket(),
                   *(self.discrete_state_ticket(group) for group in self._task.values())}
        return self.DeclareCacheEntry("damping", ValueProducer(
            allocate=lambda: AbstractValue.Make(np.zeros(6)),
            calc=lambda c, value: value.set_value(self.tick.task_damping(
                c.get_discrete_state(self._x_servo).value(), self._command.Eval(c), self._V_WC_d.Eval(c),
                self._held(c, self._task))),
        ), sampled)

    def _measured_tickets(self) -> set:
        """What F_o reads: the newest sample, or the aligned one; the tare's groups and an
        estimated load."""
        if self._aligned is None:
            tickets = {self._x.ticket(), self._F_meas.ticket()}
        else:
            tickets = {self.discrete_state_ticket(group) for group in self._aligned[:2]}  # F, x
        groups = [*(self._tare or {}).values(), *([self._online["phi"]] if self._online else [])]
        return tickets | {self.discrete_state_ticket(group) for group in groups}

    def _load_group(self):
        """The group that holds a weighed load [m_e; p_SM_S], or None (the model's, or
        the online estimate's, which ``_mass_com`` derives)."""
        return self._tare["load"] if self._tare is not None and self.tick.tare.weigh else None

    # --- what the steps read ------------------------------------------------------------

    def _held(self, context, groups: dict) -> dict:
        return {name: context.get_discrete_state(group).value() for name, group in groups.items()}

    def _weighed_mass(self, context):
        """m_e (kg) of a weighed load, as the servo takes it; None without one."""
        return max(self._mass_com(context)[0], 1e-3) if self._weighed_servo else None

    def _servo_state(self, context) -> tuple:
        """What the servo's step takes beyond the errors: z (and a weighed m_e)."""
        if self._integral is None:
            return ()
        z = context.get_discrete_state(self._integral[1]).value()
        return (z, self._weighed_mass(context)) if self._weighed_servo else (z,)

    def _F_mw_of(self, context):
        return (self._desired_cache.Eval(context) if self._F_mw is None
                else context.get_discrete_state(self._F_mw).value())

    def _reading(self, context) -> tuple:
        """(x, raw reading, reported torques) of the sample F_o reads: the newest, or the
        aligned one with ``in_flight``."""
        if self._aligned is None:
            return self._x.Eval(context), self._F_meas.Eval(context), None
        F_raw, x, tau = (context.get_discrete_state(group).value() for group in self._aligned)
        return x, F_raw, tau

    def _measured(self, context) -> tuple:
        """``_reading``, the reading tared when there is a tare."""
        x, F, tau = self._reading(context)
        return x, F if self._tare is None else F - context.get_discrete_state(self._tare["offset"]).value(), tau

    def _mass_com(self, context):
        """[m_e; p_SM_S] of a weighed or estimated load, or None for the model's."""
        if self._online:
            return self.tick.online.mass_com(context.get_discrete_state(self._online["phi"]).value())
        return None if self._load is None else context.get_discrete_state(self._load).value()

    # --- the updates, each reading the state before the instant ----------------------

    def _desired(self, context, errors, servo_state: tuple, x_servo, task_held=None):
        command = self._command.Eval(context) if self._command else None
        held = self._held(context, self._task) if task_held is None else task_held
        return self.tick.desired(errors, servo_state, x_servo, command, held, self._V_WC_d.Eval(context))

    def _set_desired(self, context, discrete_state, x_servo, task_held=None):
        errors = self.tick.errors(x_servo, self._X_WC_d.Eval(context), self._V_WC_d.Eval(context),
                                  self._A_WC_d.Eval(context))
        if self._integral is not None:  # kept for z's update, which changes F_mw too
            discrete_state.set_value(self._integral[0], np.concatenate(errors))
        if self._F_mw is not None:
            discrete_state.set_value(self._F_mw, self._desired(context, errors, self._servo_state(context), x_servo,
                                                               task_held))

    def _initialize(self, context, discrete_state):
        self._set_desired(context, discrete_state, context.get_discrete_state(self._x_servo).value())

    def _servo_tick(self, context, discrete_state):
        x = self._x.Eval(context)
        discrete_state.set_value(self._x_servo, x)
        self._set_desired(context, discrete_state, x, self._task_tick(context, discrete_state))

    def _task_tick(self, context, discrete_state) -> dict:
        """The force task's groups after the tick, of the sample before it, as its block's
        update at the servo's instants; written, and returned for the tick's F_mw."""
        if not self._task:
            return {}
        held = self.tick.task_update(self._held(context, self._task), context.get_discrete_state(self._x_servo).value(),
                                     self._command.Eval(context), self._observed.Eval(context))
        for name, value in held.items():
            discrete_state.set_value(self._task[name], value)
        return held

    def _integrate(self, context, discrete_state):
        errors_group, z_group = self._integral
        errors = np.split(context.get_discrete_state(errors_group).value(), 3)
        z = self.tick.servo_law.integrate(context.get_discrete_state(z_group).value(), errors[0],
                                          self._weighed_mass(context))
        discrete_state.set_value(z_group, z)
        if self._F_mw is not None:
            x_servo = context.get_discrete_state(self._x_servo).value()
            discrete_state.set_value(self._F_mw, self._desired(context, errors, (z,), x_servo))

    def _calc_desired(self, context, value):
        errors = np.split(context.get_discrete_state(self._integral[0]).value(), 3)
        x_servo = context.get_discrete_state(self._x_servo).value()
        value.set_value(self._desired(context, errors, self._servo_state(context), x_servo))

    def _file(self, context, discrete_state):
        tau, state_time, wrench_time = (port.Eval(context) for port in self._reports)
        histories = (context.get_discrete_state(group).value() for group in self._histories)
        *filed, paired = self.tick.in_flight[0](*histories, wrench_time[0], self._F_meas.Eval(context), state_time[0],
                                                self._x.Eval(context), tau, context.get_time())
        # The aligned wrench, state and torques; loop_age, the last, is no output here.
        for group, value in zip(self._histories + self._aligned, (*filed, *paired[:3])):
            discrete_state.set_value(group, value)

    def _tare_tick(self, context, discrete_state):
        if self.tick.tare.tared(context.get_discrete_state(self._tare["ticks"]).value()):
            return  # tared: offset and mass are held from now on
        # The tare reads the raw reading F_o would (aligned with in_flight) at the newest state.
        updated = self.tick.tare_tick(self._held(context, self._tare), self._reading(context)[1], self._x.Eval(context))
        for name, value in updated.items():
            discrete_state.set_value(self._tare[name], value)

    def _estimate_load(self, context, discrete_state):
        updated = self.tick.estimate_load(self._held(context, self._online), self._x.Eval(context),
                                          self._F_meas.Eval(context))
        for name, value in updated.items():
            discrete_state.set_value(self._online[name], value)

    def _compare_add(self, context, discrete_state):
        x, F_meas, tau = self._measured(context)
        if self._last is not None:
            if self.tick.compare_add.stale(F_meas, context.get_discrete_state(self._last).value()):
                return  # the sensor's held sample: nothing new to compare
            discrete_state.set_value(self._last, F_meas)
        F_aw, F_mw = context.get_discrete_state(self._F_aw).value(), self._F_mw_of(context)
        m_e = self._mass_com(context)[0] if self._weighed_gain else None
        discrete_state.set_value(self._F_aw, self.tick.next_applied(F_aw, F_mw, self._observed.Eval(context), x, tau, m_e))

    # --- the outputs -----------------------------------------------------------------

    def _calc_actuation(self, context, output):
        F_aw = self._applied.Eval(context) if self._F_aw is None else context.get_discrete_state(self._F_aw).value()
        output.SetFromVector(self.tick.actuation(self._x.Eval(context),
                                                 F_aw if self._damping is None else F_aw + self._damping.Eval(context)))

    def _calc_applied(self, context, value):
        x, _, _ = self._reading(context)
        F_mw = self._F_mw_of(context)
        value.set_value(self.tick.compare_add.applied(F_mw, self.tick.gravity(x, self._mass_com(context))))

    def _calc_observed(self, context, output):
        x, F_meas, _ = self._measured(context)
        output.SetFromVector(self.tick.observed(x, F_meas, self._mass_com(context)))
