"""Run one scenario and measure what the scheme achieves (metrics.json fields)."""

from __future__ import annotations

import dataclasses
import time
from typing import Callable, Optional

import numpy as np
from pydrake.systems.analysis import Simulator, SimulatorStatus
from pydrake.systems.framework import DiagramBuilder

from rmfc.app.contact import contact_metrics
from rmfc.diagrams.baselines import ModelKnowledge
from rmfc.diagrams.slots import SLOTS, BlockName
from rmfc.diagrams.rmfc_diagram import MakeRmfcDiagram
from rmfc.diagrams.signal_log import LoggedSignals
from rmfc.diagrams.trajectory import MakePath
from rmfc.controller_config import SLOT_CONFIGS
from rmfc.scenario import Rmfc, Scenario
from rmfc.spatial import rotation_angles
from rmfc.systems.contact.contact_task_source import ContactFound, ContactTaskSource
from rmfc.systems.monitoring.divergence_monitor import DivergenceMonitor


@dataclasses.dataclass
class RunResult:
    """Logs of one run, sampled every dS; errors are actual minus desired, in W."""

    scenario: Scenario
    t: np.ndarray  # (k,) s
    p_error: np.ndarray  # (3, k) m, control point position error along W's X, Y, Z
    angle_error: np.ndarray  # (k,) rad, control point orientation error angle
    actuation: np.ndarray  # (n, k) commanded, before the torque limits
    applied_actuation: np.ndarray  # (n, k) after the torque limits
    F_S_desired: Optional[np.ndarray]  # (6, k) F_mw, [moment; force] in S (RMFC only)
    F_S_observed: Optional[np.ndarray]  # (6, k) F_o
    F_S_applied: Optional[np.ndarray]  # (6, k) F_aw
    dropouts: int  # wrist-sensor samples lost
    motion_end: float  # s, end of the commanded motion (the settle starts there)
    diverged: Optional[str]  # why the monitor stopped the run, or None
    wall_s: float
    blocks: dict = dataclasses.field(default_factory=dict)  # slot -> module.Class
    swapped: tuple = ()  # the slots whose block the caller gave (``blocks=``)
    contact: Optional["ContactLogs"] = None  # a contact task's


@dataclasses.dataclass
class ContactLogs:
    """A contact task's logs, sampled every dS as the RunResult's."""

    f_W_contact: np.ndarray  # (3, k) N, the face's force on the hand, in W (the simulation's)
    force_command: np.ndarray  # (2, k) [selection; commanded normal force (N)]
    phase: np.ndarray  # (k,) index into rmfc.contact_task.PHASES
    found: Optional[tuple]  # (t_c, p_c) of the contact the source found, or None


def _plant(diagram):
    return diagram.GetSubsystemByName("station").GetSubsystemByName("plant")


class _FoundContact:
    """A contact task's plan with the contact its source found (t_c, p_c): the path
    the control point was commanded along."""

    def __init__(self, plan, t_c, p_c):
        self._plan, self._t_c, self._p_c = plan, t_c, p_c

    def sample(self, times):
        return self._plan.at(times, self._t_c, self._p_c)[0]


def FollowedPath(scenario: Scenario, diagram, context):
    """What the control point was commanded to follow in the logged run: the scenario's
    path or, for a contact task, its plan with the contact found (the approach alone
    if none was)."""
    path = MakePath(scenario)
    if not diagram.HasSubsystemNamed("trajectory"):
        return path
    source = diagram.GetSubsystemByName("trajectory")
    if not isinstance(source, ContactTaskSource):
        return path
    return _FoundContact(path, *(ContactFound(source, source.GetMyContextFromRoot(context)) or (None, None)))


