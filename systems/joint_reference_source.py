"""Baseline: joint references by inverse kinematics of the control point's path."""

from __future__ import annotations

import math

import numpy as np
from pydrake.trajectories import PiecewisePolynomial
from pydrake.systems.framework import LeafSystem

from rmfc.ik import solve_pose_ik
from rmfc.paul import PaulPath

# Largest pose error (rad, m) that the IK may leave at a sample of the path.
IK_TOLERANCE = 1e-9


def _joint_samples(plant, frame, path: PaulPath, q0, times) -> np.ndarray:
    """q (n x k) that puts ``frame`` on ``path`` at each of ``times``, each IK started
    from the previous sample so that the references stay on one branch."""
    q, samples = np.asarray(q0, dtype=float), []
    for t in times:
        q, residual = solve_pose_ik(plant, frame, path.evaluate(t)[0], q)
        if residual > IK_TOLERANCE:
            raise ValueError(
                f"JointReferenceSource: the IK of the path fails at t = {t:.4f} s "
                f"(pose error {residual:.3g} left)"
            )
        samples.append(q)
    return np.array(samples).T


class JointReferenceSource(LeafSystem):
    """Joint-space references that move the control point C along a Cartesian path,
    for a joint-space inverse-dynamics controller (a baseline).

    .. pydrake_system::

        name: JointReferenceSource
        output_ports:
        - desired_state
        - desired_acceleration

    At construction, ``path`` is sampled at k + 1 uniform knots from 0 to
    ``path.duration`` (spacing at most ``period``), each by ``rmfc.ik.solve_pose_ik`` of
    ``control_frame`` from the previous sample; the knots are interpolated by a cubic
    spline with continuous second derivatives and zero end velocities (the path starts
    and ends at rest), ``q_d``. Outputs, as functions of time: ``desired_state`` =
    [q_d(t); qdot_d(t)] (2n) and ``desired_acceleration`` = qddot_d(t) (n); before 0 and
    after the path's end, rest at its first, respectively last, knot.

    To track them, feed them with the sampled state to Drake's inverse dynamics::

        controller = builder.AddSystem(InverseDynamicsController(
            plant_for_control, kp=[wn**2] * n, ki=[0] * n, kd=[2 * wn] * n,
            has_reference_acceleration=True))
        builder.Connect(sampler.get_output_port(),
                        controller.get_input_port_estimated_state())
        builder.Connect(source.GetOutputPort("desired_state"),
                        controller.get_input_port_desired_state())
        builder.Connect(source.GetOutputPort("desired_acceleration"),
                        controller.get_input_port_desired_acceleration())
        builder.Connect(controller.get_output_port_generalized_force(),
                        plant.get_actuation_input_port())

    To compare with the task-space controllers at equal timing, sample both references
    every servo period too (a ``ZeroOrderSampler`` each, initial values [q0; 0] and 0):
    fed continuously, they run up to one period ahead of the sampled state, which
    doubled the peak error on the paper's path (3 kg, wn = 10: 0.48 mm, 0.26 mm sampled).
    ``tau = M (qddot_d + kd (qdot_d - v) + kp (q_d - q)) + C v - tau_g``; its generalized
    force is the actuation since the Stanford arm's actuation matrix is the identity (for
    another arm, map it by B^-1). ``plant_for_control`` is the full model of arm and
    load.

    Model knowledge of the combination: the full arm and load (inverse dynamics) and
    the arm's kinematics (IK).

    Args:
        plant: a MultibodyPlant with the arm's kinematics (for the IK), q = v.
        control_frame: C in ``plant``; its pose follows ``path``.
        path: desired pose of C in W over time (rmfc.paul.PaulPath).
        q0: IK guess for the first sample (n), e.g. the arm's initial positions; it
            picks the branch.
        period: largest knot spacing (s), e.g. the servo period 2e-3.

    Raises:
        ValueError: naming the time of the first sample that the IK cannot reach.
    """

    MODEL_KNOWLEDGE = "full arm and load (inverse dynamics) + IK"

    def __init__(self, plant, control_frame, path: PaulPath, q0, period: float):
        super().__init__()
        times = np.linspace(0.0, path.duration, math.ceil(path.duration / period - 1e-9) + 1)
        rest = np.zeros((plant.num_positions(), 1))
        self.q_d = PiecewisePolynomial.CubicWithContinuousSecondDerivatives(
            times, _joint_samples(plant, control_frame, path, q0, times), rest, rest
        )
        self._v_d, self._a_d = self.q_d.derivative(1), self.q_d.derivative(2)
        n = plant.num_positions()
        now = {self.time_ticket()}
        self.DeclareVectorOutputPort("desired_state", 2 * n, self._calc_state, now)
        self.DeclareVectorOutputPort("desired_acceleration", n, self._calc_acceleration, now)

    def _moving(self, t: float) -> bool:
        # PiecewisePolynomial holds its end values outside its span: right for q, but
        # the rest before and after the path needs zero velocity and acceleration.
        return self.q_d.start_time() < t < self.q_d.end_time()

    def _calc_state(self, context, output):
        t = context.get_time()
        v = self._v_d.value(t)[:, 0] if self._moving(t) else np.zeros(self.q_d.rows())
        output.SetFromVector(np.concatenate([self.q_d.value(t)[:, 0], v]))

    def _calc_acceleration(self, context, output):
        t = context.get_time()
        a = self._a_d.value(t)[:, 0] if self._moving(t) else np.zeros(self.q_d.rows())
        output.SetFromVector(a)
