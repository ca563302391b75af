"""The scenario: every parameter of a run, as typed dataclasses loaded strictly from YAML.

The defaults are the paper's scenario (docs/algorithm.md, section 10); values the paper
leaves open carry this software's defaults (section 11) and are marked *open* in the
field descriptions. Each field carries its description, unit and bounds (``param``),
which one walker checks (``rmfc.schema.check_fields``); ``validate`` adds the checks
that relate fields. ``scenarios/paper.yaml`` is the same scenario written out with
comments; ``docs/scenario.md`` is generated from these dataclasses.
"""

import copy
import math
import dataclasses
from pathlib import Path
from typing import Union

import numpy as np
from pydrake.common.yaml import yaml_load_typed
from pydrake.math import RigidTransform, RollPitchYaw, RotationMatrix

from rmfc.controller_config import (  # noqa: F401 (the controller's configs, re-exported)
    CONTROLLER_KINDS,
    INCH,
    MAX_LENGTH,
    MAX_MASS,
    MAX_PERIOD,
    OLD_KEYS,
    ControllerCommon,
    ControllerConfig,
    JointInverseDynamics,
    JtGravity,
    LoadErrorConfig,
    Osc,
    Rmfc,
)
from rmfc.contact_config import ContactConfig, NoContact, Surface
from rmfc.contact_task import ContactPlan
from rmfc.schema import (
    ScenarioError,
    Tagged,
    check_fields,
    check_keys,
    from_data,
    is_union_of_sections,
    non_finite,
    param,
    read_yaml,
    record,
    section,
)
from rmfc.scenarios import shipped, shipped_names

MAX_DELAY_TICKS = 1000  # delays.*: a second at the paper's dS
# Bounds that keep a run finite (the path check samples every 10 ms) and the models
# physical; far beyond any arm's scale.
MAX_SEGMENT_TIME = 600.0  # s
MAX_SETTLE_TIME = 3600.0  # s
MAX_POSITION = 1000.0  # of a set point, in trajectory.length_unit
MIN_TIME_STEP = 1e-6  # s


@dataclasses.dataclass
class SetPoint:
    """A pose of the control point C in W, as the paper prints it."""

    name: str = ""
    # Three rows [n_i, o_i, a_i, p_i] of the homogeneous matrix: rotation columns n, o, a
    # and the position p (in trajectory.length_unit).
    rows: list[list[float]] = dataclasses.field(default_factory=list)


def _paper_set_points() -> list[SetPoint]:
    up = [[0, 1, 0, 30], [0.6, 0, 0.8, 10], [0.8, 0, -0.6, 0]]
    down = [[0, 1, 0, 30], [0.8, 0, -0.6, -10], [-0.6, 0, -0.8, 0]]

    def at(rows, z):
        return [list(rows[0]), list(rows[1]), rows[2][:3] + [z]]

    # POSC3 takes POSC4's rotation: the paper's printed POSC3 is not a rotation.
    return [
        SetPoint("POSC1", at(up, 2)),
        SetPoint("POSC2", at(up, 4)),
        SetPoint("POSC3", at(down, 4)),
        SetPoint("POSC4", at(down, 2)),
    ]


@dataclasses.dataclass
class TrajectoryConfig:
    set_points: list[SetPoint] = dataclasses.field(default_factory=_paper_set_points)
    length_unit: str = param("inch", "unit of the set points' positions", choices=("inch", "m"))
    segment_time: float = param(1.0, "T, per segment (open)", "s", 0, MAX_SEGMENT_TIME)
    transition_time: float = param(0.2, "t_acc, half-width of each transition (open)", "s", 0, low_open=True)
    settle_time: float = param(1.5, "after the motion; the final error is taken at its end (open)", "s", 0, MAX_SETTLE_TIME)


