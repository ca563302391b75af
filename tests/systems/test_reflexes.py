"""The robot's driver (CommandWatchdog): holds on stale commands, stops on each reflex, clamps."""

import dataclasses

import numpy as np
import pytest
from drake import lcmt_panda_command, lcmt_panda_status

from helpers import make_arm
from rmfc.systems.lcm.command_watchdog import REFLEXES, CommandWatchdog, ReflexBounds

LOOSE = ReflexBounds(max_joint_velocity=100.0, max_torque_rate=1e9, max_force=1e6, max_moment=1e6, hold_time=10.0)


def command(utime_us: int, torques) -> lcmt_panda_command:
    message = lcmt_panda_command()
    message.utime = utime_us
    message.num_joint_position = message.num_joint_velocity = 0
    message.num_joint_torque = len(torques)
    message.joint_torque = list(torques)
    return message


class Driver:
    """A watchdog at 1 ms ticks (offset 1.25e-4 s, timeout 5 ms) that holds ``q_start``
    before the first command."""

    def __init__(self, bounds=LOOSE, limits=None, adds_gravity=False):
        arm, _ = make_arm(payload_mass=3.0, time_step=2.5e-4)
        self.plant = arm.plant
        n = self.plant.num_velocities()
        self.kp, self.kd = np.full(n, 400.0), np.full(n, 40.0)  # 1/s^2, 1/s: wn 20 rad/s, zeta 1
        limits = np.full(n, 150.0) if limits is None else limits
        self.q_start = np.linspace(-0.3, 0.4, n)
        self.dut = CommandWatchdog(self.plant, 1e-3, 1.25e-4, 5e-3, self.kp, self.kd, limits, self.q_start, bounds,
                                   adds_gravity)
        self.context = self.dut.CreateDefaultContext()
        self.wrench = np.zeros(6)

    def tick(self, t, message, q, v=None):
        """One periodic update at time t; returns the outputs."""
        v = np.zeros_like(q) if v is None else v
        self.context.SetTime(t)
        self.dut.GetInputPort("lcmt_panda_command").FixValue(self.context, message.encode())
        self.dut.GetInputPort("estimated_state").FixValue(self.context, np.concatenate([q, v]))
        self.dut.GetInputPort("wrist_wrench").FixValue(self.context, self.wrench)
        self.context.SetDiscreteState(self.dut.EvalUniquePeriodicDiscreteUpdate(self.context))
        names = ("actuation", "timeouts", "clamped_ticks", "holding", "hold_since", "stop", "robot_mode",
                 "command_success_rate")
        return {name: self.dut.GetOutputPort(name).Eval(self.context).copy() for name in names}

    def _at(self, q):
        context = self.plant.CreateDefaultContext()
        self.plant.SetPositions(context, q)
        return context

    def gravity(self, q):
        return -self.plant.CalcGravityGeneralizedForces(self._at(q))

    def hold(self, q_hold, q, v):
        """The hold's torque: a PD in acceleration through M(q), plus gravity."""
        M = self.plant.CalcMassMatrix(self._at(q))
        return M @ (self.kp * (q_hold - q) - self.kd * v) + self.gravity(q)


@pytest.fixture
def driver():
    return Driver()


def test_watchdog_holds_the_start_before_the_first_command_uncounted(driver):
    q, v = driver.q_start + 0.01, np.full(len(driver.q_start), 0.2)
    out = driver.tick(0.000125, lcmt_panda_command(), q, v)
    np.testing.assert_allclose(out["actuation"], driver.hold(driver.q_start, q, v), atol=1e-9)
    assert out["timeouts"][0] == 0 and out["holding"][0] == 1 and out["stop"][0] == 0
    assert out["robot_mode"][0] == lcmt_panda_status.kIdle


