"""The scenario: every parameter of a run, as typed dataclasses loaded strictly from YAML.

The defaults are the paper's scenario (docs/algorithm.md, section 10); values the paper
leaves open carry this software's defaults (section 11) and are marked *open* in the
field comments.
``scenarios/paper.yaml`` is the same scenario written out with comments.
"""

import copy
import dataclasses
import math
from pathlib import Path
from typing import ClassVar, Union, get_args, get_origin

import numpy as np
import yaml
from pydrake.common.yaml import yaml_load_typed
from pydrake.math import RigidTransform, RotationMatrix

from rmfc.scenarios import shipped, shipped_names

INCH = 0.0254
MAX_DELAY_TICKS = 1000  # delays.*: a second at the paper's dS


class ScenarioError(ValueError):
    """Bad input, with the place it was found (file, key or set point) in the message."""


@dataclasses.dataclass
class SetPoint:
    """A pose of the control point C in W, as the seed prints it."""

    name: str = ""
    # Three rows [n_i, o_i, a_i, p_i] of the homogeneous matrix: rotation columns n, o, a
    # and the position p (in trajectory.length_unit).
    rows: list[list[float]] = dataclasses.field(default_factory=list)


def _paper_set_points() -> list[SetPoint]:
    up = [[0, 1, 0, 30], [0.6, 0, 0.8, 10], [0.8, 0, -0.6, 0]]
    down = [[0, 1, 0, 30], [0.8, 0, -0.6, -10], [-0.6, 0, -0.8, 0]]

    def at(rows, z):
        return [list(rows[0]), list(rows[1]), rows[2][:3] + [z]]

    # POSC3 takes POSC4's rotation: the seed's printed POSC3 is not a rotation.
    return [
        SetPoint("POSC1", at(up, 2)),
        SetPoint("POSC2", at(up, 4)),
        SetPoint("POSC3", at(down, 4)),
        SetPoint("POSC4", at(down, 2)),
    ]


@dataclasses.dataclass
class TrajectoryConfig:
    set_points: list[SetPoint] = dataclasses.field(default_factory=_paper_set_points)
    length_unit: str = "inch"  # unit of the set points' positions: inch | m
    segment_time: float = 1.0  # T, s, per segment (open)
    transition_time: float = 0.2  # tau, s, half-width of each transition (open)
    settle_time: float = 1.5  # s after the motion; "final" error is taken at its end (open)


@dataclasses.dataclass
class PayloadConfig:
    """The object held beyond the hand: a solid cube (seed: 4 x 4 x 4 inch)."""

    mass: float = 0.0  # kg; 0 means no load (the hand alone)
    edge: float = 4 * INCH  # m, cube edge
    p_SP: list[float] = dataclasses.field(
        default_factory=lambda: [0.0, 0.0, 0.06 + 2 * INCH]
    )  # m, cube centre in the sensor frame S (on the flange axis, against the hand)
    rpy_SP: list[float] = dataclasses.field(default_factory=lambda: [0.0, 0.0, 0.0])  # rad
    # kg m^2, principal moments about the cube's centre along its axes; empty = solid cube
    inertia: list[float] = dataclasses.field(default_factory=list)
    # What the RMFC controller uses as the load: configured (this section, through
    # controller.load_error) | identified (static poses before the run) | online (RLS).
    source: str = "configured"


@dataclasses.dataclass
class LoadErrorConfig:
    """How wrongly the controller knows the payload (the hand it knows exactly).

    The simulated plant keeps the true payload; every controller uses the wrong one.
    """

    mass_factor: float = 1.0  # controller's payload mass = factor x the true one
    com_offset: list[float] = dataclasses.field(default_factory=lambda: [0.0, 0.0, 0.0])  # m, in S
    inertia_factor: float = 1.0  # controller's principal moments = factor x true ones


@dataclasses.dataclass
class ControllerCommon:
    """What every controller kind has: its servo period, gain, payload belief and C."""

    servo_period: float = 2e-3  # s (open)
    # rad/s, servo natural frequency (open). The 20 the paper's authors suggest leaves
    # the no-load case unstable: with zeta = 42.5 the velocity loop's Kv dt =
    # 2 zeta wn dt = 3.4 > 2. 10 gives Kv dt = 1.7 for the lightest load
    # (docs/algorithm.md, "Stability notes").
    wn: float = 10.0
    load_error: LoadErrorConfig = dataclasses.field(default_factory=LoadErrorConfig)
    p_SC: list[float] = dataclasses.field(
        default_factory=lambda: [INCH, INCH, 0.1616]
    )  # m, control point C in S = E, with E's orientation


