"""The steps of the robot driver's tick (``CommandWatchdog``), each numbers in and
numbers out: whether a command is fresh, the hold and its torque, the reflexes, the
clamp, the success rate's window; and the tick that calls them in turn (``DriverTick``).
The system only reads its ports and state, calls the tick and writes its state; the
stand-in robot's direct loop (``rmfc.app.robot_loop``) calls the same tick."""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from drake import lcmt_panda_command, lcmt_panda_status

from rmfc.systems.lcm.joint_gravity import gravity_torque

#: How many of the last ticks ``command_success_rate`` is taken over, as FCI's.
SUCCESS_WINDOW = 100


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


def saturate(tau, limits):
    """``tau`` clamped to +-``limits``: np.clip's numbers, with minimum and maximum: a
    quarter of its cost on a few joints, in every tick."""
    return np.minimum(np.maximum(tau, -limits), limits)


def clamp(tau, limits):
    """(``tau`` saturated, whether any joint was). The lists' ``!=`` is
    ``(clamped != tau).any()``'s answer (element by element, NaN unequal) at a fifth of its cost."""
    clamped = saturate(tau, limits)
    return clamped, clamped.tolist() != tau.tolist()


def torque_rate(commanded, applied, period: float) -> float:
    """How fast the command, clamped (``commanded``), jumps from the torque ``applied`` (N m/s)."""
    return np.abs(commanded - applied).max() / period


def reflex_readings(v, wrench, rate: float, since_fresh: float, bounds) -> tuple:
    """Each reflex's (value, bound), in ``REFLEXES``' order: the fastest joint, the
    torque rate (0 when no fresh command is taken), the wrench, and the time without a
    fresh command (1 ns of slack against float rounding of the ticks' times)."""
    force, moment = _norm(wrench[3:]), _norm(wrench[:3])
    return (
        (np.abs(v).max(), bounds.max_joint_velocity),
        (rate, bounds.max_torque_rate),
        # the sensor's two ranges: the one passed, else the force's
        (moment, bounds.max_moment) if moment > bounds.max_moment else (force, bounds.max_force),
        (since_fresh, bounds.hold_time + 1e-9),
    )


def _norm(x) -> float:
    """np.linalg.norm's number for a vector (the root of x.x), without its checks."""
    return math.sqrt(x.dot(x))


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
    shifted = np.empty_like(taken)
    shifted[0] = utime if received else taken[0]
    shifted[1:-1] = taken[2:]
    shifted[-1] = received and utime != taken[0]
    return shifted


def success_rate(taken) -> float:
    """``control_command_success_rate``: the share of the window's ticks that took a new
    command: np.mean's number (the window's zeros and ones summed, exactly: the ones
    counted, over the count) without its overhead, in every status."""
    return np.count_nonzero(taken[1:]) / (len(taken) - 1)


class DriverState(NamedTuple):
    """What the driver keeps between ticks, each an array (the watchdog's discrete state
    groups, in this order; those named as its outputs are its state output ports)."""

    actuation: np.ndarray  # the torque applied until the next tick (n)
    q_hold: np.ndarray  # the pose a hold holds (n)
    timeouts: np.ndarray  # (1) each a hold that began on a stale command
    clamped_ticks: np.ndarray  # (1)
    holding: np.ndarray  # (1) 1 while holding
    clock: np.ndarray  # [the first command's stamp (s; -1 before it), the last fresh command's tick (s)]
    hold_since: np.ndarray  # (1) s
    stop: np.ndarray  # [reflex code (0: none), when (s), the value, its bound]
    robot_mode: np.ndarray  # (1) lcmt_panda_status's
    taken: np.ndarray  # [utime of the last command taken (-1: none); 1 for each of the last ticks that took a new one]


