"""Tests of the Stanford arm model (models/stanford_arm.urdf) against the spec's DH table."""

import xml.etree.ElementTree as ET

import numpy as np
import pytest
from pydrake.math import RigidTransform
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph, MultibodyPlant
from pydrake.multibody.tree import JointActuatorIndex
from pydrake.systems.framework import DiagramBuilder

from rmfc.models import MODELS_DIR, STANFORD_ARM_URL, add_rmfc_package
from rmfc.models import generate_stanford_arm as gen

# ---------------------------------------------------------------------------
# The spec's table, typed in independently of the generator.
# (type, d, a, alpha, theta_offset, lower, upper, mass, com, I about COM, reflected)
# ---------------------------------------------------------------------------
D2R = np.pi / 180
SPEC = [
    ("R", 0.412, 0, -np.pi / 2, 0, -170 * D2R, 170 * D2R, 9.29,
     (0, 0.0175, -0.1105), (0.276, 0.255, 0.071), 0.953),
    ("R", 0.154, 0, np.pi / 2, 0, -170 * D2R, 170 * D2R, 5.01,
     (0, -0.1054, 0), (0.108, 0.018, 0.100), 2.193),
    ("P", None, 0, 0, -np.pi / 2, 0.3048, 1.27, 4.25,
     (0, 0, -0.6447), (2.51, 2.51, 0.006), 0.782),
    ("R", 0, 0, -np.pi / 2, 0, -170 * D2R, 170 * D2R, 1.08,
     (0, 0.0092, -0.0054), (0.002, 0.001, 0.001), 0.106),
    ("R", 0, 0, np.pi / 2, 0, -135 * D2R, 135 * D2R, 0.63,
     (0, 0, 0.0566), (0.003, 0.003, 0.0004), 0.097),
    ("R", 0, 0, 0, 0, -170 * D2R, 170 * D2R, 0.51,
     (0, 0, 0.1554), (0.013, 0.013, 0.0003), 0.020),
]
FLANGE = 0.263
HAND_MASS = 0.5
HAND_SIZE = (0.05, 0.05, 0.06)
LINKS = [f"link{i}" for i in range(1, 7)]
JOINTS = [f"joint{i}" for i in range(1, 7)]
TOL = 1e-9


def _rz(t):
    c, s = np.cos(t), np.sin(t)
    T = np.eye(4)
    T[:2, :2] = [[c, -s], [s, c]]
    return T


def _rx(t):
    c, s = np.cos(t), np.sin(t)
    T = np.eye(4)
    T[1:3, 1:3] = [[c, -s], [s, c]]
    return T


def _tz(d):
    T = np.eye(4)
    T[2, 3] = d
    return T


def _tx(a):
    T = np.eye(4)
    T[0, 3] = a
    return T


def dh_fk(q):
    """Poses X_0i (4x4), i = 0..6, by standard DH from the spec table."""
    X = [np.eye(4)]
    for (kind, d, a, alpha, off, *_), qi in zip(SPEC, q):
        theta, dd = (off + qi, d) if kind == "R" else (off, qi)
        X.append(X[-1] @ _rz(theta) @ _tz(dd) @ _tx(a) @ _rx(alpha))
    return X


def random_qs(n, seed=0):
    rng = np.random.default_rng(seed)
    lo = np.array([r[5] for r in SPEC])
    hi = np.array([r[6] for r in SPEC])
    return lo + (hi - lo) * rng.random((n, 6))


def build(time_step=0.0, url=STANFORD_ARM_URL):
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlantSceneGraph(builder, time_step)
    parser = Parser(plant)
    add_rmfc_package(parser)
    (model,) = parser.AddModelsFromUrl(url)
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName("base", model))
    plant.Finalize()
    diagram = builder.Build()
    return diagram, plant, scene_graph


@pytest.fixture(scope="module")
def arm():
    return build(0.0)


def test_generated_file_is_up_to_date():
    assert (MODELS_DIR / "stanford_arm.urdf").read_text() == gen.urdf_text()


