"""Stage 2 with integral action: the servo at the mass centre plus a clamped integral of
the pose error (docs/algorithm.md, section 15)."""

import dataclasses
from typing import ClassVar

import numpy as np
from pydrake.systems.framework import BasicVector

from rmfc.leaf_system import LeafSystem
from rmfc.load import LoadModel
from rmfc.schema import ByTag, param, section
from rmfc.spatial import wrench_transfer_matrix
from rmfc.systems.sensors.zero_order_sampler import Sampling
from rmfc.systems.stages.mass_centre_servo import DampingConfig, PaperZeta, paper_zeta, servo_zeta


class MassCentrePidStep:
    """The PID servo's arithmetic and instants, framework apart: F_mw of the three errors
    and the integral ``z``, and ``z``'s update every ``integral.period`` at
    ``integral.offset`` (``MassCentrePidServo`` gives the law, the arguments and units).
    ``m_e`` (kg), where a method takes it, is a weighed load's mass, None for the model's.
    """

    def __init__(self, load: LoadModel, wn: float, zeta: float, servo_period: float,
                 integral_time: float, integral_limit, offset: float = 0.0, zeta_of_mass=None,
                 hand_mass: float = 0.0):
        if integral_time <= 0:
            raise ValueError(f"integral_time = {integral_time} must be > 0")
        self._WM = wrench_transfer_matrix(load.X_SM) @ load.mass_matrix()
        self._load, self._wn = load, wn
        self._zeta_of_mass = zeta_of_mass or (lambda m_e: zeta)
        self._Kp = wn**2
        self._Kv = 2.0 * zeta * wn
        self._Ki_full = self._Kp / integral_time
        self._hand_mass = hand_mass
        self._Ki = self._Ki_full * self._share(load.mass)
        self._dt = servo_period
        self._limit = np.repeat(np.asarray(integral_limit, dtype=float), 3)
        self.integral = Sampling(servo_period, offset, np.zeros(6))  # z's instants, z(0)

    def _share(self, m_e: float) -> float:
        return max(m_e - self._hand_mass, 0.0) / m_e

    def integrate(self, z, X_me, m_e=None) -> np.ndarray:
        """The next z."""
        Ki = self._Ki if m_e is None else self._Ki_full * self._share(m_e)
        z = z + self._dt * X_me
        if Ki > 0:  # the clamp (anti-windup): |Ki z| <= integral_limit per axis
            z = np.clip(z, -self._limit / Ki, self._limit / Ki)
        return z

    def __call__(self, X_me, Xdot_me, Xddot_md, z, m_e=None) -> np.ndarray:
        WM, Kv, Ki = self._WM, self._Kv, self._Ki
        if m_e is not None:  # a weighed load: M, zeta and Ki for its mass
            WM = self._WM * (m_e / self._load.mass)
            Kv = 2.0 * self._zeta_of_mass(m_e) * self._wn
            Ki = self._Ki_full * self._share(m_e)
        Xddot_ma = -Kv * Xdot_me - self._Kp * X_me - Ki * z + Xddot_md
        return WM @ Xddot_ma