def control_point_errors(scenario: Scenario, diagram, context, start_time: float = 0.0):
    """Position error (3, k) in W and orientation error angle (k,) of the logged run.

    Actual: the plant's ``control_point`` frame at each state of ``state_log`` from
    ``start_time`` on; desired: the scenario's path at the same instant, less
    ``start_time`` (the instant the path started, s).
    """
    log = diagram.GetSubsystemByName("state_log").FindLog(context)
    plant = _plant(diagram)
    frame = plant.GetFrameByName("control_point")
    plant_context = plant.CreateDefaultContext()
    times, states = _logged_from(log, start_time)
    desired = FollowedPath(scenario, diagram, context).sample(times - start_time)
    R, p = np.empty((len(times), 3, 3)), np.empty((len(times), 3))
    for j, x in enumerate(states):
        plant.SetPositionsAndVelocities(plant_context, x)
        X_WC = frame.CalcPoseInWorld(plant_context).GetAsMatrix4()
        R[j], p[j] = X_WC[:3, :3], X_WC[:3, 3]
    return (p - desired.p).T, rotation_angles(np.transpose(desired.R, (0, 2, 1)) @ R)


def _since(times: np.ndarray, start_time: float) -> np.ndarray:
    """The mask of the sample ``times`` from ``start_time`` on."""
    return times >= start_time - 1e-9


def _logged_from(log, start_time: float):
    """(sample times, data (k, size)) of a VectorLog from ``start_time`` on."""
    times = log.sample_times()
    kept = _since(times, start_time)
    return times[kept], log.data().T[kept]


def _monitored(diagram, scenario: Scenario, path, end: float):
    """A Diagram of ``diagram`` and a DivergenceMonitor of ``scenario.monitor`` on its
    plant and ``path``, checking at each sample instant k dS up to ``end`` (s)."""
    builder = DiagramBuilder()
    builder.AddNamedSystem("run", diagram)
    plant, bounds = _plant(diagram), scenario.monitor
    monitor = builder.AddNamedSystem("divergence_monitor", DivergenceMonitor(
        plant, plant.GetFrameByName("control_point"), path, scenario.sensor.period,
        bounds.max_position_error, bounds.max_joint_velocity, end,
    ))
    builder.Connect(diagram.GetOutputPort("plant_state"), monitor.get_input_port())
    return builder.Build()


def _verdict(status) -> Optional[str]:
    """The monitor's reason, if it ended the simulation (a SimulatorStatus)."""
    stopped = status.reason() == SimulatorStatus.ReturnReason.kReachedTerminationCondition
    return status.message() if stopped else None


def _start_recording(diagram):
    """Starts a fresh recording on the station's MeshcatVisualizer; returns it."""
    visualizer = diagram.GetSubsystemByName("station").GetSubsystemByName("meshcat_visualizer")
    visualizer.DeleteRecording()
    visualizer.StartRecording()
    return visualizer


def _stop_requested(controls, simulator) -> bool:
    """Waits while ``controls`` asks for a pause; True once it asks to stop."""
    if controls.pause_requested():
        while controls.pause_requested() and not controls.stop_requested():
            time.sleep(0.05)
        simulator.ResetStatistics()  # real-time pacing restarts: no rush to catch up
    return controls.stop_requested()