@dataclasses.dataclass
class Rmfc(ControllerCommon):
    """Resolved motion force control (YAML tag ``!Rmfc``, the default)."""

    kind: ClassVar[str] = "rmfc"
    N: int = 2  # force-convergent compare-add steps per servo period, 1..servo/sensor
    m_g: float = 0.0  # kg, drives' reflected mass in zeta = (m_a + m_e)/m_e (open)
    add_gain: float = 1.0  # gain on the compare-add step (not in the seed)
    # Ablations of single stages:
    estimator: str = "force_convergent"  # force_convergent | delay_tolerant (against the wrench in flight) | feedforward (F_mw + F_gw) | none (F_mw)
    damping: str = "paper_zeta"  # paper_zeta: zeta = (m_a + m_e)/m_e | unit: zeta = 1 | capped_zeta
    # Robustness (docs/algorithm.md, sections 14-17); all off by default (the paper's scheme):
    zeta_max: float = 20.0  # capped_zeta: zeta = min((m_a + m_e)/m_e, zeta_max)
    loop_gain: str = "fixed"  # fixed: g = add_gain | load_matched: g = max(add_gain, loop_gain_ratio zeta_paper)
    loop_gain_ratio: float = 0.14  # load_matched: g s_hat per step, s_hat = m_e/(m_a + m_e)
    skip_stale: bool = False  # load_matched: skip a compare-add on a held (lost) sensor sample
    # none | at_rest: offset = reading - F_gw, averaged over the start (impulse-corrected),
    # held | weigh: at_rest, and the mass m_e from the same readings feeds stages 3 and 4
    tare: str = "none"
    tare_samples: int = 100  # sensor ticks averaged by the tare, from t = 0
    servo: str = "pd"  # pd (the paper's) | pid: plus Ki z, z the clamped integral of X_me
    integral_time: float = 0.5  # s, Ti of the pid servo: Ki = Kp / Ti
    integral_scaling: str = "full"  # full | payload_share: Ki times (m_e - m_hand)/m_e
    integral_limit: list[float] = dataclasses.field(
        default_factory=lambda: [200.0, 5.0]
    )  # rad/s^2, m/s^2: anti-windup bound on |Ki z| per axis [rotational, translational]
    # Redundancy (n > 6): a posture + damping term projected into the null space of J_S.
    null_space: str = "none"  # none | simple (I - J^+ J) | dynamic (dynamically consistent)
    null_space_stiffness: float = 20.0  # N m/rad towards the start posture
    null_space_damping: float = 4.0  # N m s/rad


@dataclasses.dataclass
class Osc(ControllerCommon):
    """Baseline: Khatib's operational-space controller on the full model (``!Osc``)."""

    kind: ClassVar[str] = "osc"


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


@dataclasses.dataclass
class SensorConfig:
    model: str = "physical"  # physical (plant reaction wrench) | paper (seed eq. 20)
    period: float = 1e-3  # s, dS, sample period of encoders and wrist sensor
    # Faults, all off by default. Six numbers each, in [moment; force] order, in S.
    noise_sigma: list[float] = dataclasses.field(default_factory=list)  # N m, N; white
    bias: list[float] = dataclasses.field(default_factory=list)  # N m, N; constant
    saturation: list[float] = dataclasses.field(default_factory=list)  # N m, N; |reading| cap
    dropout_probability: float = 0.0  # a sample is lost (the last one held) with this p
    seed: int = 0  # of the noise and dropout draws


