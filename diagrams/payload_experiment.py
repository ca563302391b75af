"""Identifying the payload on the simulated arm: static poses, then an exciting motion.

The wrist sensor is read from the plant's sensor weld, through the scenario's sensor
faults (noise, bias), with the arm held still at each pose (actuation cancelling
gravity) or moved along joint sinusoids with exactly the inverse-dynamics torque (a
perfect joint tracker), so that the readings are what the physical sensor would give.
"""

from __future__ import annotations

import contextlib
import dataclasses
import itertools
import logging

import numpy as np
from pydrake.multibody.tree import MultibodyForces
from pydrake.multibody.tree import JacobianWrtVariable
from pydrake.math import RigidTransform
from pydrake.systems.framework import DiagramBuilder

from rmfc.diagrams.arm_plant import AddArmPlant
from rmfc.diagrams.controller_ports import MakeControllerModel
from rmfc.load import LoadModel
from rmfc.identify import MotionSample, identify_dynamic, identify_static
from rmfc.contact_config import NoContact
from rmfc.scenario import Scenario
from rmfc.sensor_faults import SensorFaults
from rmfc.systems.sensors.physical_wrist_sensor import joint_slot

# Wrist offsets (rad) of the static poses: 3 x 2 x 2 = 12 gravity directions in S.
WRIST_OFFSETS = list(itertools.product((-0.9, 0.0, 0.9), (-0.6, 0.6), (-1.2, 1.2)))


@dataclasses.dataclass
class Rig:
    """The true arm with its payload, continuous, to read the sensor at given states."""

    arm: object
    context: object  # the plant's context inside a built diagram
    faults: SensorFaults

    @staticmethod
    def of(scenario: Scenario) -> "Rig":
        # Continuous, so that reaction forces follow from the context at hand.
        builder = DiagramBuilder()
        # The experiment is in free space: a contact task's face is not in its way.
        arm = AddArmPlant(builder, dataclasses.replace(
            scenario, plant=dataclasses.replace(scenario.plant, time_step=0.0), contact=NoContact()))
        diagram = builder.Build()
        context = arm.plant.GetMyMutableContextFromRoot(diagram.CreateDefaultContext())
        rig = Rig(arm, context, SensorFaults.from_config(scenario.sensor))
        rig._diagram = diagram  # the plant's owner lives as long as the rig
        return rig

    def read(self, q, v, vdot, tick: int) -> np.ndarray:
        """The sensor's reading with the arm at (q, v) accelerating at vdot."""
        plant, context = self.arm.plant, self.context
        plant.SetPositionsAndVelocities(context, np.concatenate([q, v]))
        forces = MultibodyForces(plant)
        plant.CalcForceElementsContribution(context, forces)  # gravity
        tau = plant.CalcInverseDynamics(context, vdot, forces)
        plant.get_actuation_input_port().FixValue(context, plant.MakeActuationMatrix().T @ tau)
        clean = plant.get_reaction_forces_output_port().Eval(context)[joint_slot(plant, self.arm.weld)].get_coeffs()
        return self.faults.apply(clean, clean, tick)[0]


def static_poses(q0) -> list:
    """Twelve poses: the start pose with its last three joints turned."""
    poses = []
    for offsets in WRIST_OFFSETS:
        q = np.array(q0, dtype=float)
        q[-3:] += offsets
        poses.append(q)
    return poses


def static_readings(rig: Rig, poses):
    """(R_WS list, F_S list) with the arm held still at each pose."""
    n, R, F = rig.arm.plant.num_velocities(), [], []
    for k, q in enumerate(poses):
        F.append(rig.read(q, np.zeros(n), np.zeros(n), k))
        R.append(rig.arm.sensor_frame.CalcPoseInWorld(rig.context).rotation())
    return R, F


def motion_samples(rig: Rig, q0, duration=4.0, period=1e-3):
    """Samples along wrist sinusoids (amplitudes 0.8 rad, incommensurate frequencies)."""
    plant, S = rig.arm.plant, rig.arm.sensor_frame
    n = plant.num_velocities()
    freqs = np.zeros(n)
    freqs[-3:] = (0.7, 1.1, 1.7)  # Hz
    samples = []
    for k, t in enumerate(np.arange(0.0, duration, period)):
        w = 2 * np.pi * freqs
        q, v, vdot = q0 + 0.8 * np.sin(w * t), 0.8 * w * np.cos(w * t), -0.8 * w**2 * np.sin(w * t)
        F = rig.read(q, v, vdot, k)
        R_WS = S.CalcPoseInWorld(rig.context).rotation()
        R_SW = R_WS.inverse()
        V = S.CalcSpatialVelocityInWorld(rig.context)
        J = plant.CalcJacobianSpatialVelocity(rig.context, JacobianWrtVariable.kV, S, np.zeros(3), plant.world_frame(), plant.world_frame())
        bias = plant.CalcBiasSpatialAcceleration(rig.context, JacobianWrtVariable.kV, S, np.zeros(3), plant.world_frame(), plant.world_frame())
        A = J @ vdot + bias.get_coeffs()
        samples.append(MotionSample(R_WS, R_SW @ V.rotational(), R_SW @ A[:3], R_SW @ A[3:], F))
    return samples


@contextlib.contextmanager
def _quiet_drake():
    """Drake warns that a continuous plant ignores joint limits: true, and moot here."""
    drake_log = logging.getLogger("drake")
    level = drake_log.level
    drake_log.setLevel(logging.ERROR)
    try:
        yield
    finally:
        drake_log.setLevel(level)


def identify_payload(scenario: Scenario, q0, dynamic: bool = False):
    """(static estimate, dynamic estimate or None, true load) beyond the sensor."""
    with _quiet_drake():
        rig = Rig.of(scenario)
        g_W = rig.arm.gravity()
        static = identify_static(*static_readings(rig, static_poses(q0)), gravity_W=g_W)
        moving = identify_dynamic(motion_samples(rig, np.asarray(q0)), gravity_W=g_W) if dynamic else None
    return static, moving, rig.arm.load


def IdentifiedLoad(scenario: Scenario) -> LoadModel:
    """The load a controller with ``payload.source: identified`` is built with: mass and
    centre of mass from static poses on the simulated arm, run before the controller is
    built; orientation and inertia as the controller's model has them."""
    model = MakeControllerModel(scenario)
    static = identify_payload(scenario, model.q0)[0]
    load = model.arm.load
    return LoadModel(static.mass, RigidTransform(load.X_SM.rotation(), static.com), load.I_M)