@dataclasses.dataclass
class PayloadConfig:
    """The object held beyond the hand: a solid cube (the paper's: 4 x 4 x 4 inch)."""

    mass: float = param(0.0, "0 means no load (the hand alone)", "kg", 0, MAX_MASS)
    edge: float = param(4 * INCH, "cube edge", "m", 0, MAX_LENGTH, low_open=True)
    p_SP: list[float] = param(
        [0.0, 0.0, 0.06 + 2 * INCH], "cube centre in the sensor frame S (on the flange axis, against the hand)",
        "m", -MAX_LENGTH, MAX_LENGTH, size=3)
    rpy_SP: list[float] = param([0.0, 0.0, 0.0], "cube orientation in S", "rad", size=3)
    inertia: list[float] = param(
        [], "principal moments about the cube's centre along its axes; empty = solid cube",
        "kg m^2", size=3, optional=True)
    source: str = param(
        "configured", "what RMFC uses as the load: configured (this section, through "
        "controller.load_error) | identified (static poses before the run) | online (RLS)",
        choices=("configured", "identified", "online"))


@dataclasses.dataclass
class SensorConfig:
    model: str = param("physical", "physical (plant reaction wrench) | paper (the paper's eq. 20)", choices=("physical", "paper"))
    period: float = param(1e-3, "dS, sample period of encoders and wrist sensor", "s", 0, MAX_PERIOD, low_open=True)
    # Faults, all off by default. Six numbers each, in [moment; force] order, in S.
    noise_sigma: list[float] = param([], "white noise, [moment; force] in S", "N m, N", 0, size=6, optional=True)
    bias: list[float] = param([], "constant bias, [moment; force] in S", "N m, N", size=6, optional=True)
    saturation: list[float] = param([], "|reading| cap, [moment; force] in S", "N m, N", 0, size=6, optional=True, low_open=True)
    dropout_probability: float = param(0.0, "a sample is lost (the last one held) with this p", "", 0, 1, high_open=True)
    seed: int = param(0, "of the noise and dropout draws", "", 0, 2**63, high_open=True)


@dataclasses.dataclass
class PlantConfig:
    model: str = param("package://rmfc/stanford_arm.urdf", "URDF or SDFormat, URL or path")
    base_frame: str = param("base", "welded to the world, which is the task frame W")
    base_pose: list[float] = param([], "[x, y, z, roll, pitch, yaw] of base_frame in W; empty = identity", "m, rad", size=6, optional=True)
    actuated_joints: list[str] = param(
        [], "the joints the controllers drive (URDF): each gets an actuator with the URDF's effort "
        "limit if it has no <transmission>; every other moving joint (a gripper's fingers) is "
        "welded at 0. Empty = every moving joint, each with a transmission")
    hand_body: str = param("hand", "welded beyond the sensor; its body frame is the sensor frame S")
    hand_model: str = param("", "a model file holding hand_body (URL or path); empty = plant.model")
    sensor_link: str = param(
        "", "the link the wrist sensor mounts on: hand_body is welded to it at sensor_pose, and that "
        "weld is the sensor. Empty = hand_body's own weld to its parent link is the sensor")
    sensor_pose: list[float] = param([], "[x, y, z, roll, pitch, yaw] of S in sensor_link's frame", "m, rad", size=6, optional=True)
    torque_limits: list[float] = param([], "per actuator; empty = the model's effort limits", "N m (N)", 0, low_open=True)
    time_step: float = param(2.5e-4, "the MultibodyPlant's discrete step", "s", MIN_TIME_STEP)
    initial_q: list[float] = param(
        [-0.35, 1.75, 0.74, -0.70, -1.75, -1.90], "IK guess for the first set point; picks the "
        "arm's branch (shoulder right, wrist bent -100 deg: all four set points on one branch)", "rad (m)")


@dataclasses.dataclass
class MonitorConfig:
    """Stops a run that diverges (exit code 3 from the CLI)."""

    max_position_error: float = param(0.1, "control point against its desired position", "m", 0, low_open=True)
    max_joint_velocity: float = param(10.0, "any joint", "rad/s (m/s)", 0, low_open=True)