class MassCentrePidServo(LeafSystem):
    """The mass-centre servo of stage 2 with an integral of the pose error, clamped.

    .. pydrake_system::

        name: MassCentrePidServo
        input_ports:
        - X_me
        - Xdot_me
        - Xddot_md
        - load_mass_com (optional)
        output_ports:
        - F_S_desired

    ``Xddot_ma = -Kv Xdot_me - Kp X_me - Ki z + Xddot_md``, ``F_mw = M Xddot_ma`` moved
    from M to S (eq. 12), as ``MassCentreServo``, with ``Kp = wn^2``, ``Kv = 2 zeta wn``
    and ``Ki = Kp (m_e - hand_mass) / (m_e integral_time)``: the integral is there for
    what the payload's model gets wrong, which scales with the payload's share of m_e. ``z`` is the integral of ``X_me`` (rad s, m s; in M),
    discrete state updated once per servo period ``z <- clamp(z + dt X_me)``. The clamp
    (anti-windup) keeps each axis of ``Ki z`` within ``integral_limit``, so the integral
    can never command more than that acceleration, however long the error lasts.
    ``F_S_desired`` is [moment; force] about S in S (N m, N). When the optional
    ``load_mass_com`` = [m_e (kg), p_SM_S (m, 3)] is connected (a weighed load), M is
    scaled to that mass (its inertia by the same factor) and zeta is ``zeta_of_mass(m_e)``;
    the centre of mass stays the model's.

    Args:
        load: mass properties beyond the sensor (gives M and X_SM).
        wn: natural frequency (rad/s), > 0.
        zeta: damping ratio (> 0) for ``load``.
        servo_period: dt (s), the integration step and the update period.
        integral_time: Ti (s), > 0: ``Ki = Kp / Ti``.
        integral_limit: bound on ``|Ki z|`` per axis: [rotational (rad/s^2),
            translational (m/s^2)], shape (2,).
        offset: time (s) of the first update, after the servo's samples.
        zeta_of_mass: the damping rule, m_e (kg) -> zeta, for a weighed load; default:
            ``zeta`` whatever the mass.
        hand_mass: the part of m_e known exactly (kg), the hand; 0: the whole integral
            whatever the load.

    Inputs are 6-vectors [rotational; translational] in M (rad, m, rad/s, m/s, rad/s^2,
    m/s^2), from MassCentreError. The arithmetic and the integral's instants are ``step``
    (``MassCentrePidStep``, whose arguments it takes).
    """

    def __init__(self, load: LoadModel, wn: float, zeta: float, servo_period: float,
                 integral_time: float, integral_limit, offset: float = 0.0, zeta_of_mass=None,
                 hand_mass: float = 0.0):
        super().__init__()
        self.step = MassCentrePidStep(load, wn, zeta, servo_period, integral_time, integral_limit, offset,
                                      zeta_of_mass, hand_mass)
        self._X_me = self.DeclareVectorInputPort("X_me", 6)
        self._Xdot_me = self.DeclareVectorInputPort("Xdot_me", 6)
        self._Xddot_md = self.DeclareVectorInputPort("Xddot_md", 6)
        self._load_input = self.DeclareVectorInputPort("load_mass_com", 4)
        integral = self.step.integral
        self._z = self.DeclareDiscreteState(BasicVector(integral.initial_value))
        self.DeclarePeriodicDiscreteUpdateEvent(integral.period, integral.offset, self._integrate)
        self.DeclareForcedDiscreteUpdateEvent(self._integrate)  # one tick, on request (tests)
        self.DeclareVectorOutputPort(
            "F_S_desired", 6, self._calc,
            {self.all_input_ports_ticket(), self.discrete_state_ticket(self._z)},
        )

    def _weighed_mass(self, context):
        return max(self._load_input.Eval(context)[0], 1e-3) if self._load_input.HasValue(context) else None

    def _integrate(self, context, discrete_state):
        z = context.get_discrete_state(self._z).value()
        discrete_state.get_mutable_vector(self._z).set_value(
            self.step.integrate(z, self._X_me.Eval(context), self._weighed_mass(context)))

    def _calc(self, context, output):
        output.SetFromVector(self.step(
            self._X_me.Eval(context), self._Xdot_me.Eval(context), self._Xddot_md.Eval(context),
            context.get_discrete_state(self._z).value(), self._weighed_mass(context),
        ))


@dataclasses.dataclass
class Pid(ByTag):
    """The servo plus Ki z, z the clamped integral of X_me (docs/algorithm.md, section 15)."""

    block: ClassVar[type] = MassCentrePidServo
    damping: DampingConfig = section(PaperZeta, "the servo's damping ratio rule")
    integral_time: float = param(0.5, "Ti: Ki = Kp / Ti", "s", 0, 1e3, low_open=True)
    integral_scaling: str = param("full", "full | payload_share: Ki times (m_e - m_hand)/m_e", choices=("full", "payload_share"))
    integral_limit: list[float] = param(
        [200.0, 5.0], "anti-windup bound on |Ki z| per axis [rotational, translational]",
        "rad/s^2, m/s^2", 0, 1e6, low_open=True, size=2)

    def build(self, a) -> MassCentrePidServo:
        """The block, from ``a`` (``rmfc.diagrams.blocks.StageArgs``)."""
        def zeta_of_mass(m_e: float) -> float:  # the damping rule for a weighed load
            return self.damping.zeta(paper_zeta(a.arm_mass, a.controller.m_g, m_e))

        # The mass (kg) the integral leaves out: none (full), or the hand's (the integral
        # scales with the payload's share of m_e).
        hand_mass = a.hand_load("controller.servo.integral_scaling payload_share").mass if self.integral_scaling == "payload_share" else 0.0
        ctrl = a.controller
        return MassCentrePidServo(
            a.servo_load(), ctrl.wn, servo_zeta(a, self.damping), ctrl.servo_period, self.integral_time,
            self.integral_limit, offset=a.compute_offset, zeta_of_mass=zeta_of_mass, hand_mass=hand_mass,
        )
