"""Online payload identification: recursive least squares on the wrist sensor's readings."""

from __future__ import annotations

from typing import ClassVar

import numpy as np
from pydrake.systems.framework import BasicVector

from rmfc.leaf_system import LeafSystem
from rmfc.identify import parameters_of_load, wrench_regressor
from rmfc.load import LoadModel


class OnlinePayloadStep:
    """The online estimator's arithmetic and instants, framework apart: one RLS tick
    every ``period`` at ``offset``, with the plant's kinematics on a context it is
    handed (``OnlinePayloadEstimator`` gives the formulas, the arguments and units).
    ``initial`` holds each state group's value at the start, by name: ``phi``, ``b``
    (with ``estimate_bias``), ``P`` and ``twist``."""

    def __init__(self, plant, sensor_frame, period: float, initial_load: LoadModel, forgetting: float = 1.0,
                 initial_covariance=10.0, measurement_std=(0.005, 0.05), estimate_bias: bool = False,
                 sensor_bias=(0.0,) * 6, gravity=(0.0, 0.0, -9.81), offset: float = 0.0):
        if not 0.0 < forgetting <= 1.0:
            raise ValueError(f"forgetting = {forgetting} must be in (0, 1]")
        self._plant = plant
        self._S = sensor_frame
        self.period, self.offset = period, offset
        self._lambda = forgetting
        self._g_W = np.asarray(gravity, dtype=float)
        self._bias = np.asarray(sensor_bias, dtype=float)
        self._estimate_bias = estimate_bias
        size = 16 if estimate_bias else 10
        std_n, std_f = measurement_std
        self._R = np.diag(np.repeat([std_n**2, std_f**2], 3))
        self.initial = {"phi": parameters_of_load(initial_load), **({"b": self._bias} if estimate_bias else {}),
                        "P": _covariance(initial_covariance, size).ravel(), "twist": np.zeros(7)}

    @staticmethod
    def mass_com(phi) -> np.ndarray:
        """[m, p_SM_S] of phi (the centre zero while m <= 0)."""
        m = phi[0]
        return np.concatenate([[m], phi[1:4] / m if m > 0 else np.zeros(3)])

    def __call__(self, plant_context, held: dict, x, F_S_measured) -> dict:
        """The groups one tick changes (name -> value), from the ``held`` ones, the state
        ``x`` = [q; v] and the reading."""
        self._plant.SetPositionsAndVelocities(plant_context, x)
        R_SW = self._S.CalcPoseInWorld(plant_context).rotation().inverse().matrix()
        V_WS = self._S.CalcSpatialVelocityInWorld(plant_context).get_coeffs()
        previous = held["twist"]
        updated = {"twist": np.append(V_WS, 1.0)}
        if previous[6] == 0.0:
            return updated  # no previous twist yet: nothing to difference
        A_WS = (V_WS - previous[:6]) / self.period
        Y = wrench_regressor(
            R_SW @ V_WS[:3], R_SW @ A_WS[:3], R_SW @ A_WS[3:], R_SW @ self._g_W
        )
        theta = held["phi"]
        if self._estimate_bias:
            Y = np.hstack([Y, np.eye(6)])
            theta = np.concatenate([theta, held["b"]])
            reading = F_S_measured
        else:
            reading = F_S_measured - self._bias
        n = len(theta)
        P = held["P"].reshape(n, n)
        theta, P = _rls_step(theta, P, Y, reading, self._R, self._lambda)
        updated["phi"] = theta[:10]
        if self._estimate_bias:
            updated["b"] = theta[10:]
        updated["P"] = P.ravel()
        return updated


