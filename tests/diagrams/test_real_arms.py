"""The Panda and the UR5 of example-robot-data, completed by the scenario into stations:
the base welded, the fingers welded, actuators with the URDF's limits, the wrist sensor
mounted where the scenario says, and the sensor reading the load's weight."""

import numpy as np
import pytest
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.analysis import Simulator

from rmfc import MakeArmStation, load_scenario
from rmfc.diagrams.arm_model import Pose
from rmfc.diagrams.rmfc_diagram import CheckScenario
from rmfc.models import add_model_packages, example_robot_data_path
from rmfc.scenario import ScenarioError

G = 9.81
PANDA_HAND = 0.73 + 2 * 0.015  # kg: panda_hand and its two fingers (URDF)
RMFC_HAND = 0.5  # kg: models/wrist_hand.urdf
PANDA_URL = "package://example-robot-data/robots/panda_description/urdf/panda.urdf"


def test_example_robot_data_resolves_as_a_package():
    parser = Parser(MultibodyPlant(0.0))
    add_model_packages(parser)
    add_model_packages(parser)  # idempotent
    path = parser.package_map().ResolveUrl(PANDA_URL)
    assert path == str(example_robot_data_path() / "robots/panda_description/urdf/panda.urdf")


def _plant(station):
    return station.GetSubsystemByName("plant")


def _moving_joints(plant):
    joints = [plant.get_joint(j) for j in plant.GetJointIndices()]
    return [j.name() for j in joints if j.num_velocities() > 0]


def test_panda_drives_seven_joints_with_the_urdf_effort_limits_and_welds_its_fingers():
    plant = _plant(MakeArmStation(load_scenario("panda")))
    assert _moving_joints(plant) == [f"panda_joint{i}" for i in range(1, 8)]
    limits = [plant.get_joint_actuator(i).effort_limit() for i in plant.GetJointActuatorIndices()]
    np.testing.assert_allclose(limits, [87.0] * 4 + [12.0] * 3, rtol=0)
    assert plant.GetBodyByName("panda_link0").index() in {
        b.index() for b in plant.GetBodiesWeldedTo(plant.world_body())
    }


@pytest.mark.parametrize("arm, link", [("panda", "panda_link8"), ("ur5", "wrist_3_link")])
def test_the_hand_sits_on_the_sensor_link_at_the_sensor_pose(arm, link):
    scenario = load_scenario(arm)
    station = MakeArmStation(scenario)
    plant = _plant(station)
    context = plant.GetMyContextFromRoot(station.CreateDefaultContext())
    hand = plant.GetBodyByName(scenario.plant.hand_body).body_frame()
    X_LS = hand.CalcPose(context, plant.GetBodyByName(link).body_frame())
    np.testing.assert_allclose(X_LS.GetAsMatrix4(), Pose(scenario.plant.sensor_pose).GetAsMatrix4(), atol=1e-12)


def test_ur5_replaces_its_world_joint_and_keeps_its_transmissions():
    plant = _plant(MakeArmStation(load_scenario("ur5")))
    assert "world_joint" not in [plant.get_joint(j).name() for j in plant.GetJointIndices()]
    limits = [plant.get_joint_actuator(i).effort_limit() for i in plant.GetJointActuatorIndices()]
    np.testing.assert_allclose(limits, [150.0] * 3 + [28.0] * 3, rtol=0)


@pytest.mark.parametrize("arm, hand", [("panda", PANDA_HAND), ("ur5", RMFC_HAND)])
def test_a_held_arm_reads_the_weight_of_hand_and_cube_on_the_wrist_sensor(arm, hand):
    """Gravity compensation holds the arm still; the sampled sensor (the plant's reaction
    at the mounted weld, not the held initial value) then reads (m_hand + m_cube) g."""
    station = MakeArmStation(load_scenario(arm))
    plant = _plant(station)
    simulator = Simulator(station)
    context = simulator.get_mutable_context()
    plant_context = plant.GetMyContextFromRoot(context)
    station.GetInputPort("actuation").FixValue(context, -plant.CalcGravityGeneralizedForces(plant_context))
    simulator.AdvanceTo(0.0105)
    F = station.GetOutputPort("wrist_wrench").Eval(context)
    np.testing.assert_allclose(np.linalg.norm(F[3:]), (hand + 1.0) * G, rtol=1e-6)
    np.testing.assert_allclose(plant.GetVelocities(plant_context), 0.0, atol=1e-6)


@pytest.mark.parametrize(
    "overrides, message",
    [
        ({"plant.actuated_joints": ["panda_joint1", "elbow"]}, "plant.actuated_joints: no joint named 'elbow'"),
        ({"plant.sensor_link": "flange"}, "plant.sensor_link: no link named 'flange'"),
        ({"plant.actuated_joints": []}, "joint 'panda_finger_joint1' is not between the base and 'panda_hand' (list"),
    ],
)
def test_a_wrong_completion_is_named(overrides, message):
    with pytest.raises(ScenarioError, match=message.replace("(", r"\(").replace(")", r"\)")):
        CheckScenario(load_scenario("panda").with_(**overrides))


def test_generated_hand_file_is_up_to_date():
    from rmfc.models import MODELS_DIR, generate_hand

    assert (MODELS_DIR / "wrist_hand.urdf").read_text() == generate_hand.urdf_text()


def test_meshcat_draws_the_libraries_meshes():
    from pydrake.geometry import Meshcat, Role

    meshcat = Meshcat()
    station = MakeArmStation(load_scenario("panda"), meshcat)
    station.ForcedPublish(station.CreateDefaultContext())
    plant = _plant(station)
    inspector = station.GetSubsystemByName("scene_graph").model_inspector()
    link = plant.GetBodyByName("panda_link1")
    (geometry,) = plant.GetVisualGeometriesForBody(link)
    shape = inspector.GetShape(geometry)
    assert type(shape).__name__ == "Mesh"
    assert str(shape.source().path()) == str(example_robot_data_path() / "robots/panda_description/meshes/visual/link1.dae")
    assert inspector.GetProperties(geometry, Role.kIllustration) is not None
    assert meshcat.HasPath("/drake/visualizer/panda/panda_link1")
