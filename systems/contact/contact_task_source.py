"""The force task's source: the phases of a contact task, the approach guarded by the
sensed normal force (docs/contact.md)."""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector

from rmfc.contact_task import ContactPlan, pressed_force
from rmfc.leaf_system import LeafSystem

#: t_c before the contact is found.
NOT_YET = -1.0


def ContactFound(source, context):
    """(t_c, p_c) of the contact ``source`` found in its ``context``, or None."""
    contact = context.get_discrete_state(source.contact_state_index).value()
    return None if contact[0] == NOT_YET else (float(contact[0]), contact[1:].copy())


class ContactTaskSource(LeafSystem):
    """Desired motion of the control point C and the commanded normal force, by phase.

    .. pydrake_system::

        name: ContactTaskSource
        input_ports:
        - estimated_state
        - F_S_observed
        output_ports:
        - X_WC_desired
        - V_WC_desired
        - A_WC_desired
        - force_command
        - phase

    At each servo tick ``k * period`` the source reads the net wrench the force loop
    observes, ``F_S_observed`` (the paper's F_o = reading - F_gw, [moment; force] in S),
    and the state. During the approach, the normal force the face exerts, ``-n.(R_WS
    f_o)``, passing ``threshold`` once the approach cruises (after its speed-up,
    ``blend``) is the contact: its instant t_c and C's position p_c
    then (from the state) fix every later phase (``rmfc.contact_task.ContactPlan.at``).
    The outputs are held from tick to tick, as the Paul path's are: ``X_WC_desired``
    (RigidTransform), ``V_WC_desired`` and ``A_WC_desired`` ([angular; linear] in W),
    ``force_command`` [s; f_d] (the selection and the normal force, N, that
    ``HybridForceTask`` reads) and ``phase`` (the index into
    ``rmfc.contact_task.PHASES``).

    Args:
        plan: the task's phases (``ContactPlan``).
        plant: the controller's MultibodyPlant model (kinematics only).
        sensor_frame: S.
        control_point: C.
        period: the servo period (s).

    State: the contact [t_c; p_c] (4; t_c = -1 before it), and the held outputs. The plan
    is evaluated ``CHUNK`` ticks at a time (numpy over the ticks) and kept in a cache of
    the latest chunk, a pure function of the tick and the contact found.
    """

    CHUNK = 500  # ticks evaluated together

    def __init__(self, plan: ContactPlan, plant, sensor_frame, control_point, period: float):
        super().__init__()
        self._plan = plan
        self._period = period
        self._chunk = (None, None, None)  # (first tick, (t_c, *p_c), the plan over CHUNK ticks): a cache
        self._plant = plant
        self._plant_context = plant.CreateDefaultContext()  # scratch cache only
        self._S, self._C = sensor_frame, control_point
        self._threshold = plan.config.threshold
        # The guard is armed once the approach cruises: the start's transient in F_o
        # (the compare-add learning the arm) does not trip it.
        self._armed_at = plan.config.blend
        self._state_in = self.DeclareVectorInputPort("estimated_state", plant.num_multibody_states())
        self._observed = self.DeclareVectorInputPort("F_S_observed", 6)
        X, V, A, command, phase = self._held(0.0, NOT_YET, np.zeros(3))
        self._contact = self.DeclareDiscreteState(BasicVector([NOT_YET, 0.0, 0.0, 0.0]))
        self.contact_state_index = self._contact
        self._X = self.DeclareAbstractState(AbstractValue.Make(X))
        self._V = self.DeclareDiscreteState(BasicVector(V))
        self._A = self.DeclareDiscreteState(BasicVector(A))
        self._command = self.DeclareDiscreteState(BasicVector(command))
        self._phase = self.DeclareDiscreteState(BasicVector([phase]))
        self.DeclarePeriodicUnrestrictedUpdateEvent(period, 0.0, self._sample)
        self.DeclareForcedUnrestrictedUpdateEvent(self._sample)  # one tick, on request (tests)
        for name, index in (("X_WC_desired", self._X), ("V_WC_desired", self._V), ("A_WC_desired", self._A),
                            ("force_command", self._command), ("phase", self._phase)):
            self.DeclareStateOutputPort(name, index)

    def _held(self, t: float, t_c: float, p_c) -> tuple:
        """(X_WC, V, A, [s; f_d], phase) of the plan at the tick of ``t``."""
        k, contact = round(t / self._period), (t_c, *p_c)
        first, chunk_contact, plan = self._chunk
        if chunk_contact != contact or first is None or not first <= k < first + self.CHUNK:
            first = k
            times = self._period * np.arange(k, k + self.CHUNK)
            plan = self._plan.at(times, None if t_c == NOT_YET else t_c, p_c)
            self._chunk = (first, contact, plan)
        samples, selection, force, phase = plan
        j = k - first
        return samples.pose(j), samples.V[j], samples.A[j], np.array([selection[j], force[j]]), float(phase[j])

    def _touching(self, context) -> tuple:
        """(whether the face pushes back past the threshold, C's position in W)."""
        self._plant.SetPositionsAndVelocities(self._plant_context, self._state_in.Eval(context))
        R_WS = self._S.CalcPoseInWorld(self._plant_context).rotation().matrix()
        normal_force = pressed_force(self._plan.n, R_WS, self._observed.Eval(context))
        return normal_force > self._threshold, self._C.CalcPoseInWorld(self._plant_context).translation()

    def _sample(self, context, state):
        t = context.get_time()
        contact = context.get_discrete_state(self._contact).value()
        t_c, p_c = contact[0], contact[1:]
        if t_c == NOT_YET and t >= self._armed_at:
            touching, p_WC = self._touching(context)
            if touching:
                t_c, p_c = t, p_WC
                state.get_mutable_discrete_state(self._contact).SetFromVector(np.concatenate([[t], p_WC]))
        X, V, A, command, phase = self._held(t, t_c, p_c)
        state.get_mutable_abstract_state(self._X).set_value(X)
        state.get_mutable_discrete_state(self._V).SetFromVector(V)
        state.get_mutable_discrete_state(self._A).SetFromVector(A)
        state.get_mutable_discrete_state(self._command).SetFromVector(command)
        state.get_mutable_discrete_state(self._phase).SetAtIndex(0, phase)