@dataclasses.dataclass
class PlantConfig:
    model: str = "package://rmfc/stanford_arm.urdf"  # URDF or SDFormat, URL or path
    base_frame: str = "base"  # welded to the world, which is the task frame W
    # [x, y, z, roll, pitch, yaw] (m, rad) of base_frame in W; empty = identity
    base_pose: list[float] = dataclasses.field(default_factory=list)
    # The joints the controllers drive (URDF): each gets an actuator with the URDF's
    # effort limit if it has no <transmission>; every other moving joint (a gripper's
    # fingers) is welded at position 0. Empty = every moving joint, each with a transmission.
    actuated_joints: list[str] = dataclasses.field(default_factory=list)
    hand_body: str = "hand"  # welded beyond the sensor; its body frame is the sensor frame S
    hand_model: str = ""  # a model file holding hand_body (URL or path); empty = plant.model
    # The link the wrist sensor mounts on: the station welds hand_body to it at
    # sensor_pose, and that weld is the sensor. Empty = hand_body's own weld to its
    # parent link is the sensor (as in the shipped Stanford arm).
    sensor_link: str = ""
    # [x, y, z, roll, pitch, yaw] (m, rad) of S in sensor_link's frame (with sensor_link)
    sensor_pose: list[float] = dataclasses.field(default_factory=list)
    # N m (N for prismatic joints) per actuator; empty = the model's effort limits
    torque_limits: list[float] = dataclasses.field(default_factory=list)
    time_step: float = 2.5e-4  # s, the MultibodyPlant's discrete step
    initial_q: list[float] = dataclasses.field(
        default_factory=lambda: [-0.35, 1.75, 0.74, -0.70, -1.75, -1.90]
    )  # rad (m for joint 3): IK guess for the first set point; picks the arm's branch
    # (shoulder right, wrist bent -100 deg: all four set points on one branch)


@dataclasses.dataclass
class MonitorConfig:
    """Stops a run that diverges (exit code 3 from the CLI)."""

    max_position_error: float = 0.1  # m, control point against its desired position
    max_joint_velocity: float = 10.0  # rad/s (m/s for prismatic joints)


@dataclasses.dataclass
class ReflexConfig:
    """What the robot's driver (``rmfc robot``) stops the arm at, as real drivers do:
    a stop holds the arm where it was and stays until the robot is restarted."""

    max_path_error: float = 0.02  # m, control point from its path (the stop then keeps it within 25 mm)
    max_joint_velocity: float = 3.0  # rad/s (m/s for prismatic joints)
    max_torque_rate: float = 1e4  # N m/s (N/s): a fresh command's jump from the torque applied, per tick
    max_force: float = 400.0  # N, |force| the wrist sensor reads (its range)
    max_moment: float = 60.0  # N m, |moment| the wrist sensor reads (its range)
    hold_time: float = 0.05  # s without a fresh command: the hold becomes a stop


@dataclasses.dataclass
class DelayConfig:
    """A link's delays in one process, in whole sensor ticks (dS), all 0 (none) by
    default: what a network between the station and the controller adds."""

    actuation_ticks: int = 0  # the controller's torques reach the plant this late
    state_ticks: int = 0  # the encoders' samples (and the torques reported with them) reach the controller this late
    wrench_ticks: int = 0  # the wrist sensor's samples reach the controller this late


@dataclasses.dataclass
class Scenario:
    name: str = "paper"
    plant: PlantConfig = dataclasses.field(default_factory=PlantConfig)
    trajectory: TrajectoryConfig = dataclasses.field(default_factory=TrajectoryConfig)
    payload: PayloadConfig = dataclasses.field(default_factory=PayloadConfig)
    controller: ControllerConfig = dataclasses.field(default_factory=Rmfc)
    sensor: SensorConfig = dataclasses.field(default_factory=SensorConfig)
    monitor: MonitorConfig = dataclasses.field(default_factory=MonitorConfig)
    delays: DelayConfig = dataclasses.field(default_factory=DelayConfig)
    reflexes: ReflexConfig = dataclasses.field(default_factory=ReflexConfig)

    def with_(self, **overrides) -> "Scenario":
        """A deep copy with dotted-path overrides, e.g. ``{"controller.N": 1}``.

        ``controller.kind`` switches the controller to that kind's config, keeping the
        fields every kind has; apply it before the kind's own keys. The caller's
        scenario is never changed.
        """
        result = copy.deepcopy(self)
        for path, value in overrides.items():
            if path == "controller.kind":
                result.controller = _switch_kind(result.controller, value)
                continue
            *parents, leaf = path.split(".")
            node = result
            for key in parents:
                node = getattr(node, key, None) if dataclasses.is_dataclass(node) else None
            fields = {f.name: f.type for f in dataclasses.fields(node)} if dataclasses.is_dataclass(node) else {}
            if leaf not in fields:
                raise ScenarioError(f"override {path}: no such key{_kind_note(result, parents)}")
            kind = fields[leaf]
            if dataclasses.is_dataclass(kind) or get_origin(kind) is Union:
                raise ScenarioError(f"override {path}: a section; override its keys ({path}.<key>)")
            _check_value(value, kind, f"override {path}")
            setattr(node, leaf, float(value) if kind is float else copy.deepcopy(value))
        return result


