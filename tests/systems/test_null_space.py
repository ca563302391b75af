"""The null-space posture term does not disturb the wrist, for n > 6; it vanishes for n = 6."""

import numpy as np
import pytest
from pydrake.multibody.tree import JacobianWrtVariable

from rmfc.systems.extensions.null_space_posture import NullSpacePosture

from helpers import random_q, spatial_chain


def _term(plant, frame, x, projector):
    dut = NullSpacePosture(plant, frame, np.zeros(plant.num_positions()), 20.0, 4.0, projector)
    context = dut.CreateDefaultContext()
    dut.get_input_port().FixValue(context, x)
    return dut.get_output_port().Eval(context)


def _jacobian_and_mass(plant, frame, x):
    context = plant.CreateDefaultContext()
    plant.SetPositionsAndVelocities(context, x)
    J = plant.CalcJacobianSpatialVelocity(context, JacobianWrtVariable.kV, frame, np.zeros(3), plant.world_frame(), frame)
    return J, plant.CalcMassMatrix(context)


@pytest.mark.parametrize("n", [9, 14])
def test_simple_projector_is_orthogonal_to_the_wrist_and_dynamic_one_leaves_it_still(n, rng):
    plant, tip = spatial_chain(n)
    for _ in range(5):
        x = np.concatenate([rng.uniform(-2, 2, n), rng.normal(size=n)])
        J, M = _jacobian_and_mass(plant, tip, x)
        simple, dynamic = _term(plant, tip, x, "simple"), _term(plant, tip, x, "dynamic")
        assert np.linalg.norm(simple) > 1e-3 and np.linalg.norm(dynamic) > 1e-3
        # The simple term lies in J's null space; the dynamic one accelerates S not at all.
        np.testing.assert_allclose(J @ simple, 0, atol=1e-9 * np.linalg.norm(simple))
        np.testing.assert_allclose(J @ np.linalg.solve(M, dynamic), 0, atol=1e-9 * np.linalg.norm(dynamic))


def test_vanishes_on_the_six_joint_stanford_arm(arm, rng):
    x = np.concatenate([random_q(arm.plant, rng), rng.normal(size=6)])
    for projector in ("simple", "dynamic"):
        np.testing.assert_allclose(_term(arm.plant, arm.sensor_frame, x, projector), 0, atol=1e-8)
