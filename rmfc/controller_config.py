"""The controller section: its kinds, and for RMFC the block of each slot, chosen by tag.

Each slot's config is a tagged union: ``estimator: !LoadMatched {ratio: 0.14}``;
untagged, the first member (the paper's block). Each config names its block
(``block``, the LeafSystem it builds) and carries its own parameters with their units
and bounds; ``rmfc.diagrams.blocks`` registers the factory of each. Values the paper
leaves open carry this software's defaults and are marked *open*.
"""

import dataclasses
from typing import ClassVar, Union, get_args

from rmfc.schema import param, section

INCH = 0.0254
MAX_MASS = 1000.0  # kg
MAX_LENGTH = 10.0  # m, of an offset on the hand (payload, control point)
MAX_PERIOD = 1.0  # s, of the sensor and the servo


class ByTag:
    """A config chosen by its YAML tag, which ``tag`` gives (a sweep's run_name can use it:
    ``{s.controller.estimator.tag}``)."""

    @property
    def tag(self) -> str:
        return type(self).__name__

    def __format__(self, spec: str) -> str:  # "{s.controller.estimator}" names the tag
        return format(self.tag, spec)


def _offset(default, doc):
    return param(default, doc, "m", -MAX_LENGTH, MAX_LENGTH, size=3)


# --- servo (stage 2) and its damping rule -------------------------------------------

@dataclasses.dataclass
class PaperZeta(ByTag):
    """zeta = (m_a + m_g + m_e)/m_e, the paper's eq. 18."""


@dataclasses.dataclass
class UnitDamping(ByTag):
    """zeta = 1 (an ablation)."""


@dataclasses.dataclass
class CappedZeta(ByTag):
    """zeta = min((m_a + m_g + m_e)/m_e, zeta_max) (docs/algorithm.md, section 17)."""

    zeta_max: float = param(20.0, "the cap on the paper's zeta", "", 1, 1e3)


DampingConfig = Union[PaperZeta, UnitDamping, CappedZeta]


@dataclasses.dataclass
class Pd(ByTag):
    """The paper's servo at the mass centre."""

    block: ClassVar[str] = "rmfc.systems.stages.mass_centre_servo.MassCentreServo"
    damping: DampingConfig = section(PaperZeta, "the servo's damping ratio rule")


@dataclasses.dataclass
class Pid(ByTag):
    """The servo plus Ki z, z the clamped integral of X_me (docs/algorithm.md, section 15)."""

    block: ClassVar[str] = "rmfc.systems.robust.mass_centre_pid_servo.MassCentrePidServo"
    damping: DampingConfig = section(PaperZeta, "the servo's damping ratio rule")
    integral_time: float = param(0.5, "Ti: Ki = Kp / Ti", "s", 0, 1e3, low_open=True)
    integral_scaling: str = param("full", "full | payload_share: Ki times (m_e - m_hand)/m_e", choices=("full", "payload_share"))
    integral_limit: list[float] = param(
        [200.0, 5.0], "anti-windup bound on |Ki z| per axis [rotational, translational]",
        "rad/s^2, m/s^2", 0, 1e6, low_open=True, size=2)


ServoConfig = Union[Pd, Pid]


# --- estimator (stage 4) ------------------------------------------------------------

@dataclasses.dataclass
class ForceConvergent(ByTag):
    """The paper's force-convergent compare-add: F_aw += g (F_mw - F_o)."""

    block: ClassVar[str] = "rmfc.systems.stages.force_convergent_estimator.ForceConvergentEstimator"
    add_gain: float = param(1.0, "g, the compare-add's gain (not in the paper)", "", 0, 2, low_open=True, high_open=True)


@dataclasses.dataclass
class LoadMatched(ByTag):
    """g = max(min_gain, ratio zeta_paper), for light loads (docs/algorithm.md, section 16)."""

    block: ClassVar[str] = "rmfc.systems.robust.load_matched_estimator.LoadMatchedEstimator"
    ratio: float = param(0.14, "g s_hat per sensor sample, s_hat = m_e/(m_a + m_e)", "", 0, 1, low_open=True)
    min_gain: float = param(1.0, "the least gain", "", 0, 2, low_open=True, high_open=True)
    skip_stale: bool = param(False, "skip a compare-add on a held (lost) sensor sample")


@dataclasses.dataclass
class DelayTolerant(ForceConvergent):
    """The compare-add against the wrench in flight (docs/algorithm.md, section 20)."""

    block: ClassVar[str] = "rmfc.systems.robust.delay_tolerant_estimator.DelayTolerantEstimator"