def _kind_note(scenario: "Scenario", parents) -> str:
    return f" for controller kind {scenario.controller.kind}" if parents == ["controller"] else ""


def _switch_kind(controller, kind):
    """``controller`` as a config of ``kind``, with the fields every kind shares."""
    if kind not in CONTROLLER_KINDS:
        raise ScenarioError(f"override controller.kind: {kind!r} is not one of {', '.join(CONTROLLER_KINDS)}")
    target = CONTROLLER_KINDS[kind]
    if isinstance(controller, target):
        return controller
    default, kept = type(controller)(), {f.name for f in dataclasses.fields(target)}
    dropped = [
        f.name for f in dataclasses.fields(controller)
        if f.name not in kept and getattr(controller, f.name) != getattr(default, f.name)
    ]
    if dropped:
        raise ScenarioError(
            f"override controller.kind: {kind} has no {dropped[0]} (set for {controller.kind})"
        )
    common = {f.name: getattr(controller, f.name) for f in dataclasses.fields(ControllerCommon)}
    return target(**common)


def scenario_record(scenario: Scenario) -> dict:
    """The scenario as plain data (JSON-ready), the controller's kind included."""
    record = dataclasses.asdict(scenario)
    record["controller"] = {"kind": scenario.controller.kind, **record["controller"]}
    return record


def resolve_file(filename: Union[str, Path], sweep: bool = False) -> Path:
    """``filename`` if it is a file, else the shipped scenario (or sweep) of that name."""
    path = Path(filename)
    if path.is_file():
        return path
    found = shipped(str(filename), sweep)
    if found is None:
        what = "sweep" if sweep else "scenario"
        raise ScenarioError(
            f"{filename}: no such file, nor a shipped {what} ({', '.join(shipped_names(sweep))})"
        )
    return found


def load_scenario(filename: Union[str, Path]) -> Scenario:
    """Loads and validates a scenario file, or a shipped scenario by name (``paper``).

    Unknown keys and wrong types are errors that name the key.
    """
    filename = resolve_file(filename)
    scenario = load_typed(filename, Scenario)
    for key in ("model", "hand_model"):
        model = getattr(scenario.plant, key)
        if model and "://" not in model:
            # A model file given by path is relative to the scenario that names it.
            path = filename.parent / model
            if not path.is_file():
                raise ScenarioError(f"{filename}: plant.{key}: {model}: no such file")
            setattr(scenario.plant, key, str(path.resolve()))
    validate(scenario, where=str(filename))
    return scenario


def load_typed(filename: Path, schema):
    """A YAML file read as ``schema`` (a dataclass), strictly: unknown keys, wrong types
    and bad YAML are ScenarioErrors that name the file and the key."""
    try:
        _check_keys(read_yaml(filename) or {}, schema, "")
        return yaml_load_typed(schema=schema, filename=str(filename))
    except ScenarioError as e:
        raise ScenarioError(f"{filename}: {e}") from None
    except Exception as e:  # pydrake raises RuntimeError; PyYAML its own errors
        message = " ".join(str(e).split()) or type(e).__name__
        raise ScenarioError(f"{filename}: {message}") from None


_SCALARS = (int, float, str, bool)


def _is_a(value, kind) -> bool:
    if kind is float:  # YAML writes 1 for 1.0
        return isinstance(value, (int, float)) and not isinstance(value, bool)
    return isinstance(value, kind) and (kind is bool or not isinstance(value, bool))


@dataclasses.dataclass
class _Tagged:
    """A YAML value with a ``!Tag`` (Drake's loader picks a Union's member by it)."""

    tag: str
    value: object


