"""Stage 5, the Jacobian-transpose map: the power it passes on is the power it takes."""

import pytest

from helpers import check_power_balance, random_q, spatial_chain


@pytest.mark.parametrize("n", [3, 6, 9, 14])
def test_power_balance_tau_dot_qdot_equals_F_dot_V(n, rng):
    plant, tip = spatial_chain(n)
    check_power_balance(plant, tip, rng)


def test_power_balance_on_the_stanford_arm(arm, rng):
    check_power_balance(arm.plant, arm.sensor_frame, rng, q_sampler=lambda: random_q(arm.plant, rng))