@dataclasses.dataclass
class ReflexConfig:
    """What the robot's driver (``rmfc robot``) stops the arm at, as a Panda does: a stop
    holds the arm where it was and stays until the robot is restarted."""

    max_joint_velocity: float = param(3.0, "any joint", "rad/s (m/s)", 0, low_open=True)
    max_torque_rate: float = param(1e4, "a fresh command's jump from the torque applied, per tick", "N m/s (N/s)", 0, low_open=True)
    max_force: float = param(400.0, "|force| the wrist sensor reads (its range)", "N", 0, low_open=True)
    max_moment: float = param(60.0, "|moment| the wrist sensor reads (its range)", "N m", 0, low_open=True)
    hold_time: float = param(0.05, "without a fresh command: the hold becomes a stop", "s", 0, low_open=True)


@dataclasses.dataclass
class GuardConfig:
    """What ``rmfc control`` stops itself at, from each status it reads: it then sends
    no more commands, so that the driver holds the arm (or damps it, as Drake's Franka
    driver does on a stale command), and exits with code 4."""

    max_path_error: float = param(0.02, "control point from its path, on the controller's model", "m", 0, low_open=True)
    max_joint_velocity: float = param(3.0, "any joint, and never past the model's own velocity limit", "rad/s (m/s)", 0, low_open=True)
    joint_limit_margin: float = param(0.0, "how close a joint may come to the model's position limits", "rad (m)", 0)
    brake_torque_rate: float = param(5e3, "how fast the brake's torque leaves the last command's (within the robot's torque-rate reflex)", "N m/s (N/s)", 0, low_open=True)


@dataclasses.dataclass
class DelayConfig:
    """A link's delays in one process, in whole sensor ticks (dS), all 0 (none) by
    default: what a network between the station and the controller adds."""

    actuation_ticks: int = param(0, "the controller's torques reach the plant this late", "ticks", 0, MAX_DELAY_TICKS)
    state_ticks: int = param(0, "the encoders' samples (and the torques reported with them) reach the controller this late", "ticks", 0, MAX_DELAY_TICKS)
    wrench_ticks: int = param(0, "the wrist sensor's samples reach the controller this late", "ticks", 0, MAX_DELAY_TICKS)


