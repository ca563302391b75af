"""Coulomb friction feedforward along the desired slide (docs/contact.md, "Stiff faces").

While the probe slides, the face's friction, ``mu f_n`` against the motion, is a load the
motion servo would otherwise hold with its position error: on the hand's 0.5 kg the servo
is about ``m_e wn^2`` = 1250 N/m at C, and its integral's anti-windup bound is a few N,
so 6 N of friction (0.3 x 20 N) is a steady error of mm. The feedforward adds, at C, the
friction the face's model predicts to F_mw, along the desired tangential velocity v_t:
``f_ff = mu_hat f_d v_t / max(|v_t|, speed)``, the commanded normal force f_d standing for
the normal force the force loop holds: model-based Coulomb friction compensation
(Armstrong-Helouvry, Dupont & Canudas de Wit 1994), in the position-controlled directions
of the hybrid scheme (Raibert & Craig 1981). It takes the sign of the *desired* velocity,
not the measured one: that is there before the motion starts (at breakaway, where a servo
on the error alone lags most; static friction equals the dynamic here) and does not chatter
about zero. The sign is smoothed over ``speed``, so the feedforward ramps in with the
slide's speed-up and out with its slow-down. A wrong ``mu_hat`` leaves the servo the
difference, ``(mu - mu_hat) f_d``, to hold (and its integral to catch).

It rides on F_mw, before the force-convergent estimator, which makes the wrist sensor read
it: a wrench added after the estimator (to F_aw) would be taken back by its integrator.
"""

import dataclasses

import numpy as np

from rmfc.schema import ByTag, param


def coulomb_feedforward(friction: float, f_d: float, v_t, speed: float) -> np.ndarray:
    """The force (N, in v_t's frame) that cancels Coulomb friction ``friction * f_d`` (f_d
    in N) against a slide at the tangential velocity ``v_t`` (m/s), its sign smoothed
    over ``speed`` (m/s): ``friction f_d v_t / max(|v_t|, speed)``."""
    v_t = np.asarray(v_t, float)
    return friction * f_d * v_t / max(float(np.linalg.norm(v_t)), speed)


class NoFrictionFeedforward:
    """No feedforward: the servo alone holds the friction (the ablation)."""

    def force(self, f_d: float, v_t) -> np.ndarray:
        return np.zeros(3)


class CoulombFeedforwardStep(NoFrictionFeedforward):
    """``coulomb_feedforward(friction, f_d, v_t, speed)``."""

    def __init__(self, friction: float, speed: float):
        self.friction, self.speed = friction, speed

    def force(self, f_d: float, v_t) -> np.ndarray:
        """The force (N, in W) the arm adds at C: f_d (N) the commanded normal force, v_t
        (m/s, in W) C's desired velocity along the face."""
        return coulomb_feedforward(self.friction, f_d, v_t, self.speed)


@dataclasses.dataclass
class NoFeedforward(ByTag):
    """No friction feedforward: the servo's error and integral hold the friction (the ablation)."""

    def build(self) -> NoFrictionFeedforward:
        return NoFrictionFeedforward()


@dataclasses.dataclass
class CoulombFeedforward(ByTag):
    """f_ff = friction f_d v_t / max(|v_t|, speed) at C, on F_mw: the face's Coulomb friction along the desired slide."""

    friction: float = param(0.3, "mu_hat, the controller's model of the face's Coulomb coefficient (identified beforehand, e.g. by the wrist sensor's tangential over normal reading in a slide)", "", 0, 10)
    speed: float = param(0.005, "the desired slide speed below which the feedforward's sign is smoothed (it ramps in linearly up to this speed)", "m/s", 0, 1.0, low_open=True)

    def build(self) -> CoulombFeedforwardStep:
        return CoulombFeedforwardStep(self.friction, self.speed)
