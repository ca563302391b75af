"""Integral force control along the face's normal, its gain set from the face's stiffness
k̂ (docs/contact.md, "Stiff faces").

The commanded reaction becomes ``f_d + z`` with ``z <- z + dt K_I (f_d - f_n)`` once per
servo period (f_n the normal force the wrist sensor observes), and ``K_I = ratio *
sqrt(k̂ / Lambda_n)``: a fraction of the probe's mode on the face. Volpe & Khosla (1993)
find integral force control the one that holds a stiff environment, with its gain below
the loop's damping (for ``Lambda_n a = u - k x - b v``, ``u = K_I int(f_d - k x)``, Routh
asks ``K_I < b / Lambda_n``); Eppinger & Seering (1987) bound a force loop's gain by the
non-collocated mode, which is ``sqrt(k / Lambda_n)``. ``z`` is clipped to ``+-limit``
(the commanded force), held while the probe is off the face (f_n below ``min_force``: a
bounce would wind it up) and zeroed while the normal is under motion control.
"""

import dataclasses

import numpy as np

from rmfc.schema import ByTag, param


def integral_gain(ratio: float, k: float, Lambda_n: float) -> float:
    """K_I (1/s): ``ratio`` times the probe's mode on the face, sqrt(k / Lambda_n) (rad/s)."""
    return ratio * np.sqrt(k / Lambda_n)


class NoForceIntegral:
    """No integral: z = 0, no state (the ablation)."""

    initial: dict = {}

    def value(self, held: dict) -> float:
        return 0.0

    def update(self, held: dict, f_d: float, f_n: float, k: float, Lambda_n: float, pressing: bool) -> dict:
        return {}


class ForceIntegralStep(NoForceIntegral):
    """``z <- clip(z + dt K_I (f_d - f_n), -limit, limit)`` while pressing on the face, else 0."""

    def __init__(self, ratio: float, servo_period: float, limit: float, min_force: float):
        self.ratio, self.dt, self.limit, self.min_force = ratio, servo_period, limit, min_force
        self.initial = {"force_integral": np.zeros(1)}

    def value(self, held: dict) -> float:
        return float(held["force_integral"][0])

    def update(self, held: dict, f_d: float, f_n: float, k: float, Lambda_n: float, pressing: bool) -> dict:
        """The group after a servo tick: f_d and f_n (N), k̂ (N/m) and Lambda_n (kg)."""
        gain = integral_gain(self.ratio, k, Lambda_n)
        on_face = f_n >= self.min_force
        z = self.value(held) + on_face * self.dt * gain * (f_d - f_n) if pressing else 0.0
        return {"force_integral": np.array([np.clip(z, -self.limit, self.limit)])}


@dataclasses.dataclass
class NoIntegral(ByTag):
    """No integral force control: the compare-add alone closes the force (the ablation)."""

    def build(self, servo_period: float, limit: float, min_force: float) -> NoForceIntegral:
        return NoForceIntegral()


@dataclasses.dataclass
class ForceIntegral(ByTag):
    """z += dt K_I (f_d - f_n), K_I = ratio sqrt(k̂ / Lambda_n), on the commanded reaction."""

    ratio: float = param(0.01, "K_I over the probe's mode on the face, sqrt(k̂ / Lambda_n)", "", 0, 1, low_open=True)

    def build(self, servo_period: float, limit: float, min_force: float) -> ForceIntegralStep:
        """The step: z within +-``limit`` (N), held below ``min_force`` (N, the guard's threshold)."""
        return ForceIntegralStep(self.ratio, servo_period, limit, min_force)