def test_generator_table_matches_spec():
    assert len(gen.DH_TABLE) == 6
    for j, (kind, d, a, alpha, off, lo, hi, m, com, inertia, rotor) in zip(gen.DH_TABLE, SPEC):
        assert j.type == kind
        assert j.d == (0.0 if d is None else d)
        assert (j.a, j.alpha, j.theta_offset) == (a, alpha, off)
        np.testing.assert_allclose([j.lower, j.upper], [lo, hi], rtol=1e-15, atol=0)
        assert j.mass == m
        assert j.com == com
        assert j.inertia == inertia
        assert j.rotor_inertia == rotor
    assert gen.FLANGE_OFFSET == FLANGE
    assert gen.HAND_MASS == HAND_MASS and gen.HAND_SIZE == HAND_SIZE


def test_urdf_structure():
    root = ET.fromstring(gen.urdf_text())
    links = [e.get("name") for e in root.findall("link")]
    assert links == ["base", *LINKS, "hand"]
    assert "world" not in links
    joints = {e.get("name"): e for e in root.findall("joint")}
    assert list(joints) == [*JOINTS, "wrist_sensor_weld"]
    for i, name in enumerate(JOINTS):
        assert joints[name].get("type") == ("prismatic" if i == 2 else "revolute")
        assert float(joints[name].find("limit").get("effort")) >= 1e3
        assert float(joints[name].find("limit").get("velocity")) > 0
    weld = joints["wrist_sensor_weld"]
    assert weld.get("type") == "fixed"
    assert weld.find("parent").get("link") == "link6"
    assert weld.find("child").get("link") == "hand"


def test_parses_via_package_url(arm):
    _, plant, _ = arm
    parser = Parser(MultibodyPlant(0.0))
    add_rmfc_package(parser)
    add_rmfc_package(parser)  # idempotent
    assert parser.package_map().GetPath("rmfc") == str(MODELS_DIR)
    assert parser.package_map().ResolveUrl(STANFORD_ARM_URL) == str(
        MODELS_DIR / "stanford_arm.urdf")
    assert plant.num_positions() == 6 and plant.num_velocities() == 6
    for name in ["base", *LINKS, "hand"]:
        plant.GetBodyByName(name)


@pytest.mark.parametrize("time_step", [0.0, 1e-3])
def test_forward_kinematics_matches_dh(time_step):
    _, plant, _ = build(time_step)
    ctx = plant.CreateDefaultContext()
    W = plant.world_frame()
    frames = [plant.GetFrameByName("base")] + [plant.GetFrameByName(n) for n in LINKS]
    hand = plant.GetBodyByName("hand").body_frame()
    for q in random_qs(25, seed=1 + int(time_step * 1e3)):
        plant.SetPositions(ctx, q)
        X_dh = dh_fk(q)
        for i, frame in enumerate(frames):
            X = frame.CalcPose(ctx, W).GetAsMatrix4()
            np.testing.assert_allclose(X[:3, 3], X_dh[i][:3, 3], rtol=0, atol=TOL,
                                       err_msg=f"position of DH frame {i}, q={q}")
            np.testing.assert_allclose(X[:3, :3], X_dh[i][:3, :3], rtol=0, atol=TOL,
                                       err_msg=f"rotation of DH frame {i}, q={q}")
        X_WE = X_dh[6] @ _tz(FLANGE)
        X = hand.CalcPose(ctx, W).GetAsMatrix4()
        np.testing.assert_allclose(X[:3, 3], X_WE[:3, 3], rtol=0, atol=TOL)
        np.testing.assert_allclose(X[:3, :3], X_WE[:3, :3], rtol=0, atol=TOL)


def test_known_configuration():
    """A hand-checked pose: q = 0 except q3, boom straight up, wrist straight."""
    _, plant, _ = build()
    ctx = plant.CreateDefaultContext()
    q3 = 0.5
    plant.SetPositions(ctx, [0, 0, q3, 0, 0, 0])
    X_WE = plant.GetBodyByName("hand").body_frame().CalcPoseInWorld(ctx)
    np.testing.assert_allclose(X_WE.translation(), [0, 0.154, 0.412 + q3 + FLANGE],
                               rtol=0, atol=TOL)
    # theta3 = -pi/2 about the vertical boom axis: x_E = -y_W, y_E = x_W, z_E = z_W.
    np.testing.assert_allclose(X_WE.rotation().matrix(), [[0, 1, 0], [-1, 0, 0], [0, 0, 1]],
                               rtol=0, atol=TOL)