@dataclasses.dataclass
class Scenario:
    name: str = param("paper", "names the run's folder and figures")
    plant: PlantConfig = section(PlantConfig, "the arm, its hand and sensor mount")
    trajectory: TrajectoryConfig = section(TrajectoryConfig, "the set points and their timing")
    payload: PayloadConfig = section(PayloadConfig, "the object held beyond the hand")
    controller: ControllerConfig = section(Rmfc, "!Rmfc (the default) | !Osc | !JtGravity | !JointInverseDynamics")
    controller_tick: str = param(
        "stages", "stages (one LeafSystem per stage, the reference) | fused (the same steps in one LeafSystem)",
        choices=("stages", "fused"),
    )
    sensor: SensorConfig = section(SensorConfig, "the wrist sensor and encoders")
    monitor: MonitorConfig = section(MonitorConfig, "stops a diverging simulation")
    delays: DelayConfig = section(DelayConfig, "a link's delays in one process")
    reflexes: ReflexConfig = section(ReflexConfig, "the robot driver's reflexes (rmfc robot)")
    guard: GuardConfig = section(GuardConfig, "what the controller stops itself at (rmfc control)")
    contact: ContactConfig = section(NoContact, "!NoContact (free space, the default) | !Surface (a force task on a face)")

    def with_(self, **overrides) -> "Scenario":
        """A deep copy with dotted-path overrides, e.g. ``{"controller.N": 1}``.

        A section chosen by tag takes a config (``{"controller.estimator":
        LoadMatched(ratio=0.2)}``) or its YAML (``"!LoadMatched {ratio: 0.2}"``); ``controller.kind`` switches the
        controller to that kind's config, keeping the fields every kind has. Apply a
        section before its own keys. The caller's scenario is never changed.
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
            old = OLD_KEYS.get(type(node).__name__, {})
            if leaf not in fields:
                if leaf in old:
                    raise ScenarioError(f"override {path}: an old key; now {old[leaf]}")
                raise ScenarioError(f"override {path}: no such key{_kind_note(node, parents)}")
            kind = fields[leaf]
            if dataclasses.is_dataclass(kind):
                raise ScenarioError(f"override {path}: a section; override its keys ({path}.<key>)")
            if is_union_of_sections(kind) and isinstance(value, str):  # YAML text: "!Pid {}"
                try:
                    value = read_yaml(value)
                except ScenarioError as e:
                    raise ScenarioError(f"override {path}: {e}") from None
            if is_union_of_sections(kind) and isinstance(value, dict):  # untagged: the current config's keys
                value = _merged(getattr(node, leaf), value, path)
            elif is_union_of_sections(kind) and dataclasses.is_dataclass(value) and not isinstance(value, Tagged):
                if type(value) not in kind.__args__:  # a subclass is a kind of its own
                    raise ScenarioError(f"override {path}: {type(value).__name__} is not one of "
                                        f"{', '.join(m.__name__ for m in kind.__args__)}")
                value = copy.deepcopy(value)
            else:
                try:
                    value = from_data(value, kind, path, OLD_KEYS, old.get(leaf))
                except ScenarioError as e:
                    raise ScenarioError(f"override {e}") from None
            setattr(node, leaf, value)
        return result


def _merged(config, data: dict, path: str):
    """``config`` with the keys of ``data`` (a mapping without a tag) overridden."""
    types = {f.name: f.type for f in dataclasses.fields(config)}
    unknown = [key for key in data if key not in types]
    if unknown:
        raise ScenarioError(f"override {path}.{unknown[0]}: no such key for {type(config).__name__}")
    try:
        changes = {k: from_data(v, types[k], f"{path}.{k}", OLD_KEYS) for k, v in data.items()}
    except ScenarioError as e:
        raise ScenarioError(f"override {e}") from None
    return dataclasses.replace(config, **changes)


def _kind_note(node, parents) -> str:
    if parents == ["controller"]:
        return f" for controller kind {node.kind}"
    return f" for {type(node).__name__}" if parents[:1] == ["controller"] and dataclasses.is_dataclass(node) else ""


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
            f"override controller.kind: {kind} has no {', '.join(dropped)} (set for {controller.kind})"
        )
    common = {f.name: getattr(controller, f.name) for f in dataclasses.fields(ControllerCommon)}
    return target(**common)


def require_free_space(scenario: Scenario, command: str) -> None:
    """ScenarioError for a contact task given to a command that runs free space only."""
    if isinstance(scenario.contact, Surface):
        raise ScenarioError(f"contact: {command} runs free-space scenarios only; a contact task runs "
                            "with rmfc run and rmfc sweep (docs/contact.md)")


def scenario_record(scenario: Scenario) -> dict:
    """The scenario as plain data (JSON-ready): each section chosen by tag carries its
    ``tag``, and the controller its ``kind``."""
    data = record(scenario)
    data["controller"] = {"kind": scenario.controller.kind, **data["controller"]}
    return data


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
        check_keys(read_yaml(filename.read_text()) or {}, schema, "", OLD_KEYS)
        return yaml_load_typed(schema=schema, filename=str(filename))
    except ScenarioError as e:
        raise ScenarioError(f"{filename}: {e}") from None
    except Exception as e:  # pydrake raises RuntimeError; PyYAML its own errors
        message = " ".join(str(e).split()) or type(e).__name__
        raise ScenarioError(f"{filename}: {message}") from None


def set_point_pose(scenario: Scenario, index: int) -> RigidTransform:
    """The validated pose X_WC of one set point, in metres."""
    point = scenario.trajectory.set_points[index]
    rows = np.asarray(point.rows, dtype=float)
    scale = INCH if scenario.trajectory.length_unit == "inch" else 1.0
    return RigidTransform(RotationMatrix(rows[:, :3]), scale * rows[:, 3])


def set_point_poses(scenario: Scenario) -> list[RigidTransform]:
    return [set_point_pose(scenario, i) for i in range(len(scenario.trajectory.set_points))]


def _is_multiple(big: float, small: float) -> bool:
    if not (small > 0 and big > 0):
        return False
    ratio = big / small
    return math.isfinite(ratio) and abs(ratio - round(ratio)) < 1e-9 and round(ratio) >= 1


def _validate_set_point(point: SetPoint, key: str, check) -> None:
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


def _validate_trajectory(traj: TrajectoryConfig, contact: ContactConfig, check) -> None:
    if isinstance(contact, Surface):
        check(len(traj.set_points) == 1, "trajectory.set_points",
              f"a contact task starts at one set point (its phases make the path), got {len(traj.set_points)}")
    else:
        check(len(traj.set_points) >= 2, "trajectory.set_points", "needs at least 2")
    for i, point in enumerate(traj.set_points):
        check(bool(point.name), f"trajectory.set_points[{i}].name", "missing required field")
        _validate_set_point(point, f"trajectory.set_points[{i}] ({point.name})", check)
    check(
        traj.segment_time >= 2 * traj.transition_time,
        "trajectory.segment_time",
        f"{traj.segment_time} s is shorter than twice the transition time "
        f"({traj.transition_time} s)",
    )


def _validate_payload(payload: PayloadConfig, check) -> None:
    if payload.inertia:
        check(payload.mass > 0, "payload.inertia", "given for a payload of mass 0")
        I = sorted(payload.inertia)
        check(
            I[0] > 0 and I[0] + I[1] >= I[2],
            "payload.inertia",
            f"{payload.inertia} is not physically valid (needs positive moments with "
            "each at most the sum of the other two)",
        )


def _validate_controller(ctrl: ControllerConfig, sensor: SensorConfig, check) -> None:
    check(
        _is_multiple(ctrl.servo_period, sensor.period),
        "controller.servo_period",
        f"{ctrl.servo_period} s is not a multiple of sensor.period ({sensor.period} s)",
    )
    if isinstance(ctrl, Rmfc):
        steps = round(ctrl.servo_period / sensor.period)
        check(1 <= ctrl.N <= steps, "controller.N", f"must be in 1..{steps}, got {ctrl.N}")


def _validate_mounts(plant: PlantConfig, check) -> None:
    for key in ("base_pose", "sensor_pose"):
        check(max(map(abs, getattr(plant, key)[:3]), default=0) <= MAX_LENGTH, f"plant.{key}", f"beyond {MAX_LENGTH:g} m")
    check(bool(plant.sensor_link) or not plant.sensor_pose, "plant.sensor_pose", "given without plant.sensor_link")
    check(bool(plant.sensor_link) or not plant.hand_model, "plant.hand_model", "needs plant.sensor_link (where the hand mounts)")
    repeated = {name for name in plant.actuated_joints if plant.actuated_joints.count(name) > 1}
    check(not repeated, "plant.actuated_joints", f"{', '.join(sorted(repeated))} given twice")


def validate(scenario: Scenario, where: str = "scenario") -> None:
    """Checks each field's bounds, then what relates fields; the message names the key."""

    def check(condition: bool, key: str, what: str) -> None:
        if not condition:
            raise ScenarioError(f"{where}: {key}: {what}")

    bad = non_finite(scenario, "")
    check(bad is None, str(bad), "must be a finite number")
    try:
        check_fields(scenario)
    except ScenarioError as e:
        raise ScenarioError(f"{where}: {e}") from None
    _validate_trajectory(scenario.trajectory, scenario.contact, check)
    _validate_payload(scenario.payload, check)
    _validate_controller(scenario.controller, scenario.sensor, check)
    source, weighs = scenario.payload.source, getattr(getattr(scenario.controller, "tare", None), "weigh", False)
    check(
        source == "configured" or scenario.controller.kind == "rmfc",
        "payload.source",
        f"{source} needs controller.kind rmfc (the baselines take the configured model)",
    )
    check(
        source != "online" or not weighs,
        "controller.tare",
        "!Weigh and payload.source online both set the gravity model's load; choose one",
    )
    plant = scenario.plant
    check(
        _is_multiple(scenario.sensor.period, plant.time_step),
        "plant.time_step",
        f"{plant.time_step} s does not divide sensor.period ({scenario.sensor.period} s)",
    )
    _validate_mounts(plant, check)
    if isinstance(scenario.contact, Surface):
        _validate_contact(scenario, check)


