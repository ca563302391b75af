"""The many-joint arms: the iiwa-like 7-joint arm, the n-joint chains, their scenarios."""

import shutil
from pathlib import Path

import numpy as np
import pytest
from pydrake.multibody.tree import JointActuatorIndex
from pydrake.systems.framework import DiagramBuilder

from rmfc.diagrams.arm_plant import AddArmPlant
from rmfc.diagrams.rmfc_diagram import CheckScenario
from rmfc.models import IIWA_LIKE_URL, MODELS_DIR, chain, make_chain
from rmfc.models import generate_iiwa_like as iiwa
from rmfc.scenario import Scenario, load_scenario
from rmfc.systems.baselines.operational_space_controller import control_frame_jacobian

from helpers import REPO, check_power_balance, random_q

SCENARIOS = REPO / "scenarios"
TOL = 1e-9

# The iiwa-like arm, typed in independently of its generator: standard DH (a = 0).
IIWA_D = [0.36, 0.0, 0.42, 0.0, 0.40, 0.0, 0.0]
IIWA_ALPHA = [-np.pi / 2, np.pi / 2, np.pi / 2, -np.pi / 2, -np.pi / 2, np.pi / 2, 0.0]
IIWA_FLANGE = 0.126
IIWA_LIMITS_DEG = [170, 120, 170, 120, 170, 120, 175]
IIWA_MASSES = [4.0, 4.0, 3.0, 2.7, 1.7, 1.8, 0.3]
HAND_MASS = 0.5


def _rot(axis, angle):
    """4x4 rotation about a unit coordinate axis (Rodrigues)."""
    k = np.asarray(axis, dtype=float)
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    T = np.eye(4)
    T[:3, :3] = np.eye(3) + np.sin(angle) * K + (1 - np.cos(angle)) * K @ K
    return T


def _tz(d):
    T = np.eye(4)
    T[2, 3] = d
    return T


def _arm(model, n):
    """The arm of ``model`` (URL or file) as the diagrams load it: continuous, no load."""
    scenario = Scenario().with_(
        **{"plant.model": str(model), "plant.initial_q": [0.0] * n, "plant.time_step": 0.0}
    )
    return AddArmPlant(DiagramBuilder(), scenario)


@pytest.fixture(scope="module")
def iiwa_arm():
    return _arm(IIWA_LIKE_URL, 7)


def _assert_pose(plant, context, frame_name, X_expected):
    X = plant.GetFrameByName(frame_name).CalcPoseInWorld(context).GetAsMatrix4()
    np.testing.assert_allclose(X, X_expected, rtol=0, atol=TOL, err_msg=frame_name)


def test_generated_iiwa_file_is_up_to_date():
    assert (MODELS_DIR / "iiwa_like.urdf").read_text() == iiwa.urdf_text()


@pytest.mark.parametrize("n", chain.SHIPPED)
def test_shipped_chain_files_are_up_to_date(n):
    assert chain.shipped_path(n).read_text() == chain.chain_urdf_text(n)


def test_iiwa_joints_limits_and_actuators(iiwa_arm):
    plant = iiwa_arm.plant
    assert plant.num_positions() == 7 and plant.num_actuators() == 7
    for i, limit in enumerate(IIWA_LIMITS_DEG):
        joint = plant.GetJointByName(f"joint{i + 1}")
        assert joint.type_name() == "revolute"
        np.testing.assert_allclose(joint.position_upper_limits(), [np.radians(limit)], rtol=1e-15)
        np.testing.assert_allclose(joint.position_lower_limits(), [-np.radians(limit)], rtol=1e-15)
        actuator = plant.get_joint_actuator(JointActuatorIndex(i))
        assert actuator.joint().name() == joint.name()
        assert actuator.default_gear_ratio() == 1.0 and actuator.default_rotor_inertia() > 0
    weld = iiwa_arm.weld
    assert (weld.parent_body().name(), weld.child_body().name()) == ("link7", "hand")


def test_iiwa_masses(iiwa_arm):
    plant = iiwa_arm.plant
    masses = [plant.GetBodyByName(f"link{i}").default_mass() for i in range(1, 8)]
    np.testing.assert_allclose(masses, IIWA_MASSES, rtol=0, atol=0)
    np.testing.assert_allclose(iiwa_arm.arm_mass, sum(IIWA_MASSES), rtol=1e-14)
    assert plant.GetBodyByName("hand").default_mass() == HAND_MASS
    for i in range(1, 8):  # a physical rotational inertia about the COM
        M = plant.GetBodyByName(f"link{i}").default_spatial_inertia()
        assert M.Shift(M.get_com()).CalcRotationalInertia().CouldBePhysicallyValid()