class _TaggedLoader(yaml.SafeLoader):
    """PyYAML's safe loader, keeping ``!Tag`` values instead of refusing them, and
    refusing a key given twice in one mapping (PyYAML and Drake keep the last)."""

    def construct_mapping(self, node, deep=False):
        lines = {}
        for key_node, _ in node.value:
            key = self.construct_object(key_node, deep=True)
            line = key_node.start_mark.line + 1
            if key in lines:
                raise ScenarioError(f"{key}: duplicate key (lines {lines[key]} and {line})")
            lines[key] = line
        return super().construct_mapping(node, deep)


def read_yaml(filename: Path):
    """A YAML file's data, ``!Tag`` values kept; ScenarioError for a duplicate key or bad YAML."""
    try:
        return yaml.load(filename.read_text(), Loader=_TaggedLoader)
    except yaml.YAMLError as e:
        raise ScenarioError(" ".join(str(e).split())) from None


def _construct_tagged(loader, suffix, node):
    if isinstance(node, yaml.MappingNode):
        return _Tagged(suffix, loader.construct_mapping(node, deep=True))
    if isinstance(node, yaml.SequenceNode):
        return _Tagged(suffix, loader.construct_sequence(node, deep=True))
    return _Tagged(suffix, loader.construct_scalar(node))


_TaggedLoader.add_multi_constructor("!", _construct_tagged)


def _union_member(value, kind, where: str):
    """(the member of Union ``kind`` that ``value`` selects, the untagged value)."""
    members = get_args(kind)
    if not isinstance(value, _Tagged):
        return members[0], value
    by_name = {member.__name__: member for member in members}
    if value.tag not in by_name:
        tags = ", ".join(f"!{name}" for name in by_name)
        raise ScenarioError(f"{where}: !{value.tag} is not one of {tags}")
    return by_name[value.tag], value.value


def _check_keys(data, schema, path: str) -> None:
    """Rejects keys that ``schema`` (a dataclass) lacks and values of the wrong type,
    naming the dotted path.

    pydrake's loader refuses them too, but without saying which key.
    """
    if isinstance(data, _Tagged):
        raise ScenarioError(f"{path or 'top level'}: a tag (!{data.tag}) is not allowed here")
    if not isinstance(data, dict):
        raise ScenarioError(f"{path or 'top level'}: expected a mapping, got {data!r}")
    fields = {f.name: f.type for f in dataclasses.fields(schema)}
    for key, value in data.items():
        where = f"{path}.{key}" if path else str(key)
        if key not in fields:
            known = ", ".join(fields)
            raise ScenarioError(f"{where}: unknown key for {schema.__name__} (known: {known})")
        _check_value(value, fields[key], where)


def _check_value(value, kind, where: str) -> None:
    if get_origin(kind) is Union and all(dataclasses.is_dataclass(m) for m in get_args(kind)):
        kind, value = _union_member(value, kind, where)
    if kind in _SCALARS:
        if not _is_a(value, kind):
            raise ScenarioError(f"{where}: expected {kind.__name__}, got {value!r}")
    elif dataclasses.is_dataclass(kind):
        _check_keys(value, kind, where)
    elif get_origin(kind) is list:
        if not isinstance(value, list):
            raise ScenarioError(f"{where}: expected a list, got {value!r}")
        for i, item in enumerate(value):
            _check_value(item, get_args(kind)[0], f"{where}[{i}]")


def set_point_pose(scenario: Scenario, index: int) -> RigidTransform:
    """The validated pose X_WC of one set point, in metres."""
    point = scenario.trajectory.set_points[index]
    rows = np.asarray(point.rows, dtype=float)
    scale = INCH if scenario.trajectory.length_unit == "inch" else 1.0
    return RigidTransform(RotationMatrix(rows[:, :3]), scale * rows[:, 3])


def set_point_poses(scenario: Scenario) -> list[RigidTransform]:
    return [set_point_pose(scenario, i) for i in range(len(scenario.trajectory.set_points))]