def _pressed_depth(contact) -> float:
    """How far (m) the commanded force presses the probe into the face at rest: f / k."""
    return contact.force / contact.stiffness


def _validate_contact(scenario: Scenario, check) -> None:
    check(scenario.sensor.model == "physical", "sensor.model",
          f"{scenario.sensor.model}: a contact task needs the physical sensor, which reads the contact")
    ctrl = scenario.controller
    check(ctrl.force_loop or scenario.contact.push_depth > 0, "contact.push_depth",
          f"0: controller !{type(ctrl).__name__} has no force loop; with it a contact task is an "
          "impedance push, whose target goes push_depth (m) into the face")
    plan = ContactPlan(scenario.contact, set_point_pose(scenario, 0))
    problem = plan.problem()
    check(problem is None, *(problem or ("", "")))
    payload, contact = scenario.payload, scenario.contact
    pressed = _pressed_depth(contact)  # an impedance push commands no force: its verdict judges its depth
    check(contact.push_depth > 0 or pressed < contact.probe_radius, "contact.force",
          f"{contact.force:g} N on a face of {contact.stiffness:g} N/m (contact.stiffness) presses the probe "
          f"{pressed * 1e3:.1f} mm in at rest, deeper than its radius (contact.probe_radius "
          f"{contact.probe_radius * 1e3:g} mm): its centre, the control point, would be inside the face")
    # C's damping after the compare-add acts once per servo period dt: v <- (1 - dt / tau_d) v
    # grows once dt > 2 tau_d (docs/algorithm.md, section 22); a push has no such damping.
    check(contact.push_depth > 0 or ctrl.servo_period < 2 * contact.damping_time, "contact.damping_time",
          f"{contact.damping_time:g} s: C's velocity is damped once per servo period (controller.servo_period "
          f"{ctrl.servo_period:g} s), and that damping grows the velocity unless servo_period < 2 damping_time")
    if payload.mass > 0:  # the cube is on the hand too: it must clear the face while the probe presses
        half = 0.5 * payload.edge
        corners = half * np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)])
        R_SP = RotationMatrix(RollPitchYaw(payload.rpy_SP)).matrix()
        lowest = plan.lowest_height(np.asarray(payload.p_SP) + corners @ R_SP.T, ctrl.p_SC)
        probe = plan.lowest_height([ctrl.p_SC], ctrl.p_SC) - contact.probe_radius
        sinks = _pressed_depth(contact) + contact.push_depth  # how far the probe goes in
        where = "starts inside the face" if lowest < 0 else f"starts {lowest * 1e3:.1f} mm above the face"
        check(lowest > probe + sinks, "payload.p_SP",
              f"{payload.p_SP}: the cube (edge {payload.edge} m) would touch the face: its lowest corner {where}, "
              f"the probe {probe * 1e3:.1f} mm, and the probe goes {sinks * 1e3:.1f} mm in "
              f"(against controller.p_SC {ctrl.p_SC})")
