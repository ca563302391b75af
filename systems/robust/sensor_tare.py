"""Tare of the wrist sensor at the start (docs/algorithm.md, section 14)."""

import dataclasses
from typing import ClassVar

import numpy as np
from pydrake.systems.framework import BasicVector

from rmfc.leaf_system import LeafSystem
from rmfc.load import LoadModel
from rmfc.schema import ByTag, param
from rmfc.spatial import cross, gravity_holding_map


#: The discrete-state groups, in declaration order: name -> size.
STATE = {"offset": 6, "load": 4, "reading_sum": 6, "gravity_sum": 3, "momentum_0": 6, "ticks": 1}


class TareStep:
    """The tare's arithmetic and instants, framework apart: the next state groups
    (``STATE``) of one tick, every ``period`` at ``offset``, with the plant's kinematics
    on a context it is handed (``SensorTare`` gives the formulas, the arguments and
    units). ``initial`` holds each group's value at the start."""

    def __init__(self, plant, sensor_frame, load: LoadModel, period: float, samples: int,
                 weigh: bool = False, hand: LoadModel = None, gravity=(0.0, 0.0, -9.81),
                 offset: float = 0.0):
        if samples < 1:
            raise ValueError(f"samples = {samples} must be >= 1")
        self._plant = plant
        self._S = sensor_frame
        self._load = load
        self._p_SM = load.X_SM.translation()
        self._hand = None
        if hand is not None and load.mass > hand.mass:  # the payload's own mass and centre
            m_p = load.mass - hand.mass
            p_p = (load.mass * self._p_SM - hand.mass * hand.X_SM.translation()) / m_p
            self._hand = (hand.mass, hand.X_SM.translation(), p_p)
        self._R_SM = load.X_SM.rotation().matrix()
        self._I_SM = self._R_SM @ np.diag(load.I_M) @ self._R_SM.T  # about M, in S
        self._g_W = np.asarray(gravity, dtype=float)
        self.period, self.offset = period, offset
        self._samples = samples
        self.weigh = weigh  # its load feeds the blocks that take one
        initial = {"load": np.concatenate([[load.mass], self._p_SM])}
        self.initial = {name: initial.get(name, np.zeros(size)) for name, size in STATE.items()}

    def tared(self, ticks) -> bool:
        """Whether the ``ticks`` taken (its group) are all: offset and mass are held."""
        return int(ticks[0]) >= self._samples

    def _kinematics(self, plant_context, x):
        """(gravity in S, momentum h = [L about M; m v_WM] in W, R_WS) at the state ``x``."""
        self._plant.SetPositionsAndVelocities(plant_context, x)
        R_WS = self._S.CalcPoseInWorld(plant_context).rotation().matrix()
        V_WS = self._S.CalcSpatialVelocityInWorld(plant_context).get_coeffs()
        w_W = V_WS[:3]
        v_WM = V_WS[3:] + cross(w_W, R_WS @ self._p_SM)
        L_W = R_WS @ self._I_SM @ (R_WS.T @ w_W)
        return self._g_W @ R_WS, np.concatenate([L_W, self._load.mass * v_WM]), R_WS

    def __call__(self, plant_context, held: dict, reading, x_state) -> dict:
        """The groups after one tick of a tare not yet done, from the ``held`` ones (name
        -> value), the raw ``reading`` and the state ``x_state`` = [q; v]."""
        k = int(held["ticks"][0])
        x = {name: value.copy() for name, value in held.items()}
        g_S, h, R_WS = self._kinematics(plant_context, x_state)
        if k == 0:
            x["momentum_0"] = h
            c, g_bar = reading, g_S
        else:
            # The mean net wrench over ticks 0..k-1 is the change of momentum over
            # (t_k - t_0): about M, in W; moved to S's origin and expressed in S.
            impulse_W = (h - x["momentum_0"]) / (k * self.period)
            f_S = R_WS.T @ impulse_W[3:]
            impulse_S = np.concatenate([R_WS.T @ impulse_W[:3] + cross(self._p_SM, f_S), f_S])
            c, g_bar = x["reading_sum"] / k - impulse_S, x["gravity_sum"] / k
        mass, p_SM = self._load.mass, self._p_SM
        if self.weigh:
            mass = max(-(c[3:] @ g_bar) / (g_bar @ g_bar), 0.1)
            if self._hand is not None:
                m_h, p_h, p_p = self._hand
                p_SM = (m_h * p_h + (mass - m_h) * p_p) / mass
        x["offset"] = c - gravity_holding_map(mass, p_SM) @ g_bar
        x["load"] = np.concatenate([[mass], p_SM])
        x["reading_sum"] += reading
        x["gravity_sum"] += g_S
        x["ticks"] = np.array([k + 1.0])
        return x