def test_joints_and_limits(arm):
    _, plant, _ = arm
    for i, (name, row) in enumerate(zip(JOINTS, SPEC)):
        joint = plant.GetJointByName(name)
        assert joint.type_name() == ("prismatic" if row[0] == "P" else "revolute")
        assert joint.position_start() == i and joint.velocity_start() == i
        assert joint.parent_body().name() == ("base" if i == 0 else LINKS[i - 1])
        assert joint.child_body().name() == LINKS[i]
        np.testing.assert_allclose(joint.position_lower_limits(), [row[5]], rtol=1e-15, atol=0)
        np.testing.assert_allclose(joint.position_upper_limits(), [row[6]], rtol=1e-15, atol=0)
        assert joint.velocity_upper_limits()[0] > 0
    np.testing.assert_allclose(plant.GetJointByName("joint5").position_upper_limits(),
                               [np.deg2rad(135)], rtol=1e-15)
    np.testing.assert_allclose(plant.GetJointByName("joint3").position_lower_limits(),
                               [0.3048], rtol=0, atol=0)
    weld = plant.GetJointByName("wrist_sensor_weld")
    assert weld.type_name() == "weld"
    assert weld.parent_body().name() == "link6" and weld.child_body().name() == "hand"
    X_6E = weld.frame_on_parent().GetFixedPoseInBodyFrame().multiply(
        weld.frame_on_child().GetFixedPoseInBodyFrame().inverse())
    np.testing.assert_allclose(X_6E.GetAsMatrix4(), _tz(FLANGE), rtol=0, atol=1e-15)