def test_iiwa_forward_kinematics_matches_dh(iiwa_arm, rng):
    plant = iiwa_arm.plant
    context = plant.CreateDefaultContext()
    for _ in range(10):
        q = random_q(plant, rng)
        plant.SetPositions(context, q)
        X = np.eye(4)
        for i, (d, alpha, qi) in enumerate(zip(IIWA_D, IIWA_ALPHA, q)):
            X = X @ _rot([0, 0, 1], qi) @ _tz(d) @ _rot([1, 0, 0], alpha)
            _assert_pose(plant, context, f"link{i + 1}", X)
        _assert_pose(plant, context, "hand", X @ _tz(IIWA_FLANGE))


def test_iiwa_stands_straight_up_at_zero(iiwa_arm):
    context = iiwa_arm.plant.CreateDefaultContext()
    np.testing.assert_allclose(
        iiwa_arm.sensor_frame.CalcPoseInWorld(context).translation(),
        [0, 0, 0.36 + 0.42 + 0.40 + 0.126], rtol=0, atol=TOL,
    )


def test_power_balance_on_the_iiwa_like_arm(iiwa_arm, rng):
    plant = iiwa_arm.plant
    check_power_balance(plant, iiwa_arm.sensor_frame, rng, q_sampler=lambda: random_q(plant, rng))


@pytest.mark.parametrize("n", [3, 12])
def test_make_chain_writes_a_loadable_chain_of_n_actuated_joints(n, tmp_path):
    arm = _arm(make_chain(n, tmp_path / f"c{n}.urdf"), n)
    plant = arm.plant
    assert plant.num_positions() == n and plant.num_actuators() == n
    masses = [plant.GetBodyByName(f"link{i + 1}").default_mass() for i in range(n)]
    first = chain.LINEAR_DENSITY * chain.REACH / n
    np.testing.assert_allclose(masses, np.linspace(first, first / 2, n), rtol=1e-14)
    rotor = [plant.get_joint_actuator(JointActuatorIndex(i)).default_rotor_inertia() for i in range(n)]
    np.testing.assert_allclose(rotor, chain.ROTOR_INERTIA_PER_KG * np.array(masses), rtol=1e-14)
    assert plant.GetBodyByName("hand").default_mass() == HAND_MASS


def test_make_chain_defaults_to_a_fresh_file():
    path = make_chain(3)
    try:
        assert path.name == "chain3.urdf" and path.read_text() == chain.chain_urdf_text(3)
    finally:
        shutil.rmtree(path.parent)


def test_chain_forward_kinematics_is_a_product_of_z_y_y_rotations(tmp_path, rng):
    n, length = 7, 0.15
    plant = _arm(make_chain(n, tmp_path / "c.urdf", link_length=length, link_mass=1.0), n).plant
    context = plant.CreateDefaultContext()
    axes = [[0, 0, 1], [0, 1, 0], [0, 1, 0]]
    for _ in range(5):
        q = rng.uniform(-np.pi, np.pi, n)
        plant.SetPositions(context, q)
        X = np.eye(4)
        for i, qi in enumerate(q):
            X = X @ _tz(length if i else 0.0) @ _rot(axes[i % 3], qi)
            _assert_pose(plant, context, f"link{i + 1}", X)
        _assert_pose(plant, context, "hand", X @ _tz(length))


def test_chain_is_spatial():
    """With axes z, y, y the chain's Jacobian has full rank 6 at a generic pose."""
    arm = _arm(chain.shipped_path(12), 12)
    plant, context = arm.plant, arm.plant.CreateDefaultContext()
    plant.SetPositions(context, np.linspace(0.3, -0.4, 12))
    assert np.linalg.matrix_rank(control_frame_jacobian(plant, context, arm.sensor_frame)) == 6


@pytest.mark.parametrize("name, n", [("iiwa_like", 7), ("chain12", 12), ("chain24", 24), ("chain48", 48)])
def test_example_scenario_is_reachable_within_limits(name, n):
    scenario = load_scenario(SCENARIOS / f"{name}.yaml")
    assert scenario.trajectory.length_unit == "m" and len(scenario.plant.initial_q) == n
    CheckScenario(scenario)  # IK along the whole path within the joint limits, or raises