class SensorTare(LeafSystem):
    """Removes the sensor's offset, measured over the first ticks of the run.

    .. pydrake_system::

        name: SensorTare
        input_ports:
        - estimated_state
        - F_S_raw
        output_ports:
        - F_S_measured
        - F_S_offset
        - load_mass_com

    Over the first ``samples`` sensor ticks (t_0 = 0 .. t_K) the block averages the raw
    reading and the gravity direction in S, and takes the load's momentum at the first
    tick and now. The load is held, not necessarily still (the force loop is still
    learning to carry the arm): by the impulse theorem, the mean net wrench on the load
    over ticks 0..k-1 is ``(h(t_k) - h(t_0)) / (t_k - t_0)``, h = [angular momentum
    about M; linear momentum] of the load model, from the encoders. So at tick k

        c = mean(F_S_raw) - (h(t_k) - h(t_0)) / (t_k - t_0)   (moved to S, in S)
        m_hat = (c_force . gbar) / (-gbar . gbar)   with ``weigh``, else the model's m_e
        offset = c - G(m_hat, p_hat) gbar                     (G gbar: F_gw at gbar)

    with gbar the mean gravity in S (m/s^2). After tick K both are held.
    ``F_S_measured = F_S_raw - offset``: at rest it reads ``F_gw`` of ``m_hat``.
    ``load_mass_com`` = [m_hat (kg), p_hat (m, in S)], for the gravity model, the servo
    and the loop gain. p_hat is the model's centre of mass, or, with ``weigh`` and
    ``hand``, that of the hand (known) and of the weighed rest ``m_hat - m_hand`` at
    the payload's modelled centre. Wrenches are [moment; force] about S, in S (N m, N).
    Discrete state, one group each (``STATE``): ``offset`` (6), ``load`` [m_hat; p_hat]
    (4), ``reading_sum`` (6), ``gravity_sum`` in S (3), ``momentum_0`` h(t_0) in W (6),
    ``ticks`` taken (1).

    Args:
        plant: the controller's MultibodyPlant model (kinematics only).
        sensor_frame: the wrist-sensor frame S in ``plant``.
        load: the load model (mass m_e, X_SM, principal moments I_M); gives F_gw and
            the momentum.
        period: sample period (s) of the sensor, dS.
        samples: ticks averaged, >= 1 (with 1: the first reading minus F_gw alone).
        weigh: also estimate the load's mass from the readings (the bias along gravity
            then goes into the mass); it is kept at 0.1 kg or more.
        hand: the hand's own load model (mass, X_SM), known exactly, to place the
            weighed mass; None: the weighed load keeps ``load``'s centre of mass.
        gravity: gravity in W (m/s^2), shape (3,).
        offset: time (s) of the first update after t = 0, after the sensor's sample
            and before the compare-add reads the output.

    The arithmetic and instants are ``step`` (``TareStep``, whose arguments it takes).
    """

    def __init__(self, plant, sensor_frame, load: LoadModel, period: float, samples: int,
                 weigh: bool = False, hand: LoadModel = None, gravity=(0.0, 0.0, -9.81),
                 offset: float = 0.0):
        super().__init__()
        self.step = TareStep(plant, sensor_frame, load, period, samples, weigh, hand, gravity, offset)
        self._plant_context = plant.CreateDefaultContext()  # scratch cache only
        self._state = self.DeclareVectorInputPort("estimated_state", plant.num_multibody_states())
        self._raw = self.DeclareVectorInputPort("F_S_raw", 6)
        self._groups = {
            name: self.DeclareDiscreteState(BasicVector(value)) for name, value in self.step.initial.items()
        }
        self.DeclarePeriodicDiscreteUpdateEvent(period, offset, self._update)
        self.DeclareForcedDiscreteUpdateEvent(self._update)  # one tick, on request (tests)
        offset_ticket = self.discrete_state_ticket(self._groups["offset"])
        self.DeclareVectorOutputPort(
            "F_S_measured", 6, lambda c, o: o.SetFromVector(self._raw.Eval(c) - self._held(c, "offset")),
            {self.input_port_ticket(self._raw.get_index()), offset_ticket},
        )
        self.DeclareVectorOutputPort("F_S_offset", 6, lambda c, o: o.SetFromVector(self._held(c, "offset")), {offset_ticket})
        self.DeclareVectorOutputPort(
            "load_mass_com", 4, lambda c, o: o.SetFromVector(self._held(c, "load")),
            {self.discrete_state_ticket(self._groups["load"])},
        )

    def _held(self, context, name: str) -> np.ndarray:
        return context.get_discrete_state(self._groups[name]).value()

    def _update(self, context, discrete_state):
        if self.step.tared(self._held(context, "ticks")):
            return  # tared: offset and mass are held from now on
        held = {name: self._held(context, name) for name in STATE}
        for name, value in self.step(self._plant_context, held, self._raw.Eval(context), self._state.Eval(context)).items():
            discrete_state.get_mutable_vector(self._groups[name]).set_value(value)


# --- its configs (``tare: !AtRest {}``) ------------------------------------------

@dataclasses.dataclass
class NoTare(ByTag):
    """No tare: the estimator reads the raw sensor (the paper's scheme)."""

    weigh: ClassVar[bool] = False


@dataclasses.dataclass
class AtRest(ByTag):
    """offset = reading - F_gw, averaged over the start (impulse-corrected), then held."""

    block: ClassVar[type] = SensorTare
    weigh: ClassVar[bool] = False
    samples: int = param(100, "sensor ticks averaged, from t = 0", "sensor ticks", 1, 100000)

    def build(self, a) -> SensorTare:
        """The block, from ``a`` (``rmfc.diagrams.blocks.StageArgs``)."""
        return SensorTare(
            a.plant, a.sensor_frame, a.load, a.sensor_period, self.samples, weigh=self.weigh,
            hand=a.hand_load("controller.tare !Weigh") if self.weigh else None, gravity=a.gravity,
            offset=0.5 * a.compute_offset,  # after the sensor's sample, before the compare-add
        )


@dataclasses.dataclass
class Weigh(AtRest):
    """AtRest, and the mass m_e from the same readings feeds stages 2-4."""

    weigh: ClassVar[bool] = True