# The blocks a scenario can choose; diagrams/ has one constructor each.
CHOICES = {
    "controller.kind": tuple(CONTROLLER_KINDS),
    "controller.estimator": ("force_convergent", "delay_tolerant", "feedforward", "none"),
    "controller.damping": ("paper_zeta", "unit", "capped_zeta"),
    "controller.loop_gain": ("fixed", "load_matched"),
    "controller.tare": ("none", "at_rest", "weigh"),
    "controller.servo": ("pd", "pid"),
    "controller.integral_scaling": ("full", "payload_share"),
    "controller.null_space": ("none", "simple", "dynamic"),
    "sensor.model": ("physical", "paper"),
    "trajectory.length_unit": ("inch", "m"),
    "payload.source": ("configured", "identified", "online"),
}


# Bounds that keep a run finite (the path check samples every 10 ms) and the models
# physical; far beyond any arm's scale.
MAX_SEGMENT_TIME = 600.0  # s
MAX_SETTLE_TIME = 3600.0  # s
MAX_LENGTH = 10.0  # m, of an offset on the hand (payload, control point)
MAX_POSITION = 1000.0  # of a set point, in trajectory.length_unit
MAX_MASS = 1000.0  # kg
MAX_PERIOD = 1.0  # s, of the sensor and the servo
MIN_TIME_STEP = 1e-6  # s


class _Checker:
    """Raises ScenarioError("<where>: <key>: <what>") on the first failed check."""

    def __init__(self, where: str):
        self.where = where

    def __call__(self, condition: bool, key: str, what: str) -> None:
        if not condition:
            raise ScenarioError(f"{self.where}: {key}: {what}")

    def choice(self, value: str, key: str) -> None:
        self(value in CHOICES[key], key, f"{value!r} is not one of {', '.join(CHOICES[key])}")

    def within(self, value: float, low: float, high: float, key: str, unit: str = "") -> None:
        self(low <= value <= high, key, f"must be in [{low:g}, {high:g}]{unit}, got {value:g}")

    def offset(self, values, key: str) -> None:
        """A 3-vector on the hand (m), within MAX_LENGTH."""
        self.sized(values, 3, key)
        self(max(map(abs, values)) <= MAX_LENGTH, key, f"beyond {MAX_LENGTH:g} m")

    def sized(self, values, n: int, key: str, optional: bool = False) -> None:
        ok = len(values) == n or (optional and not values)
        self(ok, key, f"needs {n} numbers{' or none' if optional else ''}, got {len(values)}")


def _is_multiple(big: float, small: float) -> bool:
    if not (small > 0 and big > 0):
        return False
    ratio = big / small
    return math.isfinite(ratio) and abs(ratio - round(ratio)) < 1e-9 and round(ratio) >= 1


def _validate_set_point(point: SetPoint, key: str, check: _Checker) -> None:
    check(bool(point.rows), f"{key}.rows", "missing required field")
    lengths = [len(row) for row in point.rows]
    check(lengths == [4, 4, 4], key, f"needs 3 rows of 4 numbers, got rows of {lengths}")
    rows = np.asarray(point.rows, dtype=float)
    R = rows[:, :3]
    check(bool(np.all(np.abs(rows[:, 3]) <= MAX_POSITION)), key, f"position beyond {MAX_POSITION:g} (length_unit)")
    off = np.max(np.abs(R @ R.T - np.eye(3)))
    det = np.linalg.det(R)
    check(
        off < 1e-6 and det > 0,
        key,
        f"rotation is not a rotation (max |R R^T - I| = {off:.3g}, det = {det:.3g})",
    )


def _validate_trajectory(traj: TrajectoryConfig, check: _Checker) -> None:
    check.choice(traj.length_unit, "trajectory.length_unit")
    check(len(traj.set_points) >= 2, "trajectory.set_points", "needs at least 2")
    for i, point in enumerate(traj.set_points):
        check(bool(point.name), f"trajectory.set_points[{i}].name", "missing required field")
        _validate_set_point(point, f"trajectory.set_points[{i}] ({point.name})", check)
    check(traj.transition_time > 0, "trajectory.transition_time", "must be > 0")
    check.within(traj.segment_time, 0, MAX_SEGMENT_TIME, "trajectory.segment_time", " s")
    check.within(traj.settle_time, 0, MAX_SETTLE_TIME, "trajectory.settle_time", " s")
    check(
        traj.segment_time >= 2 * traj.transition_time,
        "trajectory.segment_time",
        f"{traj.segment_time} s is shorter than twice the transition time "
        f"({traj.transition_time} s)",
    )


