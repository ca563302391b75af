"""The scenario's schema: every parameter of a run, as typed dataclasses.

The defaults are the paper's scenario (docs/algorithm.md, section 10); values the paper
leaves open carry this software's defaults (section 11) and are marked *open* in the
field descriptions. Each field carries its description, unit and bounds (``param``),
which one walker checks (``rmfc.schema.check_fields``); ``rmfc.scenario_checks.validate``
adds the checks that relate fields. ``scenarios/paper.yaml`` is the same scenario written
out with comments; ``docs/scenario.md`` is generated from these dataclasses.
"""

import dataclasses

from rmfc.contact_config import ContactConfig, NoContact
from rmfc.controller_config import (
    INCH, MAX_LENGTH, MAX_MASS, MAX_PERIOD, PAYLOAD_SOURCES, SENSOR_MODELS, ControllerConfig, Rmfc, choices_doc,
)
from rmfc.scenario_overrides import overridden
from rmfc.schema import param, section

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
    source: str = param("configured", "what RMFC uses as the load: " + choices_doc(PAYLOAD_SOURCES),
                        choices=tuple(PAYLOAD_SOURCES))


@dataclasses.dataclass
class SensorConfig:
    model: str = param("physical", choices_doc(SENSOR_MODELS), choices=tuple(SENSOR_MODELS))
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
        """A copy with dotted-path overrides, e.g. ``{"controller.N": 1}``, loaded over
        this scenario by Drake's loader, as a file is.

        A section chosen by tag takes a config (``{"controller.estimator":
        LoadMatched(ratio=0.2)}``), its YAML (``"!LoadMatched {ratio: 0.2}"``) or its
        data; untagged, it keeps its kind and takes the keys given. ``controller.kind``
        switches the controller to that kind's config, keeping the fields every kind
        has. Apply a section before its own keys. The caller's scenario is never changed.
        """
        return overridden(self, overrides)
