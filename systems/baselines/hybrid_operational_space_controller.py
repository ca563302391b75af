"""Baseline: the operational-space controller with the face's normal under force control
(hybrid OSC), the force closed on the wrist sensor as RMFC closes it (docs/contact.md)."""

from __future__ import annotations

import dataclasses
from typing import ClassVar

import numpy as np

from rmfc.contact_task import pressed_force
from rmfc.controller_common import ControllerCommon
from rmfc.systems.baselines.operational_space_controller import (
    HeldUpdate,
    OperationalSpaceController,
    OscStep,
    TaskSpaceController,
)


class HybridOscStep(OscStep):
    """The hybrid OSC's arithmetic, framework apart (``HybridOperationalSpaceController``
    gives the formulas and takes the same arguments): ``step(plant_context, x,
    X_WC_desired, V_WC_desired, A_WC_desired, force_command, z)`` -> actuation, and z's
    update every servo period (``held``: ``integrate``)."""

    reads = OscStep.reads + ("force_command",)

    def __init__(self, plant, control_frame, wn: float, sensor_frame, n_W, normal_damping: float,
                 damping_time: float, servo_period: float, offset: float, posture_q=None, posture_gain=5.0):
        super().__init__(plant, control_frame, wn, posture_q, posture_gain)
        self._S = sensor_frame
        self._n_W = np.asarray(n_W, float) / np.linalg.norm(n_W)
        self._b, self._tau = normal_damping, damping_time
        self.held = HeldUpdate(np.zeros(1), servo_period, offset, ("force_command", "F_S_observed"), self.integrate)

    def integrate(self, plant_context, t, z, x, force_command, F_S_observed) -> np.ndarray:
        """z after one servo period (t unused): z + f_d - f_n, f_n the normal force of F_o
        at the state ``x``; 0 while s = 0."""
        s, f_d = force_command
        if s == 0.0:
            return np.zeros(1)
        self._plant.SetPositionsAndVelocities(plant_context, x)
        R_WS = self._S.CalcPoseInWorld(plant_context).rotation().matrix()
        return np.array([z[0] + f_d - pressed_force(self._n_W, R_WS, F_S_observed)])

    def _task_wrench(self, Lambda, a_star, V_WC_d, V_error, force_command, z) -> np.ndarray:
        s, f_d = force_command
        if s == 0.0:
            return Lambda @ a_star
        n = self._n_W
        v_n = n @ (V_WC_d - V_error)[3:]
        a_star[3:] -= s * (n @ a_star[3:] + v_n / self._tau) * n
        F = Lambda @ a_star
        F[3:] -= s * (f_d + self._b * v_n + z[0]) * n
        return F


class HybridOperationalSpaceController(TaskSpaceController):
    """Khatib's hybrid motion/force control of the control point C (a baseline).

    .. pydrake_system::

        name: HybridOperationalSpaceController
        input_ports:
        - estimated_state
        - X_WC_desired
        - V_WC_desired
        - A_WC_desired
        - force_command
        - F_S_observed
        output_ports:
        - actuation

    ``OperationalSpaceController`` with, while the selection s of ``force_command`` =
    [s; f_d] is 1, the face's outward normal n (in W) handed over from the motion
    servo to the force (the pattern of ``rmfc.systems.contact.HybridForceTask``, on the
    full model):

    - the task acceleration's component along n, ``n.a*``, is replaced by the damping
      ``-v_n / tau_d`` (v_n = n.v_C): through Lambda, C's apparent mass damped over
      ``damping_time``, as RMFC's force task damps C's velocity (along the face, OSC's
      own Kd damps it here);
    - the task force gains ``-(f_d + b_n v_n + z) n``: the arm pushes the probe into
      the face with f_d, damped by b_n;
    - z, the force loop's integral, ``z <- z + (f_d - f_n)`` once per servo period, f_n
      the normal force the sensor observes (``F_S_observed``, F_o = reading - F_gw,
      [moment; force] in S; ``rmfc.contact_task.pressed_force``): the error of one
      period made up in the next. It closes the force on the sensor as RMFC's
      compare-add closes F_mw, but on the normal only and once per servo period (the
      compare-add runs N times, at the sensor's rate); it is reset to 0 while s = 0.

    With s = 0 the block is ``OperationalSpaceController``. The arithmetic is ``step``
    (``HybridOscStep``, whose arguments it takes).

    Args:
        plant, control_frame, wn, posture_q, posture_gain: as ``OperationalSpaceController``.
        sensor_frame: S in ``plant``, the frame of ``F_S_observed``.
        n_W: the face's outward normal in W as the controller believes it, shape (3,).
        normal_damping: b_n (N s/m).
        damping_time: tau_d (s), > 0.
        servo_period: the period (s) of the force loop's integral.
        offset: the time (s) of its first update, after the servo's samples.

    State: z (N), the force loop's integral.
    """

    MODEL_KNOWLEDGE = OperationalSpaceController.MODEL_KNOWLEDGE + " + the wrist sensor (the normal force)"

    def __init__(self, plant, control_frame, wn: float, sensor_frame, n_W, normal_damping: float,
                 damping_time: float, servo_period: float, offset: float, posture_q=None, posture_gain=5.0):
        super().__init__(plant, HybridOscStep(plant, control_frame, wn, sensor_frame, n_W, normal_damping,
                                              damping_time, servo_period, offset, posture_q, posture_gain))


@dataclasses.dataclass
class Osc(ControllerCommon):
    """Baseline: Khatib's operational-space controller on the full model (``!Osc``)."""

    kind: ClassVar[str] = "osc"
    force_loop: ClassVar[bool] = True  # the hybrid OSC, with a force task
    #: Its block with a force task; in free space, ``OperationalSpaceController``.
    block: ClassVar[type] = HybridOperationalSpaceController

    def model_knowledge(self, contact) -> str:
        """The OSC's, or with a force task the hybrid OSC's."""
        hybrid = contact.hybrid_task(1.0) is not None
        return (HybridOperationalSpaceController if hybrid else OperationalSpaceController).MODEL_KNOWLEDGE

    def build(self, kit):
        """OSC (robosuite's), or with a force task the hybrid OSC with RMFC's force-task
        parameters, with RMFC's ports. ``kit``: a ``ControllerKit``."""
        model = kit.model
        arm = model.arm
        arm.plant.SetDefaultPositions(model.q0)  # the posture of the null-space term
        task = kit.scenario.contact.hybrid_task(arm.load.mass)
        if task is None:
            system = OperationalSpaceController(arm.plant, arm.control_point, self.wn)
        else:
            system = HybridOperationalSpaceController(
                arm.plant, arm.control_point, self.wn, arm.sensor_frame, task["n_W"], task["normal_damping"],
                task["damping_time"], self.servo_period, model.compute_offset,
            )
        return kit.task_space("osc", system)
