"""The steps of the robot driver's tick (``CommandWatchdog``), each numbers in and
numbers out: whether a command is fresh, the hold and its torque, the reflexes, the
clamp, the success rate's window. The system only reads its ports, calls these and
writes its state."""

from __future__ import annotations

import numpy as np
from drake import lcmt_panda_command, lcmt_panda_status


class CommandDecoder:
    """``lcmt_panda_command``s from their bytes, the last one kept: the same message is
    read at every tick until another arrives (a cache, never state)."""

    def __init__(self):
        self._memo = (None, None)

    def __call__(self, data: bytes) -> lcmt_panda_command:
        if self._memo[0] != data:
            self._memo = (data, lcmt_panda_command.decode(data))
        return self._memo[1]


def is_fresh(t: float, utime: int, timeout: float) -> bool:
    """Whether a command stamped ``utime`` (us) is still followed at ``t`` (s); 1 ns of
    slack, so that float rounding of the tick's time never makes it stale."""
    return t - utime * 1e-6 <= timeout + 1e-9


def path_clock(start: float, last_fresh: float, t: float, utime: int, received: bool, fresh: bool):
    """(the path's start, the last fresh command's tick), s: the path starts at the
    first command's stamp, whose tick counts as fresh (start < 0 before it)."""
    if received and start < 0:
        start, last_fresh = utime * 1e-6, t
    return start, (t if fresh else last_fresh)


def hold_torque(M, g, B_T, q, v, q_hold, kp, kd):
    """``B^T M(q) (kp (q_hold - q) - kd v) + g(q)``: a joint PD in acceleration units,
    through M so that every joint gets the same kp and kd whatever its inertia, plus
    the torques that hold the arm still (``g``, actuators)."""
    return B_T @ (M @ (kp * (q_hold - q) - kd * v)) + g


def hold_transition(was_holding: bool, fresh: bool, stopped: bool, received: bool):
    """(hold, whether it begins this tick, whether that counts as a timeout): a stop or
    a stale command holds; a hold that begins because a command went stale (not before
    the first, not at a stop) is a timeout."""
    hold = stopped or not fresh
    began = hold and not was_holding
    return hold, began, began and received and not stopped


def clamp(tau, limits):
    """(``tau`` clamped to +-``limits``, whether any joint was)."""
    clamped = np.clip(tau, -limits, limits)
    return clamped, bool(np.any(clamped != tau))


def torque_rate(tau, applied, limits, period: float) -> float:
    """How fast the command ``tau``, clamped, jumps from the torque ``applied`` (N m/s)."""
    return np.max(np.abs(clamp(tau, limits)[0] - applied)) / period


def reflex_readings(v, wrench, rate: float, since_fresh: float, bounds) -> tuple:
    """Each reflex's (value, bound), in ``REFLEXES``' order: the fastest joint, the
    torque rate (0 when no fresh command is taken), the wrench, and the time without a
    fresh command (1 ns of slack against float rounding of the ticks' times)."""
    force, moment = np.linalg.norm(wrench[3:]), np.linalg.norm(wrench[:3])
    return (
        (np.max(np.abs(v)), bounds.max_joint_velocity),
        (rate, bounds.max_torque_rate),
        # the sensor's two ranges: the one passed, else the force's
        (moment, bounds.max_moment) if moment > bounds.max_moment else (force, bounds.max_force),
        (since_fresh, bounds.hold_time + 1e-9),
    )


def first_reflex(readings):
    """(1 + the index of the first reading past its bound, its value, its bound), or None."""
    return next(((i + 1, value, bound) for i, (value, bound) in enumerate(readings) if value > bound), None)


def robot_mode(stopped: bool, hold: bool) -> int:
    """What ``lcmt_panda_status.robot_mode`` reports: kReflex once stopped, kIdle while
    holding, kMove while following."""
    return lcmt_panda_status.kReflex if stopped else (lcmt_panda_status.kIdle if hold else lcmt_panda_status.kMove)


def taken_window(taken, utime: int, received: bool):
    """The success rate's state shifted by a tick: [the utime of the last command taken
    (-1: none); 1 for each of the last ticks that took a new one]."""
    new = received and utime != taken[0]
    return np.concatenate([[utime if received else taken[0]], taken[2:], [float(new)]])
