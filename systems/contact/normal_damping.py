"""The damping along the face's normal after the compare-add: its time tau_n, fixed or set
from the face's stiffness k̂ (docs/contact.md, "Stiff faces").

The probe on the face is the arm's apparent mass along n, Lambda_n, on the spring k:
``Lambda_n a = -k x - Lambda_n v / tau_n`` has the ratio ``zeta = sqrt(Lambda_n / k) /
(2 tau_n)``, so holding zeta as k grows takes ``tau_n = sqrt(Lambda_n / k) / (2 zeta)``
(Eppinger & Seering 1987: the non-collocated mode is what bounds a force loop; damping it
is what lets the loop hold a stiff face). The damping is sampled once per servo period dt,
``v <- (1 - dt / tau_n) v``, which overshoots for dt > tau_n: tau_n stays >= dt.
"""

import dataclasses

import numpy as np

from rmfc.schema import ByTag, param


def damping_time_for(k: float, Lambda_n: float, zeta: float, shortest: float, longest: float) -> float:
    """tau_n (s) giving the ratio ``zeta`` to the mass ``Lambda_n`` (kg) on the spring ``k``
    (N/m), within [shortest, longest]."""
    return float(np.clip(np.sqrt(Lambda_n / k) / (2 * zeta), shortest, longest))


class FixedNormalDamping:
    """tau_n = ``damping_time``, the tangential axes' (the ablation, and the shipped soft face's)."""

    def __init__(self, damping_time: float):
        self.damping_time = damping_time

    def time(self, k: float, Lambda_n: float) -> float:
        return self.damping_time


class StiffnessDamping(FixedNormalDamping):
    """tau_n from k̂: ``damping_time_for`` within [servo period, ``damping_time``]."""

    def __init__(self, damping_time: float, zeta: float, servo_period: float):
        super().__init__(damping_time)
        self.zeta, self.shortest = zeta, servo_period

    def time(self, k: float, Lambda_n: float) -> float:
        return damping_time_for(k, Lambda_n, self.zeta, self.shortest, max(self.damping_time, self.shortest))


@dataclasses.dataclass
class Fixed(ByTag):
    """tau_n is ``contact.damping_time``, as along the face (the ablation)."""

    def build(self, damping_time: float, servo_period: float) -> FixedNormalDamping:
        return FixedNormalDamping(damping_time)


@dataclasses.dataclass
class FromStiffness(ByTag):
    """tau_n = sqrt(Lambda_n / k̂) / (2 zeta), within [controller.servo_period, contact.damping_time]."""

    zeta: float = param(1.0, "the damping ratio of the probe's mode on the face", "", 0, 100, low_open=True)

    def build(self, damping_time: float, servo_period: float) -> StiffnessDamping:
        return StiffnessDamping(damping_time, self.zeta, servo_period)
