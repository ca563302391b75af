"""The hybrid motion/force block: the face's normal under force control, the rest under
the servo (docs/algorithm.md, section 22)."""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.multibody.tree import JacobianWrtVariable
from pydrake.systems.framework import BasicVector, ValueProducer

from rmfc.contact_task import pressed_force
from rmfc.leaf_system import LeafSystem
from rmfc.systems.contact.force_integral import NoForceIntegral
from rmfc.systems.contact.friction_feedforward import NoFrictionFeedforward
from rmfc.systems.contact.normal_damping import FixedNormalDamping
from rmfc.systems.contact.stiffness_estimate import AssumedStiffness


class HybridForceStep:
    """The force task's arithmetic, framework apart: ``F_S_desired`` and the damping that
    ``F_S_damped`` adds to F_aw, of the servo's sampled state ``x`` = [q; v], the
    command [s; f_d] and the groups the task holds (``held``), with the plant's kinematics
    on a context it is handed; ``update`` gives the groups after a servo tick
    (``HybridForceTask`` gives the formulas, the arguments and units).

    The stiff face's blocks (docs/contact.md, "Stiff faces"): ``estimate`` k̂ (a
    ``stiffness_estimate`` step), ``normal_damping_law`` tau_n of k̂ (``normal_damping``'s),
    ``integral`` the force integral z (``force_integral``'s), ``friction`` the friction
    feedforward along the desired slide (``friction_feedforward``'s). ``initial`` is their
    groups' first values (none: the task holds nothing), updated every ``period`` at ``offset``.
    """

    def __init__(self, plant, sensor_frame, control_point, n_W, normal_damping: float, damping_time: float,
                 estimate=None, normal_damping_law=None, integral=None, period: float = 1.0, offset: float = 0.0,
                 friction=None):
        self._plant = plant
        self._S, self._C, self._W = sensor_frame, control_point, plant.world_frame()
        self._p_SC = control_point.GetFixedPoseInBodyFrame().translation()
        self._n_W = np.asarray(n_W, float) / np.linalg.norm(n_W)
        self._b, self._tau = normal_damping, damping_time
        self.estimate = estimate or AssumedStiffness(np.inf)
        self.normal_damping_law = normal_damping_law or FixedNormalDamping(damping_time)
        self.integral = integral or NoForceIntegral()
        self.friction = friction or NoFrictionFeedforward()
        self.initial = {**self.estimate.initial, **self.integral.initial}
        self.period, self.offset = period, offset

    def _R_WS(self, plant_context, x) -> np.ndarray:
        self._plant.SetPositionsAndVelocities(plant_context, x)
        return self._S.CalcPoseInWorld(plant_context).rotation().matrix()

    def _at_C(self, f_S) -> np.ndarray:
        """The force ``f_S`` (in S) acting at C, as a wrench about S."""
        return np.concatenate([np.cross(self._p_SC, f_S), f_S])

    def _apparent_mass(self, plant_context) -> tuple:
        """(J_C, Lambda_C) at the context's state: C's translational Jacobian and apparent mass."""
        plant, c = self._plant, plant_context
        J = plant.CalcJacobianTranslationalVelocity(c, JacobianWrtVariable.kV, self._C, np.zeros(3), self._W, self._W)
        return J, np.linalg.inv(J @ np.linalg.solve(plant.CalcMassMatrix(c), J.T))

    def desired(self, plant_context, F, x, command, held=None, V_WC_desired=None) -> np.ndarray:
        """F_mw (F_S_desired) of the servo's wrench ``F`` (F_S_motion), with the friction
        feedforward along ``V_WC_desired``'s tangential part (none without it)."""
        s, f_d = command
        if s == 0.0:
            return F
        R_WS = self._R_WS(plant_context, x)
        n, n_S = self._n_W, R_WS.T @ self._n_W
        v_n = n @ self._C.CalcSpatialVelocityInWorld(plant_context).translational()
        z = self.integral.value(held or {})
        f = -s * ((n_S @ F[3:]) + f_d + z + self._b * v_n) * n_S
        if V_WC_desired is not None:
            v_d = np.asarray(V_WC_desired)[3:]
            f = f + s * (R_WS.T @ self.friction.force(f_d, v_d - n * (n @ v_d)))
        return F + self._at_C(f)

    def damping(self, plant_context, x, command, V_WC_desired, held=None) -> np.ndarray:
        """What ``F_S_damped`` adds to F_aw."""
        s, _ = command
        if s == 0.0:
            return np.zeros(6)
        R_WS = self._R_WS(plant_context, x)
        J, Lambda = self._apparent_mass(plant_context)
        v_d, n = V_WC_desired[3:], self._n_W
        v_error = J @ self._plant.GetVelocities(plant_context) - (v_d - n * (n @ v_d))
        tau_n = self.normal_damping_law.time(self.estimate.stiffness(held or {}), n @ Lambda @ n)
        v_n = n * (n @ v_error)
        return self._at_C(-s * (R_WS.T @ (Lambda @ ((v_error - v_n) / self._tau + v_n / tau_n))))

    def update(self, plant_context, held: dict, x, command, F_S_observed) -> dict:
        """The groups after a servo tick, of the servo's sample before it ``x``, the command
        and the newest F_o: k̂ from the penetration along -n and the normal force F_o
        observes, then z of k̂ and C's apparent mass along n."""
        s, f_d = command
        R_WS = self._R_WS(plant_context, x)
        depth = -self._n_W @ self._C.CalcPoseInWorld(plant_context).translation()
        f_n = float(pressed_force(self._n_W, R_WS, F_S_observed))
        held = held | self.estimate.update(held, depth, f_n, s > 0)
        k = self.estimate.stiffness(held)
        Lambda_n = self._n_W @ self._apparent_mass(plant_context)[1] @ self._n_W if self.integral.initial else 1.0
        return held | self.integral.update(held, f_d, f_n, k, Lambda_n, s > 0)