class DriverTick:
    """One tick of the driver (``CommandWatchdog``'s, whose docstring says what it does):
    ``tick(state, command, x, wrench, t)`` is the next ``DriverState``; the arguments are
    those of ``CommandWatchdog`` less its offset."""

    def __init__(self, plant, period: float, timeout: float, kp, kd, limits, q_start, bounds,
                 adds_gravity: bool = False):
        self._plant, self._adds_gravity = plant, adds_gravity
        self._plant_context = plant.CreateDefaultContext()  # scratch cache only
        self._gravity = (None, None)  # (q's bytes, g(q)): the plant context is at that q
        self._B_T = plant.MakeActuationMatrix().T
        self._period, self._timeout, self._bounds = period, timeout, bounds
        self._kp, self._kd = np.asarray(kp, dtype=float), np.asarray(kd, dtype=float)
        self.limits = np.asarray(limits, dtype=float)  # the station's too: its saturation's
        self._q_start = np.asarray(q_start, dtype=float)

    def initial(self) -> DriverState:
        """Before the first tick: holding the start at rest, with the torque that does."""
        q, n = self._q_start, len(self._q_start)
        return DriverState(
            self.hold_torque(q, np.zeros(n), q), q.copy(), np.zeros(1), np.zeros(1), np.ones(1),
            np.array([-1.0, -1.0]), np.zeros(1), np.zeros(4), np.array([float(lcmt_panda_status.kIdle)]),
            np.array([-1.0] + [0.0] * SUCCESS_WINDOW),
        )

    def gravity(self, q):
        """g(q), the torques that hold the arm and what it carries still at q (the plant
        context left at q). The last one is kept: over Drake's Franka protocol a status and
        the driver's next tick ask for that of the same sample (q bit for bit)."""
        key = q.tobytes()
        if self._gravity[0] != key:
            self._gravity = (key, gravity_torque(self._plant, self._plant_context, self._B_T, q))
        return self._gravity[1]

    def hold_torque(self, q, v, q_hold):
        g = self.gravity(q)  # first: it leaves the plant context at q, for M(q)
        M = self._plant.CalcMassMatrix(self._plant_context)
        return hold_torque(M, g, self._B_T, q, v, q_hold, self._kp, self._kd)

    def __call__(self, state: DriverState, command: lcmt_panda_command, x, wrench, t: float) -> DriverState:
        """The state after the tick at ``t`` (s) that takes ``command`` (the last received)
        with the encoders' [q; v] ``x`` and the sensor's ``wrench``."""
        n = len(x) // 2
        q, v = x[:n], x[n:]
        was_holding = state.holding[0] > 0.5
        q_hold, stop = state.q_hold.copy(), state.stop.copy()
        start, last_fresh = state.clock
        hold_since = state.hold_since[0]
        timeouts, clamped_ticks = state.timeouts, state.clamped_ticks
        received = command.num_joint_torque > 0
        taken = taken_window(state.taken, command.utime, received)
        tau_command = np.asarray(command.joint_torque)
        if received and self._adds_gravity:
            tau_command = tau_command + self.gravity(q)
        fresh = received and is_fresh(t, command.utime, self._timeout)
        start, last_fresh = path_clock(start, last_fresh, t, command.utime, received, fresh)
        # a fresh command clamped: its rate's and, when followed (only ever fresh), the torque
        commanded = clamp(tau_command, self.limits) if fresh else None
        if stop[0] == 0 and start >= 0:
            rate = torque_rate(commanded[0], state.actuation, self._period) if fresh else 0.0
            tripped = first_reflex(reflex_readings(v, wrench, rate, t - last_fresh, self._bounds))
            if tripped:
                stop[:] = tripped[0], t, *tripped[1:]
                q_hold = q_hold if was_holding else q.copy()
        hold, began, timed_out = hold_transition(was_holding, fresh, stop[0] > 0, received)
        if began:
            hold_since = t
        if timed_out:
            q_hold = q.copy()
            timeouts = timeouts + 1
        tau, clamped_any = clamp(self.hold_torque(q, v, q_hold), self.limits) if hold else commanded
        if clamped_any:
            clamped_ticks = clamped_ticks + 1
        mode = robot_mode(stop[0] > 0, hold)
        return DriverState(tau, q_hold, timeouts, clamped_ticks, np.array([float(hold)]),
                           np.array([start, last_fresh]), np.array([hold_since]), stop, np.array([float(mode)]), taken)
