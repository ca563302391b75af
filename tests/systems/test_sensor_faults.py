"""Wrist-sensor faults: each does what it says, reproducibly."""

import numpy as np

from rmfc.scenario import SensorConfig
from rmfc.sensor_faults import SensorFaults
from rmfc.systems.sensors.paper_wrist_sensor import PaperWristSensor

CLEAN = np.array([0.5, -0.2, 0.1, 1.0, -3.0, 30.0])


def _readings(faults, n=20000):
    held, out, dropped = CLEAN, [], 0
    for k in range(n):
        held, lost = faults.apply(CLEAN, held, k)
        out.append(held)
        dropped += lost
    return np.array(out), dropped


def test_noise_has_the_given_sigma_per_axis_and_zero_mean():
    sigma = np.array([0.01, 0.02, 0.03, 0.1, 0.2, 0.3])
    readings, _ = _readings(SensorFaults.from_config(SensorConfig(noise_sigma=list(sigma))))
    error = readings - CLEAN
    # 20000 samples: the sample sigma is within ~1.5 % and the mean within 4 sigma/sqrt(n).
    np.testing.assert_allclose(error.std(axis=0), sigma, rtol=0.03)
    np.testing.assert_allclose(error.mean(axis=0), 0, atol=4 * sigma.max() / np.sqrt(len(error)))


def test_bias_is_added_and_saturation_caps_the_reading():
    # The bias moves an unsaturated axis (x force: 1.0 + 0.5) and a saturated one (z
    # force: 30 + 5, capped at 20); the y force is capped without a bias.
    faults = SensorFaults.from_config(
        SensorConfig(bias=[0, 0.1, 0, 0.5, 0, 5.0], saturation=[1, 1, 1, 2, 2, 20.0])
    )
    reading, dropped = faults.apply(CLEAN, CLEAN, 0)
    np.testing.assert_allclose(reading, [0.5, -0.1, 0.1, 1.5, -2.0, 20.0], rtol=1e-15)
    assert not dropped


def test_dropout_loses_the_given_share_and_holds_the_last_reading():
    faults = SensorFaults.from_config(SensorConfig(dropout_probability=0.2, noise_sigma=[1e-3] * 6))
    readings, dropped = _readings(faults)
    np.testing.assert_allclose(dropped / len(readings), 0.2, atol=0.01)
    repeats = np.sum(np.all(readings[1:] == readings[:-1], axis=1))
    assert repeats == dropped - np.all(readings[0] == CLEAN)  # each loss repeats a sample


def test_draws_are_reproducible_from_seed_and_tick():
    a, b = SensorFaults(noise_sigma=np.ones(6), seed=3), SensorFaults(noise_sigma=np.ones(6), seed=3)
    np.testing.assert_array_equal(a.apply(CLEAN, CLEAN, 17)[0], b.apply(CLEAN, CLEAN, 17)[0])
    assert not np.array_equal(a.apply(CLEAN, CLEAN, 17)[0], a.apply(CLEAN, CLEAN, 18)[0])


def test_sensor_counts_dropped_samples(arm):
    faults = SensorFaults(dropout_probability=0.5)
    dut = PaperWristSensor(arm.plant, arm.sensor_frame, arm.load, 1e-3, np.zeros(6), faults=faults)
    context = dut.CreateDefaultContext()
    q = 0.5 * (arm.plant.GetPositionLowerLimits() + arm.plant.GetPositionUpperLimits())
    dut.get_input_port().FixValue(context, np.concatenate([q, np.zeros(6)]))
    lost = 0
    for k in range(40):
        context.SetTime(k * 1e-3)
        lost += faults.apply(np.zeros(6), np.zeros(6), k)[1]
        context.SetDiscreteState(dut.EvalUniquePeriodicDiscreteUpdate(context))
    np.testing.assert_allclose(dut.GetOutputPort("dropouts").Eval(context), [lost], rtol=0)
    assert 10 < lost < 30
