"""Stage 2: the servo at the mass centre (docs/algorithm.md, section 3;
the paper's eqs. 8-12, 18-19)."""

import dataclasses
from typing import ClassVar, Union

import numpy as np

from rmfc.leaf_system import LeafSystem
from rmfc.load import LoadModel
from rmfc.schema import ByTag, param, section
from rmfc.spatial import wrench_transfer_matrix


def paper_zeta(arm_link_masses: float, m_g: float, m_e: float) -> float:
    """The paper's damping rule (eqs. 18-19): zeta = (m_a + m_e) / m_e, m_a = sum m_i + m_g."""
    return (arm_link_masses + m_g + m_e) / m_e


class MassCentreServoStep:
    """Stage 2's arithmetic, framework apart: F_mw of the three errors
    (``MassCentreServo`` gives the law and units).

    Args:
        load: mass properties beyond the sensor (gives M and X_SM).
        wn: natural frequency (rad/s), > 0.
        zeta: damping ratio.
    """

    def __init__(self, load: LoadModel, wn: float, zeta: float):
        # F_mw = W M Xddot_ma, with W the move of a wrench from M to S, is one 6 x 18 map
        # of [X_me; Xdot_me; Xddot_md]: one product per servo tick.
        WM = wrench_transfer_matrix(load.X_SM) @ load.mass_matrix()
        self._servo = np.hstack([-wn**2 * WM, -2.0 * zeta * wn * WM, WM])

    def __call__(self, X_me, Xdot_me, Xddot_md) -> np.ndarray:
        return self._servo @ np.concatenate((X_me, Xdot_me, Xddot_md))


class MassCentreServo(LeafSystem):
    """The wrench to apply at the sensor so that M follows its desired motion.

    .. pydrake_system::

        name: MassCentreServo
        input_ports:
        - X_me
        - Xdot_me
        - Xddot_md
        output_ports:
        - F_S_desired

    ``Xddot_ma = -Kv Xdot_me - Kp X_me + Xddot_md`` with ``Kp = wn^2``,
    ``Kv = 2 zeta wn``; ``F_m = M Xddot_ma`` about M in M, moved to the sensor origin
    in S (eq. 12): ``F_S_desired`` is the paper's F_mw, [moment; force] (N m, N).

    Args:
        load: mass properties beyond the sensor (gives M and X_SM).
        wn: natural frequency (rad/s), > 0.
        zeta: damping ratio, e.g. ``paper_zeta(...)`` or 1 for an ideal massless arm.

    Inputs are 6-vectors [rotational; translational] in M (rad, m, rad/s, m/s, rad/s^2,
    m/s^2), from MassCentreError. The arithmetic is ``step`` (``MassCentreServoStep``).
    """

    def __init__(self, load: LoadModel, wn: float, zeta: float):
        super().__init__()
        self.step = MassCentreServoStep(load, wn, zeta)
        self._X_me = self.DeclareVectorInputPort("X_me", 6)
        self._Xdot_me = self.DeclareVectorInputPort("Xdot_me", 6)
        self._Xddot_md = self.DeclareVectorInputPort("Xddot_md", 6)
        self.DeclareVectorOutputPort(
            "F_S_desired", 6, self._calc, {self.all_input_ports_ticket()}
        )

    def _calc(self, context, output):
        output.SetFromVector(self.step(self._X_me.Eval(context), self._Xdot_me.Eval(context),
                                       self._Xddot_md.Eval(context)))


# --- its configs: the damping rule, and the servo (``servo: !Pd {}``) ---------------

@dataclasses.dataclass
class PaperZeta(ByTag):
    """zeta = (m_a + m_g + m_e)/m_e, the paper's eq. 18."""

    def zeta(self, paper: float) -> float:
        return paper


@dataclasses.dataclass
class UnitDamping(ByTag):
    """zeta = 1 (an ablation)."""

    def zeta(self, paper: float) -> float:
        return 1.0


@dataclasses.dataclass
class CappedZeta(ByTag):
    """zeta = min((m_a + m_g + m_e)/m_e, zeta_max) (docs/algorithm.md, section 17)."""

    zeta_max: float = param(20.0, "the cap on the paper's zeta", "", 1, 1e3)

    def zeta(self, paper: float) -> float:
        return min(paper, self.zeta_max)


DampingConfig = Union[PaperZeta, UnitDamping, CappedZeta]


def servo_zeta(a, rule) -> float:
    """The damping ratio of the servo of ``a`` (StageArgs) by its rule, from the paper's."""
    return rule.zeta(paper_zeta(a.arm_mass, a.controller.m_g, a.load.mass))


@dataclasses.dataclass
class Pd(ByTag):
    """The paper's servo at the mass centre."""

    block: ClassVar[type] = MassCentreServo
    damping: DampingConfig = section(PaperZeta, "the servo's damping ratio rule")

    def build(self, a) -> MassCentreServo:
        """The block, from ``a`` (``rmfc.diagrams.blocks.StageArgs``)."""
        return MassCentreServo(a.servo_load(), a.controller.wn, servo_zeta(a, self.damping))
