"""The controller section: its kinds, and for RMFC the block of each slot, chosen by tag.

Each slot's config is a tagged union: ``estimator: !LoadMatched {ratio: 0.14}``;
untagged, the first member (the paper's block). A config lives in the module of the
block it builds (``block``, the LeafSystem; ``build``, its factory) and carries its own
parameters with their units and bounds; a kind is registered by its name in its slot's
Union below. Values the paper leaves open carry this software's defaults and are marked
*open*.
"""

import dataclasses
from typing import ClassVar, Union, get_args

from rmfc.schema import param, section
from rmfc.systems.extensions.null_space_posture import DynamicNullSpace, NoNullSpace, SimpleNullSpace
from rmfc.systems.robust.delay_tolerant_estimator import DelayTolerant
from rmfc.systems.robust.load_matched_estimator import LoadMatched
from rmfc.systems.robust.mass_centre_pid_servo import Pid
from rmfc.systems.robust.sensor_tare import AtRest, NoTare, Weigh
from rmfc.systems.stages.force_convergent_estimator import ForceConvergent
from rmfc.systems.stages.mass_centre_servo import CappedZeta, DampingConfig, PaperZeta, Pd, UnitDamping  # noqa: F401
from rmfc.systems.stages.wrist_wrench_feedforward import Feedforward, NoEstimator

INCH = 0.0254
MAX_MASS = 1000.0  # kg
MAX_LENGTH = 10.0  # m, of an offset on the hand (payload, control point)
MAX_PERIOD = 1.0  # s, of the sensor and the servo


def _offset(default, doc):
    return param(default, doc, "m", -MAX_LENGTH, MAX_LENGTH, size=3)


# --- each slot's kinds: the first is the paper's (or none), what an untagged key means ---

ServoConfig = Union[Pd, Pid]
EstimatorConfig = Union[ForceConvergent, LoadMatched, DelayTolerant, Feedforward, NoEstimator]
TareConfig = Union[NoTare, AtRest, Weigh]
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
    # Each slot's kinds are its Union's members (docs/scenario.md lists their tags).
    servo: ServoConfig = section(Pd, "stage 2, the servo; untagged, the paper's !Pd")
    estimator: EstimatorConfig = section(ForceConvergent, "stage 4, the estimator; untagged, the paper's !ForceConvergent")
    tare: TareConfig = section(NoTare, "the sensor_tare slot; untagged, none (the paper's)")
    null_space: NullSpaceConfig = section(NoNullSpace, "redundancy (n > 6), added to J^T's torques; untagged, none (the paper's)")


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
#: Keys the schema had before, config -> {key: what replaced it}: before each slot was one
#: tagged key, and before the path's watch moved from the robot to the controller.
OLD_KEYS = {
    "Rmfc": _NEW,
    "ReflexConfig": {"max_path_error": "guard.max_path_error: the controller (rmfc control) watches its path"},
}
