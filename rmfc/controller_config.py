"""The controller section: its kinds, and for RMFC the block of each slot, chosen by tag;
and the tables of the choices a scenario names by a string.

One pattern for every choice: a kind is a class in the module of its block, which builds
it (``block``, the LeafSystem; ``build``, its factory) and carries its own parameters with
their units and bounds, and it is registered by its name in one table below: a slot's
Union (``estimator: !LoadMatched {ratio: 0.14}``; untagged, the first member, the
paper's block), ``ControllerConfig`` (the controller's kind, whose ``build`` makes its
Diagram), ``SENSOR_MODELS`` and ``PAYLOAD_SOURCES`` (keys that stay strings, as the files
have them). The contact task's Union is ``rmfc.contact_config.ContactConfig``. The schema
page, the loader, the overrides and the messages read these tables, and nothing else lists
their members. Values the paper leaves open carry this software's defaults and are marked
*open*.
"""

import dataclasses
from typing import ClassVar, Union, get_args

from rmfc.controller_common import (  # noqa: F401 (what every kind has, re-exported)
    INCH,
    MAX_LENGTH,
    MAX_MASS,
    MAX_PERIOD,
    ControllerCommon,
    LoadErrorConfig,
)
from rmfc.schema import param, section
from rmfc.systems.baselines.hybrid_operational_space_controller import Osc
from rmfc.systems.baselines.jacobian_transpose_pd import JtGravity
from rmfc.systems.baselines.joint_reference_ik import JointInverseDynamics
from rmfc.systems.extensions.null_space_posture import DynamicNullSpace, NoNullSpace, SimpleNullSpace
from rmfc.systems.extensions.online_payload_estimator import Online
from rmfc.systems.robust.delay_tolerant_estimator import DelayTolerant
from rmfc.systems.robust.load_matched_estimator import LoadMatched
from rmfc.systems.robust.mass_centre_pid_servo import Pid
from rmfc.systems.robust.sensor_tare import AtRest, NoTare, Weigh
from rmfc.systems.sensors.paper_wrist_sensor import Paper
from rmfc.systems.sensors.physical_wrist_sensor import Physical
from rmfc.systems.stages.force_convergent_estimator import ForceConvergent
from rmfc.systems.stages.mass_centre_servo import CappedZeta, DampingConfig, PaperZeta, Pd, UnitDamping  # noqa: F401
from rmfc.systems.stages.wrist_wrench_feedforward import Feedforward, NoEstimator


# --- each slot's kinds: the first is the paper's (or none), what an untagged key means ---

ServoConfig = Union[Pd, Pid]
EstimatorConfig = Union[ForceConvergent, LoadMatched, DelayTolerant, Feedforward, NoEstimator]
TareConfig = Union[NoTare, AtRest, Weigh]
NullSpaceConfig = Union[NoNullSpace, SimpleNullSpace, DynamicNullSpace]

#: slot -> the tagged union of its configs.
SLOT_CONFIGS = {"servo": ServoConfig, "estimator": EstimatorConfig, "tare": TareConfig, "null_space": NullSpaceConfig}


def tags(union) -> str:
    """``!A | !B | ...``: the tags of a Union's members, in its order (for messages)."""
    return " | ".join(f"!{member.__name__}" for member in get_args(union))


# --- the controller kinds -----------------------------------------------------------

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

    def model_knowledge(self, contact) -> str:
        return "load only (mass, centre of mass, inertia beyond the sensor) + arm kinematics"

    def build(self, kit):
        """The stage Diagram (``MakeRmfcController``) or, for ``controller_tick: fused``,
        the fused tick, each slot's block from its config (``kit``: a ``ControllerKit``)."""
        return kit.rmfc()


#: The controller section: one of the kinds, chosen by its YAML tag (untagged: Rmfc). A
#: kind is a config in the module of its block (``rmfc.controller_common``).
ControllerConfig = Union[Rmfc, Osc, JtGravity, JointInverseDynamics]

#: controller.kind -> its config class.
CONTROLLER_KINDS = {kind.kind: kind for kind in get_args(ControllerConfig)}


