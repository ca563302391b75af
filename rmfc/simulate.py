"""Run one scenario and measure what the scheme achieves (metrics.json fields)."""

from __future__ import annotations

import dataclasses
import time
from typing import Callable, Optional

import numpy as np
from pydrake.systems.analysis import Simulator

from rmfc.diagrams.rmfc_diagram import MakeRmfcDiagram
from rmfc.scenario import Scenario
from rmfc.spatial import rotation_vector


@dataclasses.dataclass
class RunResult:
    """Logs of one run, sampled every dS; errors are actual minus desired, in W."""

    scenario: Scenario
    t: np.ndarray  # (k,) s
    p_error: np.ndarray  # (3, k) m, control point position error along W's X, Y, Z
    angle_error: np.ndarray  # (k,) rad, control point orientation error angle
    F_S_desired: np.ndarray  # (6, k) F_mw, [moment; force] in S
    F_S_observed: np.ndarray  # (6, k) F_o
    F_S_applied: np.ndarray  # (6, k) F_aw
    motion_end: float  # s, end of the commanded motion (the settle starts there)
    wall_s: float


def control_point_errors(diagram, context):
    """Position error (3, k) in W and orientation error angle (k,) of the logged run.

    Actual: the plant's ``control_point`` frame at each logged state; desired: the
    trajectory's path at the same instant.
    """
    log = diagram.GetSubsystemByName("state_log").FindLog(context)
    plant = diagram.GetSubsystemByName("plant")
    path = diagram.GetSubsystemByName("trajectory").path
    frame = plant.GetFrameByName("control_point")
    plant_context = plant.CreateDefaultContext()
    p_error, angle = [], []
    for t, x in zip(log.sample_times(), log.data().T):
        plant.SetPositionsAndVelocities(plant_context, x)
        X_WC = frame.CalcPoseInWorld(plant_context)
        X_WC_d = path.evaluate(t)[0]
        p_error.append(X_WC.translation() - X_WC_d.translation())
        angle.append(np.linalg.norm(rotation_vector(X_WC_d.rotation().inverse() @ X_WC.rotation())))
    return np.array(p_error).T, np.array(angle)


def simulate(
    scenario: Scenario,
    meshcat=None,
    progress: Optional[Callable[[float], None]] = None,
    duration: Optional[float] = None,
) -> RunResult:
    """Simulates ``scenario`` from rest at its first set point through the settle time.

    ``progress(simulated_seconds_since_last_call)`` is called every 0.1 s of sim time;
    ``duration`` overrides the length (motion + settle) for short demonstration runs.
    """
    start = time.perf_counter()
    diagram = MakeRmfcDiagram(scenario, meshcat)
    motion_end = diagram.GetSubsystemByName("trajectory").path.duration
    end = duration if duration is not None else motion_end + scenario.trajectory.settle_time
    simulator = Simulator(diagram)
    simulator.Initialize()
    t = 0.0
    while t < end - 1e-12:
        step = min(0.1, end - t)
        simulator.AdvanceTo(t + step)
        t += step
        if progress:
            progress(step)
    context = simulator.get_context()

    def log(name):
        return diagram.GetSubsystemByName(name).FindLog(context)

    p_error, angle = control_point_errors(diagram, context)
    return RunResult(
        scenario=scenario,
        t=log("state_log").sample_times(),
        p_error=p_error,
        angle_error=angle,
        F_S_desired=log("F_S_desired_log").data(),
        F_S_observed=log("F_S_observed_log").data(),
        F_S_applied=log("F_S_applied_log").data(),
        motion_end=motion_end,
        wall_s=time.perf_counter() - start,
    )


def _rms(x: np.ndarray) -> float:
    return float(np.sqrt(np.mean(x**2))) if x.size else 0.0


def metrics(result: RunResult) -> dict:
    """The metrics.json record of one run (mm, deg; force ratio of the force parts)."""
    s = result.scenario
    norm = np.linalg.norm(result.p_error, axis=0)
    in_motion = result.t <= result.motion_end
    f_error = np.linalg.norm(result.F_S_desired[3:] - result.F_S_observed[3:], axis=0)
    n_error = np.linalg.norm(result.F_S_desired[:3] - result.F_S_observed[:3], axis=0)
    f_desired = np.linalg.norm(result.F_S_desired[3:], axis=0)
    n_desired = np.linalg.norm(result.F_S_desired[:3], axis=0)
    peak = np.max(np.abs(result.p_error), axis=1) * 1e3
    return {
        "name": s.name,
        "load_kg": s.payload.mass,
        "N": s.controller.N,
        "sensor": s.sensor.model,
        "controller": "rmfc",
        "peak_error_mm": {
            "x": float(peak[0]), "y": float(peak[1]), "z": float(peak[2]),
            "norm": float(np.max(norm) * 1e3),
        },
        "final_error_mm": float(norm[-1] * 1e3),
        "rms_error_mm": float(_rms(norm) * 1e3),
        "peak_orientation_error_deg": float(np.degrees(np.max(result.angle_error))),
        "final_orientation_error_deg": float(np.degrees(result.angle_error[-1])),
        "force_tracking_rms_ratio": _rms(f_error[in_motion]) / _rms(f_desired[in_motion]),
        "moment_tracking_rms_ratio": _rms(n_error[in_motion]) / _rms(n_desired[in_motion]),
        "servo_period_s": s.controller.servo_period,
        "wn": s.controller.wn,
        "sim_s": float(result.t[-1]),
        "wall_s": float(result.wall_s),
    }