class HybridForceTask(LeafSystem):
    """The servo's wrench with the face's normal handed over to a commanded force.

    .. pydrake_system::

        name: HybridForceTask
        input_ports:
        - F_S_motion
        - estimated_state
        - force_command
        - V_WC_desired
        - F_S_applied
        - F_S_observed (with the stiff face's k̂ or force integral)
        output_ports:
        - F_S_desired
        - F_S_damped

    ``force_command`` = [s; f_d]: the selection s (1 while the normal is under force
    control, else 0) and the normal force f_d (N) the probe is to press the face with.
    n is the face's outward normal, C the control point (the probe's centre), p_SC
    where C is in S. All wrenches are [moment; force] about S in S.

    - ``F_S_desired``: the servo's wrench ``F_S_motion`` = [m; f] (F_mw) with, at C,
      its normal force replaced by the commanded reaction, damped, ``f' = f - s (n.f + f_d
      + b_n v_n) n + s f_ff`` (the arm pushes the hand against the face with f_d; v_n is C's normal
      velocity; f_ff the ``friction`` feedforward of f_d and the desired velocity along the
      face, ``V_WC_desired``'s), and the moment about C unchanged; about S, ``[m + p_SC x (f' - f); f']``. The force-convergent
      estimator makes the sensor read it: with the hand at rest, the face pushes back
      with f_d.
    - ``F_S_damped``: the estimator's F_aw (``F_S_applied``) plus, at C, ``-s Lambda_C
      (v_C - v_d) / tau_d``: C's velocity error (none wanted along n; ``V_WC_desired``
      along the face) damped by C's apparent mass ``Lambda_C = (J_C M^-1 J_C^T)^-1``
      from the model, over ``damping_time``; to Jᵀ. It acts after the estimator, whose
      integrator would take in a damping inside F_mw: without it a stiff face makes the
      loop oscillate (docs/algorithm.md, section 22).

    With s = 0 the outputs are ``F_S_motion`` and ``F_S_applied``: the paper's scheme.

    On a stiff face (docs/contact.md, "Stiff faces"): along n the damping's time is
    ``tau_n`` of ``normal_damping_law`` (of k̂, from ``estimate``), and the commanded
    reaction is ``f_d + z``, z the ``integral``'s; k̂'s and z's groups are discrete state,
    updated every ``period`` at ``offset`` (the servo's sample) from the sample before the
    tick and F_o (``F_S_observed``). The blocks' defaults are the fixed ``damping_time``,
    no estimate and no integral, and no state.

    Args:
        plant: the controller's MultibodyPlant model.
        sensor_frame: S, the hand's frame.
        control_point: C, fixed to the hand (the probe's centre).
        n_W: the face's outward normal in W as the controller believes it, shape (3,).
        normal_damping: b_n (N s/m): the scenario's ``contact.normal_damping`` (1/s)
            times the load's mass m_e.
        damping_time: tau_d (s), > 0.
        estimate, normal_damping_law, integral: the stiff face's steps
            (``stiffness_estimate``, ``normal_damping``, ``force_integral``), or None.
        period, offset: the servo's period and read offset (s), the groups' update.
        friction: the friction feedforward's step (``friction_feedforward``), or None.

    ``estimated_state`` is [q; v] (2n), sampled with the servo's; ``V_WC_desired``
    [w; v] of C in W, the trajectory's. The damping is computed once per servo sample
    (a cache entry); ``F_S_damped`` adds it to F_aw at each compare-add. The arithmetic
    is ``step`` (``HybridForceStep``, whose arguments it takes).
    """

    def __init__(self, plant, sensor_frame, control_point, n_W, normal_damping: float, damping_time: float,
                 estimate=None, normal_damping_law=None, integral=None, period: float = 1.0, offset: float = 0.0,
                 friction=None):
        super().__init__()
        self.step = HybridForceStep(plant, sensor_frame, control_point, n_W, normal_damping, damping_time,
                                    estimate, normal_damping_law, integral, period, offset, friction)
        self._plant_context = plant.CreateDefaultContext()  # scratch cache only
        self._motion = self.DeclareVectorInputPort("F_S_motion", 6)
        self._state = self.DeclareVectorInputPort("estimated_state", plant.num_multibody_states())
        self._command = self.DeclareVectorInputPort("force_command", 2)
        self._V_d = self.DeclareVectorInputPort("V_WC_desired", 6)
        self._F_aw = self.DeclareVectorInputPort("F_S_applied", 6)
        ticket = self.input_port_ticket
        sampled = {ticket(p.get_index()) for p in (self._state, self._command, self._V_d)}
        self._groups = {name: self.DeclareDiscreteState(BasicVector(value)) for name, value in self.step.initial.items()}
        if self._groups:  # k̂ and z, from F_o (the estimator's, connected by its signal)
            self._observed = self.DeclareVectorInputPort("F_S_observed", 6)
            self.DeclarePeriodicDiscreteUpdateEvent(period, offset, self._update)
            sampled |= {self.all_state_ticket()}
        self.DeclareVectorOutputPort("F_S_desired", 6, self._calc_desired, sampled | {ticket(self._motion.get_index())})
        self._damping = self.DeclareCacheEntry(
            "damping", ValueProducer(allocate=lambda: AbstractValue.Make(np.zeros(6)), calc=self._calc_damping), sampled)
        self.DeclareVectorOutputPort(
            "F_S_damped", 6, lambda c, o: o.SetFromVector(self._F_aw.Eval(c) + self._damping.Eval(c)),
            {ticket(self._F_aw.get_index()), self._damping.ticket()})

    def _held(self, context) -> dict:
        return {name: context.get_discrete_state(group).value() for name, group in self._groups.items()}

    def _calc_desired(self, context, output):
        output.SetFromVector(self.step.desired(self._plant_context, self._motion.Eval(context),
                                               self._state.Eval(context), self._command.Eval(context),
                                               self._held(context), self._V_d.Eval(context)))

    def _calc_damping(self, context, value):
        value.set_value(self.step.damping(self._plant_context, self._state.Eval(context),
                                          self._command.Eval(context), self._V_d.Eval(context), self._held(context)))

    def _update(self, context, discrete_state):
        updated = self.step.update(self._plant_context, self._held(context), self._state.Eval(context),
                                   self._command.Eval(context), self._observed.Eval(context))
        for name, value in updated.items():
            discrete_state.set_value(self._groups[name], value)