def simulate(
    scenario: Scenario,
    meshcat=None,
    progress: Optional[Callable[[float], None]] = None,
    duration: Optional[float] = None,
    realtime_rate: float = 0.0,
    controls=None,
    record: bool = False,
    blocks: Optional[dict] = None,
) -> RunResult:
    """Simulates ``scenario`` from rest at its first set point through the settle time.

    ``progress(simulated_seconds_since_last_call)`` is called every 0.1 s of sim time;
    ``duration`` overrides the length (motion + settle) for short demonstration runs.
    A DivergenceMonitor checks the run against ``scenario.monitor`` at every sample
    instant k dS; one past a bound stops there, with ``diverged`` set and its logs up to
    that instant.

    With ``meshcat``: ``realtime_rate`` paces the run (0: as fast as it goes);
    ``controls`` (``rmfc.app.viewer.RunControls``) pauses it, or stops it cleanly with its
    logs up to then; ``record`` records it with ``MeshcatVisualizer.StartRecording`` and
    publishes the recording at the end (``rmfc.app.viewer.write_replay`` saves it).
    ``blocks`` swaps RMFC's stages (``rmfc.diagrams.MakeRmfcController``).
    """
    start = time.perf_counter()
    diagram = MakeRmfcDiagram(scenario, meshcat, blocks)
    path = MakePath(scenario)
    end = duration if duration is not None else path.duration + scenario.trajectory.settle_time
    simulator = Simulator(_monitored(diagram, scenario, path, end))
    simulator.set_target_realtime_rate(realtime_rate)
    visualizer = _start_recording(diagram) if record else None
    verdict = _verdict(simulator.Initialize())
    t = 0.0
    while t < end - 1e-12 and not verdict:
        if controls is not None and _stop_requested(controls, simulator):
            break
        step = min(0.1, end - t)
        verdict = _verdict(simulator.AdvanceTo(t + step))
        t += step
        if progress:
            progress(step)
    if visualizer is not None:
        visualizer.StopRecording()
        visualizer.PublishRecording()
    return run_result(
        scenario, diagram, simulator.get_context(), start, path.duration,
        diverged=verdict, swapped=tuple(sorted(blocks or {})),
    )


def run_result(
    scenario: Scenario, diagram, context, wall_start: float, motion_end: float,
    start_time: float = 0.0, diverged: Optional[str] = None, swapped: tuple = (),
) -> RunResult:
    """The RunResult of a run's loggers (``state_log`` and ``signals_log``) in
    ``diagram``, from ``start_time`` (s, when the path started) on, with times counted
    from there. ``context`` is the simulator's root context (of ``diagram``, or of a
    Diagram that holds it); ``wall_start`` the ``time.perf_counter()`` at which the run
    began.
    """
    t = _logged_from(diagram.GetSubsystemByName("state_log").FindLog(context), start_time)[0]
    times, signals = LoggedSignals(diagram, context)
    kept = _since(times, start_time)
    logs = {name: data[:, kept] for name, data in signals.items()}
    p_error, angle = control_point_errors(scenario, diagram, context, start_time)
    controller = [s for s in diagram.GetSystems() if s.get_name() == "controller"]
    contact = None
    if "f_W_contact" in logs:
        source = diagram.GetSubsystemByName("trajectory")
        contact = ContactLogs(logs["f_W_contact"], logs["force_command"], logs["phase"][0].astype(int),
                              ContactFound(source, source.GetMyContextFromRoot(context)))
    return RunResult(
        scenario=scenario,
        t=t - start_time,
        p_error=p_error,
        angle_error=angle,
        actuation=logs["actuation"],
        applied_actuation=logs["actuation_applied"],
        F_S_desired=logs.get("F_S_desired"),
        F_S_observed=logs.get("F_S_observed"),
        F_S_applied=logs.get("F_S_applied"),
        dropouts=int(logs["sensor_dropouts"][0, -1]),
        motion_end=motion_end,
        diverged=diverged,
        wall_s=time.perf_counter() - wall_start,
        blocks=block_names(controller[0]) if controller else {},
        swapped=swapped,
        contact=contact,
    )


def tracked_until(result: RunResult, t_end: float) -> RunResult:
    """``result`` up to ``t_end`` (s, path time): the part of a run the robot tracked
    before it stopped or held for good."""
    kept = result.t <= t_end + 1e-9
    logs = {
        f.name: getattr(result, f.name)[..., kept] for f in dataclasses.fields(result)
        if isinstance(getattr(result, f.name), np.ndarray)
    }
    return dataclasses.replace(result, **logs)


def checked_divergence(result: RunResult) -> RunResult:
    """``result`` with ``diverged`` set when its control point passed the monitor's bound
    (the runs no DivergenceMonitor watched: the robot's, over LCM)."""
    norm = np.linalg.norm(result.p_error, axis=0)
    bound = result.scenario.monitor.max_position_error
    if result.diverged or not np.any(norm > bound):
        return result
    k = int(np.argmax(norm > bound))
    return dataclasses.replace(
        result, diverged=f"control point {norm[k] * 1e3:.1f} mm from its path at t = {result.t[k]:.3f} s"
    )


