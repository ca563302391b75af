"""Stage 3 (wrist gravity model) and the two wrist-sensor models, on a static payload."""

import numpy as np
import pytest
from pydrake.math import RigidTransform
from pydrake.multibody.tree import JacobianWrtVariable
from rmfc.load import LoadModel
from rmfc.systems.sensors.paper_wrist_sensor import PaperWristSensor
from rmfc.systems.sensors.physical_wrist_sensor import PhysicalWristSensor
from rmfc.systems.stages.wrist_gravity_model import WristGravityModel

from helpers import make_arm, random_q

G = 9.81
P_SM = np.array([0.03, -0.02, 0.11])  # an offset centre of mass, in S


def _expected(R_WS, mass, p_SM_S):
    """Force mg upward (in W), moment p x f: the arm holding a static mass."""
    f_S = R_WS.inverse() @ np.array([0, 0, mass * G])
    return np.cross(p_SM_S, f_S), f_S


def test_gravity_model_reads_mg_and_the_offset_moment(arm, rng):
    load = LoadModel(3.0, RigidTransform(P_SM), np.ones(3))
    dut = WristGravityModel(arm.plant, arm.sensor_frame, load)
    context = dut.CreateDefaultContext()
    plant_context = arm.plant.CreateDefaultContext()
    for _ in range(10):
        q = random_q(arm.plant, rng)
        dut.GetInputPort("estimated_state").FixValue(context, np.concatenate([q, np.zeros(6)]))
        F = dut.get_output_port().Eval(context)
        arm.plant.SetPositions(plant_context, q)
        R_WS = arm.sensor_frame.CalcPoseInWorld(plant_context).rotation()
        n_S, f_S = _expected(R_WS, 3.0, P_SM)
        np.testing.assert_allclose(np.linalg.norm(F[3:]), 3.0 * G, rtol=1e-14)
        np.testing.assert_allclose(F[3:], f_S, atol=1e-12)
        np.testing.assert_allclose(F[:3], n_S, atol=1e-12)


def test_gravity_model_takes_an_online_load_estimate_when_connected(arm, rng):
    dut = WristGravityModel(arm.plant, arm.sensor_frame, LoadModel(3.0, RigidTransform(P_SM), np.ones(3)))
    context = dut.CreateDefaultContext()
    q = random_q(arm.plant, rng)
    dut.GetInputPort("estimated_state").FixValue(context, np.concatenate([q, np.zeros(6)]))
    dut.GetInputPort("load_mass_com").FixValue(context, [5.0, 0.0, 0.0, 0.2])
    F = dut.get_output_port().Eval(context)
    plant_context = arm.plant.CreateDefaultContext()
    arm.plant.SetPositions(plant_context, q)
    n_S, f_S = _expected(arm.sensor_frame.CalcPoseInWorld(plant_context).rotation(), 5.0, [0, 0, 0.2])
    np.testing.assert_allclose(F, np.concatenate([n_S, f_S]), atol=1e-12)


@pytest.mark.parametrize("payload_mass", [1.0, 8.0])
def test_physical_sensor_reads_the_static_load(payload_mass, rng):
    # The cube's centre is offset from the flange axis: the load's COM is too.
    arm, diagram = make_arm(payload_mass, p_SP=(0.03, -0.02, 0.11))
    plant = arm.plant
    context = plant.GetMyMutableContextFromRoot(diagram.CreateDefaultContext())
    for _ in range(5):
        q = random_q(plant, rng)
        plant.SetPositions(context, q)
        # Hold the arm still: actuation cancels the generalized gravity forces.
        plant.get_actuation_input_port().FixValue(
            context, -plant.CalcGravityGeneralizedForces(context)
        )
        dut = PhysicalWristSensor(plant, arm.weld, 1e-3, np.zeros(6))
        dut_context = dut.CreateDefaultContext()
        dut.get_input_port().FixValue(
            dut_context, plant.get_reaction_forces_output_port().Eval(context)
        )
        F = dut.EvalUniquePeriodicDiscreteUpdate(dut_context).value()[:6]
        R_WS = arm.sensor_frame.CalcPoseInWorld(context).rotation()
        total = arm.load.mass
        np.testing.assert_allclose(total, payload_mass + 0.5, rtol=1e-14)
        n_S, f_S = _expected(R_WS, total, arm.load.X_SM.translation())
        np.testing.assert_allclose(np.linalg.norm(F[3:]), total * G, rtol=1e-9)
        np.testing.assert_allclose(F[3:], f_S, atol=1e-8)
        np.testing.assert_allclose(F[:3], n_S, atol=1e-8)


#: The paper sensor's reading, its second discrete-state group (after V_WM at the last sample).
READING = 1


def test_paper_sensor_at_rest_reads_the_weight_support(arm, rng):
    dut = PaperWristSensor(arm.plant, arm.sensor_frame, arm.load, 1e-3, np.zeros(6))
    context = dut.CreateDefaultContext()
    plant_context = arm.plant.CreateDefaultContext()
    q = random_q(arm.plant, rng)
    dut.get_input_port().FixValue(context, np.concatenate([q, np.zeros(6)]))
    reading = dut.EvalUniquePeriodicDiscreteUpdate(context).get_vector(READING).value()
    arm.plant.SetPositions(plant_context, q)
    R_WS = arm.sensor_frame.CalcPoseInWorld(plant_context).rotation()
    n_S, f_S = _expected(R_WS, arm.load.mass, arm.load.X_SM.translation())
    np.testing.assert_allclose(reading[3:], f_S, atol=1e-12)
    np.testing.assert_allclose(reading[:3], n_S, atol=1e-12)


def test_paper_sensor_differences_the_twist_in_W(arm, rng):
    """A pure acceleration of M along W's x, from rest: F_o = m a (eq. 20)."""
    dut = PaperWristSensor(arm.plant, arm.sensor_frame, arm.load, 1e-3, np.zeros(6), gravity=np.zeros(3))
    context = dut.CreateDefaultContext()
    q = random_q(arm.plant, rng)
    plant_context = arm.plant.CreateDefaultContext()
    arm.plant.SetPositions(plant_context, q)
    # Joint velocities that move M at 1 mm/s along W's x without rotating, after 1 ms.
    X_WS = arm.sensor_frame.CalcPoseInWorld(plant_context)
    p_SM_S = arm.load.X_SM.translation()
    J = arm.plant.CalcJacobianSpatialVelocity(
        plant_context, JacobianWrtVariable.kV, arm.sensor_frame, p_SM_S,
        arm.plant.world_frame(), arm.plant.world_frame(),
    )
    v = np.linalg.solve(J, [0, 0, 0, 1e-3, 0, 0])
    dut.get_input_port().FixValue(context, np.concatenate([q, v]))
    F = dut.EvalUniquePeriodicDiscreteUpdate(context).get_vector(READING).value()
    f_S = X_WS.rotation().inverse() @ np.array([arm.load.mass * 1e-3 / 1e-3, 0, 0])
    np.testing.assert_allclose(F[3:], f_S, atol=1e-10)
    np.testing.assert_allclose(F[:3], np.cross(p_SM_S, f_S), atol=1e-10)