def _validate_payload(payload: PayloadConfig, check: _Checker) -> None:
    check.within(payload.mass, 0, MAX_MASS, "payload.mass", " kg (0: no load)")
    check.choice(payload.source, "payload.source")
    check(0 < payload.edge <= MAX_LENGTH, "payload.edge", f"must be in (0, {MAX_LENGTH:g}] m, got {payload.edge}")
    check.offset(payload.p_SP, "payload.p_SP")
    check.sized(payload.rpy_SP, 3, "payload.rpy_SP")
    check.sized(payload.inertia, 3, "payload.inertia", optional=True)
    if payload.inertia:
        check(payload.mass > 0, "payload.inertia", "given for a payload of mass 0")
        I = sorted(payload.inertia)
        check(
            I[0] > 0 and I[0] + I[1] >= I[2],
            "payload.inertia",
            f"{payload.inertia} is not physically valid (needs positive moments with "
            "each at most the sum of the other two)",
        )


def _validate_controller(ctrl: ControllerConfig, sensor: SensorConfig, check: _Checker) -> None:
    check.offset(ctrl.p_SC, "controller.p_SC")
    check(0 < ctrl.wn <= 1e4, "controller.wn", f"must be in (0, 1e4] rad/s, got {ctrl.wn}")
    check.within(ctrl.servo_period, 0, MAX_PERIOD, "controller.servo_period", " s")
    check(
        _is_multiple(ctrl.servo_period, sensor.period),
        "controller.servo_period",
        f"{ctrl.servo_period} s is not a multiple of sensor.period ({sensor.period} s)",
    )
    error = ctrl.load_error
    check(0 < error.mass_factor <= 100, "controller.load_error.mass_factor", "must be in (0, 100]")
    check(0 < error.inertia_factor <= 100, "controller.load_error.inertia_factor", "must be in (0, 100]")
    check.offset(error.com_offset, "controller.load_error.com_offset")
    if isinstance(ctrl, Rmfc):
        _validate_rmfc(ctrl, sensor, check)


def _validate_rmfc(ctrl: Rmfc, sensor: SensorConfig, check: _Checker) -> None:
    for key in ("controller.estimator", "controller.damping", "controller.null_space",
                "controller.loop_gain", "controller.tare", "controller.servo",
                "controller.integral_scaling"):
        check.choice(getattr(ctrl, key.split(".")[1]), key)
    check.within(ctrl.zeta_max, 1, 1e3, "controller.zeta_max")
    check(0 < ctrl.loop_gain_ratio <= 1, "controller.loop_gain_ratio", f"must be in (0, 1], got {ctrl.loop_gain_ratio:g}")
    check(not ctrl.skip_stale or ctrl.loop_gain == "load_matched", "controller.skip_stale", "needs controller.loop_gain load_matched")
    check.within(ctrl.tare_samples, 1, 100000, "controller.tare_samples", " sensor ticks")
    check(0 < ctrl.integral_time <= 1e3, "controller.integral_time", f"must be in (0, 1e3] s, got {ctrl.integral_time:g}")
    check.sized(ctrl.integral_limit, 2, "controller.integral_limit")
    check(
        all(0 < x <= 1e6 for x in ctrl.integral_limit), "controller.integral_limit",
        "must be in (0, 1e6] (rad/s^2, m/s^2)",
    )
    check.within(ctrl.m_g, 0, MAX_MASS, "controller.m_g", " kg")
    check.within(ctrl.null_space_stiffness, 0, 1e6, "controller.null_space_stiffness", " N m/rad")
    check.within(ctrl.null_space_damping, 0, 1e6, "controller.null_space_damping", " N m s/rad")
    check(0 < ctrl.add_gain < 2, "controller.add_gain", "must be in (0, 2)")
    steps = round(ctrl.servo_period / sensor.period)
    check(1 <= ctrl.N <= steps, "controller.N", f"must be in 1..{steps}, got {ctrl.N}")