@dataclasses.dataclass
class Feedforward(ByTag):
    """F_aw = F_mw + F_gw: no compare-add (an ablation)."""

    block: ClassVar[str] = "rmfc.systems.stages.wrist_wrench_feedforward.WristWrenchFeedforward"


@dataclasses.dataclass
class NoEstimator(ByTag):
    """F_aw = F_mw: neither gravity nor compare-add (an ablation)."""

    block: ClassVar[str] = "rmfc.systems.stages.wrist_wrench_feedforward.WristWrenchFeedforward"


EstimatorConfig = Union[ForceConvergent, LoadMatched, DelayTolerant, Feedforward, NoEstimator]


# --- sensor_tare (optional slot) ----------------------------------------------------

@dataclasses.dataclass
class NoTare(ByTag):
    """No tare: the estimator reads the raw sensor (the paper's scheme)."""


@dataclasses.dataclass
class AtRest(ByTag):
    """offset = reading - F_gw, averaged over the start (impulse-corrected), then held."""

    block: ClassVar[str] = "rmfc.systems.robust.sensor_tare.SensorTare"
    samples: int = param(100, "sensor ticks averaged, from t = 0", "sensor ticks", 1, 100000)


@dataclasses.dataclass
class Weigh(AtRest):
    """AtRest, and the mass m_e from the same readings feeds stages 2-4."""


TareConfig = Union[NoTare, AtRest, Weigh]


# --- null space (n > 6) -------------------------------------------------------------

@dataclasses.dataclass
class NoNullSpace(ByTag):
    """Nothing beyond J^T F_aw (the paper's scheme)."""


@dataclasses.dataclass
class SimpleNullSpace(ByTag):
    """A posture + damping term projected by I - J^+ J."""

    block: ClassVar[str] = "rmfc.systems.extensions.null_space_posture.NullSpacePosture"
    projector: ClassVar[str] = "simple"
    stiffness: float = param(20.0, "towards the start posture", "N m/rad", 0, 1e6)
    damping: float = param(4.0, "joint damping", "N m s/rad", 0, 1e6)


@dataclasses.dataclass
class DynamicNullSpace(SimpleNullSpace):
    """The same term, projected dynamically consistently (with the model's M)."""

    projector: ClassVar[str] = "dynamic"


NullSpaceConfig = Union[NoNullSpace, SimpleNullSpace, DynamicNullSpace]

#: slot -> the tagged union of its configs.
SLOT_CONFIGS = {"servo": ServoConfig, "estimator": EstimatorConfig, "tare": TareConfig, "null_space": NullSpaceConfig}


# --- the controller kinds -----------------------------------------------------------

@dataclasses.dataclass
class LoadErrorConfig:
    """How wrongly the controller knows the payload (the hand it knows exactly).

    The simulated plant keeps the true payload; every controller uses the wrong one.
    """

    mass_factor: float = param(1.0, "controller's payload mass = factor x the true one", "", 0, 100, low_open=True)
    com_offset: list[float] = _offset([0.0, 0.0, 0.0], "controller's payload centre of mass offset, in S")
    inertia_factor: float = param(1.0, "controller's principal moments = factor x true ones", "", 0, 100, low_open=True)


@dataclasses.dataclass
class ControllerCommon:
    """What every controller kind has: its servo period, gain, payload belief and C."""

    #: Whether it closes a force task's force on the sensor (``contact: !Surface``).
    force_loop: ClassVar[bool] = False

    servo_period: float = param(2e-3, "dt, the servo's period, a multiple of sensor.period (open)", "s", 0, MAX_PERIOD, low_open=True)
    # wn = 20 (our choice; the paper gives no wn) leaves the no-load case unstable: with
    # zeta = 42.5 the velocity loop's Kv dt = 2 zeta wn dt = 3.4 > 2. 10 gives Kv dt =
    # 1.7 for the lightest load (docs/algorithm.md, "Stability notes").
    wn: float = param(10.0, "servo natural frequency (open)", "rad/s", 0, 1e4, low_open=True)
    load_error: LoadErrorConfig = section(LoadErrorConfig, "the controller's belief about the payload")
    p_SC: list[float] = _offset([INCH, INCH, 0.1616], "control point C in S = E, with E's orientation")