def test_masses_and_inertias(arm):
    _, plant, _ = arm
    ctx = plant.CreateDefaultContext()
    masses = []
    for name, row in zip(LINKS, SPEC):
        body = plant.GetBodyByName(name)
        assert body.default_mass() == row[7]
        masses.append(body.default_mass())
        M_BBo_B = body.default_spatial_inertia()
        np.testing.assert_allclose(M_BBo_B.get_com(), row[8], rtol=0, atol=1e-15)
        I_com = M_BBo_B.Shift(M_BBo_B.get_com()).CalcRotationalInertia().CopyToFullMatrix3()
        np.testing.assert_allclose(I_com, np.diag(row[9]), rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(sum(masses), 20.77, rtol=1e-14)
    hand = plant.GetBodyByName("hand")
    assert hand.default_mass() == HAND_MASS
    M = hand.default_spatial_inertia()
    np.testing.assert_allclose(M.get_com(), [0, 0, 0.03], rtol=0, atol=1e-15)
    a, b, c = HAND_SIZE
    I_box = HAND_MASS / 12 * np.diag([b * b + c * c, a * a + c * c, a * a + b * b])
    np.testing.assert_allclose(M.Shift(M.get_com()).CalcRotationalInertia().CopyToFullMatrix3(),
                               I_box, rtol=1e-12, atol=1e-15)

    # Mass centres in the world at random configurations.
    for q in random_qs(5, seed=7):
        plant.SetPositions(ctx, q)
        X_dh = dh_fk(q)
        for i, (name, row) in enumerate(zip(LINKS, SPEC)):
            body = plant.GetBodyByName(name)
            p_W = body.EvalPoseInWorld(ctx).multiply(body.CalcCenterOfMassInBodyFrame(ctx))
            p_dh = (X_dh[i + 1] @ np.array([*row[8], 1.0]))[:3]
            np.testing.assert_allclose(p_W, p_dh, rtol=0, atol=TOL)
        p_hand = (X_dh[6] @ _tz(FLANGE) @ np.array([0, 0, 0.03, 1.0]))[:3]
        hand_W = hand.EvalPoseInWorld(ctx).multiply(hand.CalcCenterOfMassInBodyFrame(ctx))
        np.testing.assert_allclose(hand_W, p_hand, rtol=0, atol=TOL)
        # Whole model's mass centre by the plant (the welded base at its fixed place).
        base = plant.GetBodyByName("base")
        m_base = base.default_mass()
        p_sum = (sum(row[7] * (X_dh[i + 1] @ np.array([*row[8], 1.0]))[:3]
                     for i, row in enumerate(SPEC)) + HAND_MASS * p_hand
                 + m_base * base.default_spatial_inertia().get_com())
        np.testing.assert_allclose(
            plant.CalcCenterOfMassPositionInWorld(ctx, [base.model_instance()]),
            p_sum / (20.77 + HAND_MASS + m_base), rtol=0, atol=TOL)


def test_reflected_rotor_inertia(arm):
    _, plant, _ = arm
    assert plant.num_actuators() == 6
    for i, row in enumerate(SPEC):
        act = plant.get_joint_actuator(JointActuatorIndex(i))
        assert act.name() == f"joint{i + 1}_actuator"
        assert act.joint().name() == JOINTS[i]
        assert act.default_rotor_inertia() == row[10]
        assert act.default_gear_ratio() == 1.0
        assert act.default_reflected_inertia() == row[10]
        assert act.effort_limit() >= 1e3
    B = plant.MakeActuationMatrix()
    np.testing.assert_array_equal(B, np.eye(6))

    reflected = np.array([row[10] for row in SPEC])
    ctx = plant.CreateDefaultContext()
    ctx0 = plant.CreateDefaultContext()
    for i in range(6):
        plant.get_joint_actuator(JointActuatorIndex(i)).SetRotorInertia(ctx0, 0.0)
    for q in random_qs(3, seed=11):
        plant.SetPositions(ctx, q)
        plant.SetPositions(ctx0, q)
        M = plant.CalcMassMatrix(ctx)
        M0 = plant.CalcMassMatrix(ctx0)
        np.testing.assert_allclose(M - M0, np.diag(reflected), rtol=0, atol=1e-12)
        # M0 is the rigid-body mass matrix: symmetric positive definite.
        np.testing.assert_allclose(M0, M0.T, rtol=0, atol=1e-12)
        assert np.all(np.linalg.eigvalsh(M0) > 0)


def test_geometry_and_self_collision_filter(arm):
    _, plant, scene_graph = arm
    inspector = scene_graph.model_inspector()
    collision = {}
    for name in ["base", *LINKS, "hand"]:
        body = plant.GetBodyByName(name)
        assert plant.GetVisualGeometriesForBody(body), name
        collision[name] = plant.GetCollisionGeometriesForBody(body)
        assert collision[name], name
    names = list(collision)
    for i, a in enumerate(names):
        for b in names[i + 1:]:
            for ga in collision[a]:
                for gb in collision[b]:
                    assert inspector.CollisionFiltered(ga, gb), (a, b)


def test_url_and_file_agree():
    """Parsing the file path gives the same model as the package URL."""
    _, plant_url, _ = build()
    builder = DiagramBuilder()
    plant_file, _ = AddMultibodyPlantSceneGraph(builder, 0.0)
    Parser(plant_file).AddModels(str(MODELS_DIR / "stanford_arm.urdf"))
    plant_file.WeldFrames(plant_file.world_frame(), plant_file.GetFrameByName("base"))
    plant_file.Finalize()
    q = random_qs(1, seed=3)[0]
    c1, c2 = plant_url.CreateDefaultContext(), plant_file.CreateDefaultContext()
    plant_url.SetPositions(c1, q)
    plant_file.SetPositions(c2, q)
    X1 = plant_url.GetBodyByName("hand").EvalPoseInWorld(c1)
    X2 = plant_file.GetBodyByName("hand").EvalPoseInWorld(c2)
    assert isinstance(X1, RigidTransform)
    np.testing.assert_array_equal(X1.GetAsMatrix4(), X2.GetAsMatrix4())