def _validate_sensor(sensor: SensorConfig, check: _Checker) -> None:
    check.choice(sensor.model, "sensor.model")
    check(0 < sensor.period <= MAX_PERIOD, "sensor.period", f"must be in (0, {MAX_PERIOD:g}] s, got {sensor.period}")
    check(0 <= sensor.seed < 2**63, "sensor.seed", f"must be in [0, 2^63), got {sensor.seed}")
    for key in ("noise_sigma", "bias", "saturation"):
        check.sized(getattr(sensor, key), 6, f"sensor.{key}", optional=True)
    check(min(sensor.noise_sigma, default=0) >= 0, "sensor.noise_sigma", "must be >= 0")
    check(min(sensor.saturation, default=1) > 0, "sensor.saturation", "must be > 0")
    check(0 <= sensor.dropout_probability < 1, "sensor.dropout_probability", "must be in [0, 1)")


def _non_finite(node, path: str):
    """The dotted path of the first NaN or infinite number in ``node``, or None."""
    if isinstance(node, float):
        return None if math.isfinite(node) else path
    if isinstance(node, list):
        return next((p for i, x in enumerate(node) if (p := _non_finite(x, f"{path}[{i}]"))), None)
    if dataclasses.is_dataclass(node):
        return next(
            (p for f in dataclasses.fields(node)
             if (p := _non_finite(getattr(node, f.name), f"{path}.{f.name}" if path else f.name))),
            None,
        )
    return None


def _validate_mounts(plant: PlantConfig, check: _Checker) -> None:
    check.sized(plant.base_pose, 6, "plant.base_pose", optional=True)
    check.sized(plant.sensor_pose, 6, "plant.sensor_pose", optional=True)
    for key in ("base_pose", "sensor_pose"):
        check(max(map(abs, getattr(plant, key)[:3]), default=0) <= MAX_LENGTH, f"plant.{key}", f"beyond {MAX_LENGTH:g} m")
    check(bool(plant.sensor_link) or not plant.sensor_pose, "plant.sensor_pose", "given without plant.sensor_link")
    check(bool(plant.sensor_link) or not plant.hand_model, "plant.hand_model", "needs plant.sensor_link (where the hand mounts)")
    repeated = {name for name in plant.actuated_joints if plant.actuated_joints.count(name) > 1}
    check(not repeated, "plant.actuated_joints", f"{', '.join(sorted(repeated))} given twice")


def validate(scenario: Scenario, where: str = "scenario") -> None:
    """Checks what YAML types cannot express; the message names the offending key."""
    check = _Checker(where)
    bad = _non_finite(scenario, "")
    check(bad is None, str(bad), "must be a finite number")

    _validate_trajectory(scenario.trajectory, check)
    _validate_payload(scenario.payload, check)
    _validate_controller(scenario.controller, scenario.sensor, check)
    _validate_sensor(scenario.sensor, check)
    check(
        scenario.payload.source == "configured" or scenario.controller.kind == "rmfc",
        "payload.source",
        f"{scenario.payload.source} needs controller.kind rmfc (the baselines take the configured model)",
    )
    check(
        scenario.payload.source != "online" or getattr(scenario.controller, "tare", "none") != "weigh",
        "controller.tare",
        "weigh and payload.source online both set the gravity model's load; choose one",
    )
    plant = scenario.plant
    check(plant.time_step >= MIN_TIME_STEP, "plant.time_step", f"must be >= {MIN_TIME_STEP:g} s, got {plant.time_step}")
    check(
        _is_multiple(scenario.sensor.period, plant.time_step),
        "plant.time_step",
        f"{plant.time_step} s does not divide sensor.period ({scenario.sensor.period} s)",
    )
    check(min(plant.torque_limits, default=1) > 0, "plant.torque_limits", "must be > 0")
    _validate_mounts(plant, check)
    monitor = scenario.monitor
    check(monitor.max_position_error > 0, "monitor.max_position_error", "must be > 0")
    check(monitor.max_joint_velocity > 0, "monitor.max_joint_velocity", "must be > 0")
    for f in dataclasses.fields(ReflexConfig):
        check(getattr(scenario.reflexes, f.name) > 0, f"reflexes.{f.name}", "must be > 0")
    for f in dataclasses.fields(DelayConfig):
        check.within(getattr(scenario.delays, f.name), 0, MAX_DELAY_TICKS, f"delays.{f.name}", " ticks")