@dataclasses.dataclass
class Rmfc(ControllerCommon):
    """Resolved motion force control (YAML tag ``!Rmfc``, the default)."""

    kind: ClassVar[str] = "rmfc"
    force_loop: ClassVar[bool] = True
    N: int = param(2, "force-convergent compare-add steps per servo period, 1..servo/sensor", "", 1)
    m_g: float = param(0.0, "drives' reflected mass in zeta = (m_a + m_g + m_e)/m_e (open)", "kg", 0, MAX_MASS)
    servo: ServoConfig = section(Pd, "stage 2: !Pd (the paper's) | !Pid")
    estimator: EstimatorConfig = section(
        ForceConvergent, "stage 4: !ForceConvergent (the paper's) | !LoadMatched | !DelayTolerant | !Feedforward | !NoEstimator")
    tare: TareConfig = section(NoTare, "the sensor_tare slot: !NoTare | !AtRest | !Weigh")
    null_space: NullSpaceConfig = section(NoNullSpace, "redundancy (n > 6): !NoNullSpace | !SimpleNullSpace | !DynamicNullSpace")


@dataclasses.dataclass
class Osc(ControllerCommon):
    """Baseline: Khatib's operational-space controller on the full model (``!Osc``)."""

    kind: ClassVar[str] = "osc"
    force_loop: ClassVar[bool] = True  # the hybrid OSC, with a force task


@dataclasses.dataclass
class JtGravity(ControllerCommon):
    """Baseline: J^T PD with the model's gravity, FZI / Franka style (``!JtGravity``)."""

    kind: ClassVar[str] = "jt_gravity"


@dataclasses.dataclass
class JointInverseDynamics(ControllerCommon):
    """Baseline: IK to joint references, then Drake's InverseDynamicsController
    (``!JointInverseDynamics``)."""

    kind: ClassVar[str] = "joint_inverse_dynamics"


#: The controller section: one of the kinds, chosen by its YAML tag (untagged: Rmfc).
ControllerConfig = Union[Rmfc, Osc, JtGravity, JointInverseDynamics]

#: controller.kind -> its config class.
CONTROLLER_KINDS = {kind.kind: kind for kind in get_args(ControllerConfig)}

_NEW = {  # "controller.<key>" of the schema before each slot was chosen by one tag
    "estimator": "controller.estimator: !ForceConvergent | !LoadMatched | !DelayTolerant | !Feedforward | !NoEstimator (e.g. `estimator: !Feedforward {}`)",
    "damping": "controller.servo.damping: !PaperZeta | !UnitDamping | !CappedZeta (e.g. `servo: !Pd {damping: !UnitDamping {}}`)",
    "zeta_max": "controller.servo.damping.zeta_max (`servo: !Pd {damping: !CappedZeta {zeta_max: 20}}`)",
    "loop_gain": "controller.estimator: !LoadMatched {ratio: 0.14} for load_matched, !ForceConvergent {} (the default) for fixed",
    "loop_gain_ratio": "controller.estimator.ratio (`estimator: !LoadMatched {ratio: 0.14}`)",
    "skip_stale": "controller.estimator.skip_stale (`estimator: !LoadMatched {skip_stale: true}`)",
    "add_gain": "controller.estimator.add_gain (`estimator: !ForceConvergent {add_gain: 1.0}`; min_gain for !LoadMatched)",
    "tare": "controller.tare: !NoTare | !AtRest | !Weigh (e.g. `tare: !Weigh {samples: 100}`)",
    "tare_samples": "controller.tare.samples (`tare: !AtRest {samples: 100}`)",
    "servo": "controller.servo: !Pd | !Pid (e.g. `servo: !Pid {integral_time: 0.5}`)",
    "integral_time": "controller.servo.integral_time (`servo: !Pid {integral_time: 0.5}`)",
    "integral_scaling": "controller.servo.integral_scaling (`servo: !Pid {integral_scaling: payload_share}`)",
    "integral_limit": "controller.servo.integral_limit (`servo: !Pid {integral_limit: [200, 5]}`)",
    "null_space": "controller.null_space: !NoNullSpace | !SimpleNullSpace | !DynamicNullSpace",
    "null_space_stiffness": "controller.null_space.stiffness (`null_space: !SimpleNullSpace {stiffness: 20}`)",
    "null_space_damping": "controller.null_space.damping (`null_space: !SimpleNullSpace {damping: 4}`)",
}
#: Keys of the schema before each slot was one tagged key: config -> {key: what replaced it}.
OLD_KEYS = {"Rmfc": _NEW}