class OnlinePayloadEstimator(LeafSystem):
    """Estimates the load's inertial parameters from the sensor while the arm moves.

    .. pydrake_system::

        name: OnlinePayloadEstimator
        input_ports:
        - estimated_state
        - F_S_measured
        output_ports:
        - load_parameters
        - load_mass_com
        - sensor_bias (only with estimate_bias)

    Every ``period`` it takes one sample of the two inputs and does one recursive
    least-squares step on ``F_S - b = Y(w, alpha, a, g) phi`` (``rmfc.identify``: the
    wrench the arm applies to the load, [moment; force] about S in S, in N m and N).

    Accelerations come from differencing the sampled twist of S, in W, between ticks
    (``(V_WS(t) - V_WS(t - period)) / period``, then expressed in S): differencing
    components taken in the moving frame S would add a spurious rotating-frame term.
    That difference is the acceleration at ``t - period/2``, so the regressor lags the
    reading by half a tick (an error of order ``period/2`` times the jerk); the first
    tick only stores the twist. w and g are taken at t.

    The bias b is **not** estimated by default: it is a constant to subtract
    (``sensor_bias``, e.g. from ``rmfc.identify.identify_static`` at start-up), because
    with few gravity directions seen in S (a short path, or the arm at rest) the mass
    cannot be told from the force bias and the estimate would trade one for the other.
    With ``estimate_bias=True`` it joins the parameters (16 unknowns, initial value
    ``sensor_bias``).

    Outputs: ``load_parameters`` = phi = [m, m c, Ixx, Ixy, Ixz, Iyy, Iyz, Izz] (kg,
    kg m, kg m^2; inertia about S's origin, in S); ``load_mass_com`` = [m, p_SM_S]
    (kg, m in S; the centre is zero while m <= 0), what the gravity model and the servo
    use; ``sensor_bias`` (6). State (discrete): phi (10), the bias (6, if estimated),
    the covariance P (flattened, row-major), and [V_WS_W at the previous tick (6), a
    flag that it is valid (1)].

    Args:
        plant: a MultibodyPlant of the arm (kinematics only, through a scratch context).
        sensor_frame: S in ``plant``.
        period: sample period (s) of the update, e.g. the sensor's dS.
        initial_load: the first guess of the load (may be far off).
        forgetting: RLS forgetting factor lambda in (0, 1]; 1 keeps all data. Below 1,
            P of unexcited parameters (the inertia while the arm is still) grows.
        initial_covariance: P(0): a scalar (times identity), the diagonal (10 or 16,)
            or the full matrix, in the squared units of phi (and b).
        measurement_std: per-axis standard deviation of the moment (N m) and the force
            (N) readings; it weights the two row groups.
        estimate_bias: add the sensor's bias to the unknowns.
        sensor_bias: the known bias, or the initial estimate of it, [moment; force]
            (N m, N), shape (6,).
        gravity: gravity in W (m/s^2), shape (3,).
        offset: time (s) of the first update; samplers that update at the same instants
            are read one tick late unless this is a small positive delay.

    The arithmetic and instants are ``step`` (``OnlinePayloadStep``, whose arguments it
    takes).
    """

    def __init__(
        self,
        plant,
        sensor_frame,
        period: float,
        initial_load: LoadModel,
        forgetting: float = 1.0,
        initial_covariance=10.0,
        measurement_std=(0.005, 0.05),
        estimate_bias: bool = False,
        sensor_bias=(0.0,) * 6,
        gravity=(0.0, 0.0, -9.81),
        offset: float = 0.0,
    ):
        super().__init__()
        self.step = OnlinePayloadStep(plant, sensor_frame, period, initial_load, forgetting, initial_covariance,
                                      measurement_std, estimate_bias, sensor_bias, gravity, offset)
        self._plant_context = plant.CreateDefaultContext()  # scratch cache only
        self._state = self.DeclareVectorInputPort("estimated_state", plant.num_multibody_states())
        self._F = self.DeclareVectorInputPort("F_S_measured", 6)
        self._groups = {name: self.DeclareDiscreteState(BasicVector(value)) for name, value in self.step.initial.items()}
        self.DeclarePeriodicDiscreteUpdateEvent(period, offset, self._update)

        self._phi = self._groups["phi"]
        self.DeclareStateOutputPort("load_parameters", self._phi)
        self.DeclareVectorOutputPort(
            "load_mass_com", 4, self._calc_mass_com, {self.discrete_state_ticket(self._phi)}
        )
        if estimate_bias:
            self.DeclareStateOutputPort("sensor_bias", self._groups["b"])

    def _calc_mass_com(self, context, output):
        output.SetFromVector(self.step.mass_com(context.get_discrete_state(self._phi).value()))

    def _update(self, context, discrete_state):
        held = {name: context.get_discrete_state(group).value() for name, group in self._groups.items()}
        updated = self.step(self._plant_context, held, self._state.Eval(context), self._F.Eval(context))
        for name, value in updated.items():
            discrete_state.get_mutable_vector(self._groups[name]).set_value(value)


def _covariance(initial_covariance, size: int) -> np.ndarray:
    P = np.asarray(initial_covariance, dtype=float)
    if P.ndim == 0:
        return P * np.eye(size)
    if P.shape == (size,):
        return np.diag(P)
    if P.shape == (size, size):
        return P
    raise ValueError(
        f"initial_covariance has shape {P.shape}; expected (), ({size},) or ({size}, {size})"
    )


def _rls_step(theta, P, H, y, R, forgetting):
    """One exponentially weighted RLS step for a vector measurement ``y = H theta + e``.

    Joseph form: P stays symmetric positive definite despite the large first gains.
    """
    S = forgetting * R + H @ P @ H.T
    K = np.linalg.solve(S, H @ P).T  # P H^T S^-1, with S and P symmetric
    theta = theta + K @ (y - H @ theta)
    I_KH = np.eye(len(theta)) - K @ H
    P = (I_KH @ P @ I_KH.T + forgetting * K @ R @ K.T) / forgetting
    return theta, 0.5 * (P + P.T)


class Online:
    """``payload.source: online``: RLS on the sensor while the arm moves; the estimate
    feeds the gravity model (``payload_estimator``, beside RMFC's stages)."""

    name: ClassVar[str] = "online"
    doc: ClassVar[str] = "RLS"
    identifies: ClassVar[bool] = False  # it starts from the model's load
    block: ClassVar[type] = OnlinePayloadEstimator

    def identify(self, kit):
        """No load found before the run: the model's, which the estimate starts from."""
        return None

    def build(self, model) -> OnlinePayloadEstimator:
        """The estimator, from ``model`` (``rmfc.diagrams.controller_ports.ControllerModel``)."""
        arm = model.arm
        return OnlinePayloadEstimator(
            arm.plant, arm.sensor_frame, model.scenario.sensor.period, arm.load,
            offset=model.read_offset,  # after the samples, before the compare-add
        )
