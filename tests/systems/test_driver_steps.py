"""The driver's steps (rmfc.systems.lcm.driver_steps) where the watchdog's tests do not
reach them one by one: which reflex is reported when several trip, and the hold's
torque on a coupled mass matrix."""

import numpy as np

from rmfc.systems.lcm.command_watchdog import REFLEXES, ReflexBounds
from rmfc.systems.lcm.driver_steps import first_reflex, hold_torque, reflex_readings

BOUNDS = ReflexBounds(max_joint_velocity=3.0, max_torque_rate=1e4, max_force=400.0, max_moment=60.0, hold_time=0.05)


def test_of_reflexes_tripped_at_once_the_first_in_reflexes_order_is_reported():
    wrench = np.array([0.0, 0.0, 80.0, 0.0, 0.0, 500.0])  # both ranges passed: the moment's
    readings = reflex_readings(np.array([0.1, -3.5]), wrench, 2e4, 0.06, BOUNDS)
    assert first_reflex(readings) == (REFLEXES.index("joint_velocity") + 1, 3.5, 3.0)
    assert first_reflex(readings[2:]) == (1, 80.0, 60.0)  # the wrench's, read against the moment's range
    assert first_reflex(reflex_readings(np.zeros(2), np.zeros(6), 0.0, 0.05, BOUNDS)) is None


def test_the_hold_gives_every_joint_the_same_pd_in_acceleration_on_a_coupled_arm():
    M = np.array([[2.0, 0.9, 0.1], [0.9, 0.6, 0.05], [0.1, 0.05, 0.02]])  # a light, coupled distal joint
    g = np.array([3.0, -1.0, 0.2])
    q, v, q_hold = np.array([0.1, -0.2, 0.3]), np.array([0.5, 0.0, -1.0]), np.zeros(3)
    kp, kd = np.full(3, 400.0), np.full(3, 40.0)
    tau = hold_torque(M, g, np.eye(3), q, v, q_hold, kp, kd)
    np.testing.assert_allclose(np.linalg.solve(M, tau - g), kp * (q_hold - q) - kd * v, rtol=1e-12)