# --- the choices a scenario names by a string ---------------------------------------
# ``sensor.model: physical`` and ``payload.source: online`` stay strings, as the files
# have them; each name is a class in the module of its block (``name``, ``doc``, and what
# it builds), and the table below is the one list: its keys are the key's choices.

class Configured:
    """``payload.source: configured``: the payload section, through controller.load_error."""

    name: ClassVar[str] = "configured"
    doc: ClassVar[str] = "this section, through controller.load_error"
    identifies: ClassVar[bool] = False  # whether it finds the load before the run

    def identify(self, kit):
        return None  # the model's load

    def build(self, model):
        return None  # nothing beside the stages


class Identified:
    """``payload.source: identified``: static poses on the simulated arm before the run
    (``rmfc.diagrams.IdentifiedLoad``), the controller built from their result."""

    name: ClassVar[str] = "identified"
    doc: ClassVar[str] = "static poses before the run"
    identifies: ClassVar[bool] = True

    def identify(self, kit):
        """The identified load (``kit.identified_load()``), which the stages are built with."""
        return kit.identified_load()

    def build(self, model):
        return None


def by_name(*choices) -> dict:
    """name -> class, of classes that a string key names."""
    return {choice.name: choice for choice in choices}


def choices_doc(table: dict) -> str:
    """``a (its doc) | b (its doc)``: a string key's choices, for its field's doc."""
    return " | ".join(f"{name} ({choice.doc})" for name, choice in table.items())


#: sensor.model -> the wrist-sensor model (``build``: the sensor and the plant output it reads).
SENSOR_MODELS = by_name(Physical, Paper)
#: payload.source -> what RMFC uses as the load (``identify``: a load found before the run;
#: ``build``: a block beside the stages).
PAYLOAD_SOURCES = by_name(Configured, Identified, Online)

_NEW = {  # "controller.<key>" of the schema before each slot was chosen by one tag
    "estimator": f"controller.estimator: {tags(EstimatorConfig)} (e.g. `estimator: !Feedforward {{}}`)",
    "damping": f"controller.servo.damping: {tags(DampingConfig)} (e.g. `servo: !Pd {{damping: !UnitDamping {{}}}}`)",
    "zeta_max": "controller.servo.damping.zeta_max (`servo: !Pd {damping: !CappedZeta {zeta_max: 20}}`)",
    "loop_gain": "controller.estimator: !LoadMatched {ratio: 0.14} for load_matched, !ForceConvergent {} (the default) for fixed",
    "loop_gain_ratio": "controller.estimator.ratio (`estimator: !LoadMatched {ratio: 0.14}`)",
    "skip_stale": "controller.estimator.skip_stale (`estimator: !LoadMatched {skip_stale: true}`)",
    "add_gain": "controller.estimator.add_gain (`estimator: !ForceConvergent {add_gain: 1.0}`; min_gain for !LoadMatched)",
    "tare": f"controller.tare: {tags(TareConfig)} (e.g. `tare: !Weigh {{samples: 100}}`)",
    "tare_samples": "controller.tare.samples (`tare: !AtRest {samples: 100}`)",
    "servo": f"controller.servo: {tags(ServoConfig)} (e.g. `servo: !Pid {{integral_time: 0.5}}`)",
    "integral_time": "controller.servo.integral_time (`servo: !Pid {integral_time: 0.5}`)",
    "integral_scaling": "controller.servo.integral_scaling (`servo: !Pid {integral_scaling: payload_share}`)",
    "integral_limit": "controller.servo.integral_limit (`servo: !Pid {integral_limit: [200, 5]}`)",
    "null_space": f"controller.null_space: {tags(NullSpaceConfig)}",
    "null_space_stiffness": "controller.null_space.stiffness (`null_space: !SimpleNullSpace {stiffness: 20}`)",
    "null_space_damping": "controller.null_space.damping (`null_space: !SimpleNullSpace {damping: 4}`)",
}
#: Keys the schema had before, config -> {key: what replaced it}: before each slot was one
#: tagged key, and before the path's watch moved from the robot to the controller.
OLD_KEYS = {
    "Rmfc": _NEW,
    "ReflexConfig": {"max_path_error": "guard.max_path_error: the controller (rmfc control) watches its path"},
}