def test_a_stale_command_holds_with_pd_and_gravity_once_per_event(driver):
    n = len(driver.q_start)
    tau = np.linspace(-5.0, 5.0, n)
    fresh = driver.tick(1.000125, command(1_000_000, tau), driver.q_start)
    np.testing.assert_allclose(fresh["actuation"], tau, rtol=0, atol=0)  # followed as sent
    assert fresh["holding"][0] == 0 and fresh["robot_mode"][0] == lcmt_panda_status.kMove
    # 6 ms later with no newer command: it holds where the arm was (q1), counted once.
    q1, v1 = driver.q_start + 0.02, np.full(n, 0.02)
    stale = driver.tick(1.006125, command(1_000_000, tau), q1, v1)
    np.testing.assert_allclose(stale["actuation"], driver.hold(q1, q1, v1), atol=1e-9)
    q2, v2 = q1 - 0.01, np.full(n, -0.02)  # within the torque limits
    held = driver.tick(1.007125, command(1_000_000, tau), q2, v2)
    np.testing.assert_allclose(held["actuation"], driver.hold(q1, q2, v2), atol=1e-9)
    assert stale["timeouts"][0] == held["timeouts"][0] == 1 and held["holding"][0] == 1
    assert held["hold_since"][0] == pytest.approx(1.006125) and held["robot_mode"][0] == lcmt_panda_status.kIdle
    # A command at the timeout's edge (5 ms old) is still followed and ends the hold.
    edge = driver.tick(1.013, command(1_008_000, -tau), q2, v2)
    np.testing.assert_allclose(edge["actuation"], -tau, rtol=0, atol=0)
    assert edge["holding"][0] == 0 and edge["timeouts"][0] == 1 and edge["stop"][0] == 0


def test_as_fcis_driver_it_adds_gravity_at_each_tick_to_the_torques_it_is_sent():
    driver = Driver(dataclasses.replace(LOOSE, max_torque_rate=2e5), adds_gravity=True)
    n = len(driver.q_start)
    tau = np.linspace(-5.0, 5.0, n)  # without gravity, as Drake's Franka protocol sends them
    for t, q in ((1.000125, driver.q_start), (1.001125, driver.q_start + 0.05)):  # the same command, two q
        out = driver.tick(t, command(1_000_000, tau), q)
        np.testing.assert_allclose(out["actuation"], tau + driver.gravity(q), rtol=1e-12)
        assert out["holding"][0] == 0 and out["stop"][0] == 0  # g is no torque jump


def test_torques_past_the_limits_are_clamped_and_counted(driver):
    n = len(driver.q_start)
    tau = np.full(n, 10.0)
    tau[1], tau[3] = 400.0, -151.0
    out = driver.tick(0.000125, command(0, tau), driver.q_start)
    expected = tau.copy()
    expected[1], expected[3] = 150.0, -150.0
    np.testing.assert_allclose(out["actuation"], expected, rtol=0, atol=0)
    again = driver.tick(0.001125, command(1000, np.full(n, 149.0)), driver.q_start)
    assert out["clamped_ticks"][0] == again["clamped_ticks"][0] == 1


def _stopped(driver, out, reflex, t, q_hold, q, v):
    """The stop latched for ``reflex`` at t, holding q_hold, and nothing followed after."""
    assert out["stop"][0] == 1 + REFLEXES.index(reflex) and out["stop"][1] == pytest.approx(t)
    assert out["robot_mode"][0] == lcmt_panda_status.kReflex and out["holding"][0] == 1
    np.testing.assert_allclose(out["actuation"], np.clip(driver.hold(q_hold, q, v), -150, 150), atol=1e-9)
    later = driver.tick(t + 0.002, command(round((t + 0.002) * 1e6), np.ones(len(q))), q, v)
    np.testing.assert_allclose(later["actuation"], np.clip(driver.hold(q_hold, q, v), -150, 150), atol=1e-9)
    np.testing.assert_array_equal(later["stop"], out["stop"])  # latched: a fresh command is not followed
    assert later["timeouts"][0] == out["timeouts"][0]  # a stop is not a timeout


def test_a_fast_joint_stops_the_arm():
    driver = Driver(dataclasses.replace(LOOSE, max_joint_velocity=2.0))
    n = len(driver.q_start)
    v = np.zeros(n)
    v[4] = 1.9
    assert driver.tick(0.000125, command(0, np.zeros(n)), driver.q_start, v)["stop"][0] == 0
    v[4] = -2.1
    out = driver.tick(0.001125, command(1000, np.zeros(n)), driver.q_start, v)
    _stopped(driver, out, "joint_velocity", 0.001125, driver.q_start, driver.q_start, v)


