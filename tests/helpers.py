"""What several tests share: the repository's paths, the paper's arm, a run's state log,
runs made up of drawn or planned logs (no simulation), and the guard for a dependency
that `make test` installs."""

import importlib
import os
from pathlib import Path

import numpy as np
import pytest
from pydrake.math import RigidTransform
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import FixedOffsetFrame, RevoluteJoint, SpatialInertia
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from rmfc.app.simulate import ContactLogs, RunResult
from rmfc.contact_task import ContactPlan, face_normal
from rmfc.diagrams.arm_plant import AddArmPlant
from rmfc.scenario import Scenario, set_point_pose
from rmfc.systems.stages.jacobian_transpose_map import JacobianTransposeMap

TESTS = Path(__file__).resolve().parent
REPO = TESTS.parent
REFERENCE = TESTS / "reference"


def make_arm(payload_mass=3.0, p_SP=(0.0, 0.0, 0.1108), time_step=0.0):
    """The Stanford arm with a payload, and the built diagram of plant + scene graph.

    Continuous by default: its reaction forces are computed from the context at hand.
    """
    scenario = Scenario().with_(
        **{"payload.mass": payload_mass, "payload.p_SP": list(p_SP), "plant.time_step": time_step}
    )
    builder = DiagramBuilder()
    arm = AddArmPlant(builder, scenario)
    return arm, builder.Build()


def random_q(plant, rng):
    lower, upper = plant.GetPositionLowerLimits(), plant.GetPositionUpperLimits()
    return rng.uniform(lower, upper)


def missing_dependency(reason: str):
    """Skips a test whose dependency `make test` installs but this machine lacks; under
    CI=true, where `make test` must have installed it, fails instead."""
    if os.environ.get("CI", "").lower() == "true":
        pytest.fail(f"{reason} (CI=true: make test installs it, so this is a failure)")
    pytest.skip(reason)


def require_module(name: str):
    """``importlib.import_module(name)``, or ``missing_dependency`` when it is not installed."""
    try:
        return importlib.import_module(name)
    except ImportError:
        missing_dependency(f"{name} is not installed (pip install -e '.[test,dask]')")


def spatial_chain(n):
    """n revolute joints with axes cycling through x, y, z: a spatial serial chain."""
    plant = MultibodyPlant(0.0)
    parent = plant.world_frame()
    for i in range(n):
        body = plant.AddRigidBody(
            f"link{i}", SpatialInertia.SolidBoxWithMass(1.0, 0.05, 0.05, 0.2).Shift([0, 0, -0.1])
        )
        axis = np.eye(3)[i % 3]
        joint = plant.AddJoint(
            RevoluteJoint(f"joint{i}", parent, body.body_frame(), axis)
        )
        plant.AddJointActuator(f"actuator{i}", joint)
        parent = plant.AddFrame(
            FixedOffsetFrame(f"tip{i}", body.body_frame(), RigidTransform([0, 0, 0.2]))
        )
    plant.Finalize()
    return plant, parent


def check_power_balance(plant, S, rng, q_sampler=None):
    """tau . v = F . V_S for random states and wrenches: J^T maps power exactly."""
    dut = JacobianTransposeMap(plant, S)
    context = dut.CreateDefaultContext()
    plant_context = plant.CreateDefaultContext()
    for _ in range(10):
        q = q_sampler() if q_sampler else rng.uniform(-np.pi, np.pi, plant.num_positions())
        v = rng.normal(size=plant.num_velocities())
        F = rng.normal(size=6)
        dut.GetInputPort("estimated_state").FixValue(context, np.concatenate([q, v]))
        dut.GetInputPort("F_S_applied").FixValue(context, F)
        tau = dut.GetOutputPort("actuation").Eval(context)
        plant.SetPositionsAndVelocities(plant_context, np.concatenate([q, v]))
        V_WS_W = S.CalcSpatialVelocityInWorld(plant_context)
        R_SW = S.CalcPoseInWorld(plant_context).rotation().inverse()
        V_S = np.concatenate([R_SW @ V_WS_W.rotational(), R_SW @ V_WS_W.translational()])
        np.testing.assert_allclose(tau @ v, F @ V_S, rtol=1e-10, atol=1e-12)


def state_log(diagram, seconds):
    """The ``state_log`` of a diagram of ``MakeRmfcDiagram``, simulated for ``seconds``."""
    simulator = Simulator(diagram)
    simulator.AdvanceTo(seconds)
    return diagram.GetSubsystemByName("state_log").FindLog(simulator.get_context()).data()


def synthetic_run(scenario, t, rng, **fields):
    """A RunResult of ``scenario`` sampled at ``t`` whose logs are ``rng``'s draws, not a
    run's: errors of about 1 mm and 1 mrad, six joints' torques, wrenches of about 10 N;
    ``fields`` replace any of them."""
    k = len(t)
    actuation = rng.normal(size=(6, k))
    drawn = dict(
        p_error=1e-3 * rng.normal(size=(3, k)), angle_error=1e-3 * rng.uniform(size=k), actuation=actuation,
        applied_actuation=actuation, F_S_desired=10 * rng.normal(size=(6, k)), F_S_observed=10 * rng.normal(size=(6, k)),
        F_S_applied=10 * rng.normal(size=(6, k)), dropouts=0, motion_end=0.8 * t[-1], diverged=None, wall_s=0.0)
    return RunResult(scenario=scenario, t=t, **{**drawn, **fields})


def planned_contact_run(scenario, rng):
    """A ``synthetic_run`` of a contact task whose contact logs are its plan's: from the
    nominal contact on, the face pushes back with exactly the commanded force along its
    true normal, sampled every dS, through every phase to the end of the lift."""
    plan = ContactPlan(scenario.contact, set_point_pose(scenario, 0))
    t_c, p_c = plan.nominal_contact_time, plan.nominal_contact_point
    t = np.arange(0.0, plan.duration, scenario.sensor.period)
    _, selection, force, phase = plan.at(t, t_c, p_c)
    contact = ContactLogs(np.outer(face_normal(scenario.contact, true=True), force), np.vstack([selection, force]),
                          phase, (t_c, p_c))
    return synthetic_run(scenario, t, rng, contact=contact)
