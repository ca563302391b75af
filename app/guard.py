"""What ``rmfc control`` stops itself at: how far the control point is from its path, the
joints' speeds and their position limits, as each status reports them."""

from __future__ import annotations

import math
from typing import Optional

import numpy as np

from rmfc.diagrams.arm_plant import ArmPlant
from rmfc.systems.lcm.joint_gravity import gravity_torque
from rmfc.diagrams.trajectory import MakePaulPath
from rmfc.scenario import Scenario


#: rad/s: the brake's rate, as the robot's hold (``HoldGains``): each joint's speed
#: decays as e^(-BRAKE t) through the model's mass matrix.
BRAKE = 20.0
#: When the brake ends: every joint slower than REST (rad/s, m/s), or after BRAKE_TIME s.
REST, BRAKE_TIME = 0.01, 0.5


class ControlGuard:
    """Checks the state each status reports against the scenario's ``guard`` bounds,
    and brakes the arm once one is passed.

    Plain steps: ``breach(t, q, v)`` takes the path time and the state and returns what
    is past its bound, or None; ``brake(q, v)`` the torques that stop the arm. The path error is |p_WC(q) - p_WC(path at t)| on the
    controller's own model (``arm``), the same the robot's monitor and the one-process
    run measure; a joint's speed is bounded by ``guard.max_joint_velocity`` and by the
    model's own velocity limit, whichever is lower; a joint's position by the model's
    limits less ``guard.joint_limit_margin``.

    Args:
        scenario: the run's scenario (its path, ``guard`` and sensor period).
        arm: the controller's model of the arm (``MakeControllerModel(scenario).arm``).
    """

    def __init__(self, scenario: Scenario, arm: ArmPlant):
        plant, bounds = arm.plant, scenario.guard
        self._plant, self._C = plant, arm.control_point
        self._B_T = plant.MakeActuationMatrix().T
        self._context = plant.CreateDefaultContext()  # scratch cache only
        path = MakePaulPath(scenario)
        self._dS = scenario.sensor.period
        horizon = path.duration + scenario.trajectory.settle_time
        self._path = path.sample(self._dS * np.arange(math.ceil(horizon / self._dS) + 1)).p  # past its end: the last row
        self._max_path_error = bounds.max_path_error
        self._brake_step = bounds.brake_torque_rate * self._dS  # per status
        self._v_max = np.minimum(bounds.max_joint_velocity, plant.GetVelocityUpperLimits())
        self._lower = plant.GetPositionLowerLimits() + bounds.joint_limit_margin
        self._upper = plant.GetPositionUpperLimits() - bounds.joint_limit_margin
        joints = [plant.get_joint(i) for i in plant.GetJointIndices()]
        self._joints = [j.name() for j in sorted((j for j in joints if j.num_velocities()), key=lambda j: j.velocity_start())]

    def position(self, q):
        """p_WC(q) (m) on the model."""
        self._plant.SetPositions(self._context, q)
        return self._C.CalcPoseInWorld(self._context).translation()

    def path_error(self, t: float, q) -> float:
        """|p_WC(q) - p_WC(path at t)| (m), t the path time (s)."""
        k = min(max(round(t / self._dS), 0), len(self._path) - 1)
        return float(np.linalg.norm(self.position(q) - self._path[k]))

    def breach(self, t: float, q, v) -> Optional[str]:
        """The first bound passed at path time t, as ``<what> at t = <t> s (<value> > <bound>)``,
        or None."""
        where = f"at t = {t:.3f} s"
        error = self.path_error(t, q)
        if error > self._max_path_error:
            return f"path_error {where} ({error:.4g} > {self._max_path_error:.4g} m)"
        speed = np.abs(v) - self._v_max
        j = int(np.argmax(speed))
        if speed[j] > 0:
            return f"joint_velocity of {self._joints[j]} {where} ({abs(v[j]):.4g} > {self._v_max[j]:.4g})"
        past = np.maximum(q - self._upper, self._lower - q)
        j = int(np.argmax(past))
        if past[j] > 0:
            bound = self._upper[j] if q[j] > self._upper[j] else self._lower[j]
            return f"joint_limit of {self._joints[j]} {where} (q = {q[j]:.4g}, limit {bound:.4g})"
        return None

    def brake(self, q, v, with_gravity: bool, previous):
        """The torques that stop the arm where it is: ``M(q) (-BRAKE v)``, each joint at
        the same rate whatever its inertia, plus the model's g(q) ``with_gravity`` (this
        project's protocol; FCI adds its own), reached from the ``previous`` command's
        torques at ``guard.brake_torque_rate`` at most, a jump the robot would refuse."""
        g = gravity_torque(self._plant, self._context, self._B_T, q)
        M = self._plant.CalcMassMatrix(self._context)
        target = self._B_T @ (M @ (-BRAKE * np.asarray(v))) + (g if with_gravity else 0.0)
        return previous + np.clip(target - previous, -self._brake_step, self._brake_step)