def test_a_torque_jump_is_refused_and_stops_the_arm():
    driver = Driver(dataclasses.replace(LOOSE, max_torque_rate=1000.0))  # 1 N m per 1 ms tick
    n = len(driver.q_start)
    first = driver.tick(0.000125, command(0, driver.gravity(driver.q_start) + 0.9), driver.q_start)
    assert first["stop"][0] == 0  # 0.9 N m from the hold's torque: followed
    jump = first["actuation"] + 0.0
    jump[2] += 1.2  # 1.2 N m in a tick: 1200 N m/s
    out = driver.tick(0.001125, command(1000, jump), driver.q_start)
    _stopped(driver, out, "torque_rate", 0.001125, driver.q_start, driver.q_start, np.zeros(n))


def test_a_command_held_past_the_limits_is_no_torque_jump():
    g = Driver().gravity(np.linspace(-0.3, 0.4, 6))  # the start's holding torques
    limits = np.abs(g) + 0.5  # the start holds 0.5 N m inside each limit
    driver = Driver(dataclasses.replace(LOOSE, max_torque_rate=1000.0), limits)  # 1 N m per 1 ms tick
    for k in range(4):  # 100 N m past the limit, more each tick: clamped alike, no jump
        out = driver.tick(k * 1e-3 + 1.25e-4, command(k * 1000, g + np.sign(g) * (100.0 + 10.0 * k)), driver.q_start)
        assert out["stop"][0] == 0, k
    np.testing.assert_allclose(out["actuation"], np.sign(g) * limits, rtol=0, atol=0)
    assert out["clamped_ticks"][0] == 4


def test_a_wrench_beyond_the_sensors_range_stops_the_arm():
    driver = Driver(dataclasses.replace(LOOSE, max_force=100.0, max_moment=10.0))
    n = len(driver.q_start)
    driver.wrench = np.array([0.0, 0.0, 9.9, 0.0, 60.0, 79.0])  # |f| = 99.2 N
    assert driver.tick(0.000125, command(0, np.zeros(n)), driver.q_start)["stop"][0] == 0
    driver.wrench = np.array([0.0, 0.0, 10.1, 0.0, 0.0, 0.0])
    out = driver.tick(0.001125, command(1000, np.zeros(n)), driver.q_start)
    _stopped(driver, out, "wrench", 0.001125, driver.q_start, driver.q_start, np.zeros(n))


def test_command_silence_turns_the_hold_into_a_stop_at_the_hold_point():
    driver = Driver(dataclasses.replace(LOOSE, hold_time=0.02))
    n = len(driver.q_start)
    tau = driver.gravity(driver.q_start)
    driver.tick(0.000125, command(0, tau), driver.q_start)
    q = driver.q_start + 0.001
    # The command of 0 ms is fresh up to the tick of 4.125 ms, stale (a hold at q) from
    # 5.125 ms on, and 20 ms after its last fresh tick the hold becomes a stop.
    for k in range(1, 25):
        out = driver.tick(k * 1e-3 + 1.25e-4, command(0, tau), q)
        assert out["stop"][0] == 0 and out["holding"][0] == (k >= 5), k
    assert out["timeouts"][0] == 1 and out["hold_since"][0] == pytest.approx(0.005125)
    q_later = q + 0.002
    out = driver.tick(0.025125, command(0, tau), q_later)
    _stopped(driver, out, "command_silence", 0.025125, q, q_later, np.zeros(n))


def test_the_success_rate_is_the_share_of_the_last_100_ticks_that_took_a_new_command(driver):
    n = len(driver.q_start)
    tau = driver.gravity(driver.q_start)
    out = driver.tick(0.000125, lcmt_panda_command(), driver.q_start)
    assert out["command_success_rate"][0] == 0.0  # none yet
    for k in range(1, 31):  # a new command every tick for 30 ticks ...
        out = driver.tick(k * 1e-3 + 1.25e-4, command(k * 1000, tau), driver.q_start)
    np.testing.assert_allclose(out["command_success_rate"], [0.30], rtol=1e-12)
    for k in range(31, 41):  # ... then every other tick for 10
        out = driver.tick(k * 1e-3 + 1.25e-4, command((k - k % 2) * 1000, tau), driver.q_start)
    np.testing.assert_allclose(out["command_success_rate"], [0.35], rtol=1e-12)
    for k in range(41, 141):  # and 100 ticks more with each its own: every one of the last 100
        out = driver.tick(k * 1e-3 + 1.25e-4, command(k * 1000, tau), driver.q_start)
    np.testing.assert_allclose(out["command_success_rate"], [1.0], rtol=1e-12)