def block_names(controller) -> dict:
    """slot -> ``module.Class`` of each stage of an RMFC controller Diagram, or of the
    subsystems of a baseline's."""
    systems = {system.get_name(): system for system in controller.GetSystems()}
    slots = [slot for slot in SLOTS if slot in systems] or [
        name for name in systems if name != "servo_encoders" and not name.startswith("unused_")
    ]
    return {slot: BlockName(systems[slot]) for slot in slots}


def _rms(x: np.ndarray) -> float:
    return float(np.sqrt(np.mean(x**2))) if x.size else 0.0


def controller_label(scenario: Scenario, blocks: Optional[dict] = None, swapped=()) -> str:
    """``rmfc``, a baseline's kind, or the RMFC ablation, e.g. ``rmfc[estimator=NoEstimator]``
    or, for a block a script swapped in, ``rmfc[estimator=mypkg.Leaky]``."""
    ctrl = scenario.controller
    if ctrl.kind != "rmfc":
        return ctrl.kind
    default = Rmfc()
    configs = {**{k: (getattr(ctrl, k), getattr(default, k)) for k in SLOT_CONFIGS},
               "damping": (ctrl.servo.damping, default.servo.damping)}
    swaps = {k: type(mine).__name__ for k, (mine, paper) in configs.items() if type(mine) is not type(paper)}
    swaps |= {slot: (blocks or {})[slot] for slot in swapped}
    return f"rmfc[{','.join(f'{k}={v}' for k, v in swaps.items())}]" if swaps else "rmfc"


def _force_ratios(result: RunResult) -> dict:
    """RMS|F_mw - F_o| / RMS|F_mw| over the motion, force and moment parts (RMFC only)."""
    if result.F_S_desired is None:
        return {"force_tracking_rms_ratio": None, "moment_tracking_rms_ratio": None}
    in_motion = result.t <= result.motion_end
    ratios = {}
    for key, rows in (("force", slice(3, 6)), ("moment", slice(0, 3))):
        desired = result.F_S_desired[rows, in_motion]
        mismatch = np.linalg.norm(desired - result.F_S_observed[rows, in_motion], axis=0)
        ratios[f"{key}_tracking_rms_ratio"] = _rms(mismatch) / _rms(np.linalg.norm(desired, axis=0))
    return ratios


def metrics(result: RunResult) -> dict:
    """The metrics.json record of one run (mm, deg; force ratio of the force parts)."""
    s = result.scenario
    norm = np.linalg.norm(result.p_error, axis=0)
    peak = np.max(np.abs(result.p_error), axis=1) * 1e3
    clamped = np.abs(result.actuation - result.applied_actuation) > 1e-9
    return {
        "name": s.name,
        "load_kg": s.payload.mass,
        "N": getattr(s.controller, "N", None),
        "sensor": s.sensor.model,
        "controller": controller_label(s, result.blocks, result.swapped),
        "blocks": result.blocks,
        "model_knowledge": ModelKnowledge(s),
        "peak_error_mm": {
            "x": float(peak[0]), "y": float(peak[1]), "z": float(peak[2]),
            "norm": float(np.max(norm) * 1e3),
        },
        "final_error_mm": float(norm[-1] * 1e3),
        "rms_error_mm": float(_rms(norm) * 1e3),
        "peak_orientation_error_deg": float(np.degrees(np.max(result.angle_error))),
        "final_orientation_error_deg": float(np.degrees(result.angle_error[-1])),
        **_force_ratios(result),
        "diverged": result.diverged is not None,
        "diverged_reason": result.diverged,
        "sensor_dropouts": result.dropouts,
        "torque_saturated_fraction": float(np.mean(np.any(clamped, axis=0))),
        "servo_period_s": s.controller.servo_period,
        "wn": s.controller.wn,
        "sim_s": float(result.t[-1]),
        "wall_s": float(result.wall_s),
        **({"contact": contact_metrics(result)} if result.contact is not None else {}),
    }
