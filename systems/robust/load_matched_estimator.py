"""Stage 4 with a loop gain matched to the load (docs/algorithm.md, section 16)."""

import dataclasses
from typing import ClassVar

import numpy as np
from pydrake.systems.framework import BasicVector

from rmfc.leaf_system import LeafSystem
from rmfc.schema import ByTag, param
from rmfc.systems.stages.force_convergent_estimator import ForceCompareAdd, ForceConvergentEstimator


class LoadMatchedCompareAdd(ForceCompareAdd):
    """The load-matched compare-add, framework apart: ``ForceCompareAdd``'s with the gain
    of the load's mass, and the test of a held sample (``LoadMatchedEstimator`` gives the
    rule, the arguments and units). ``initial_last`` is the last sample's state at the
    start, one no sample equals."""

    def __init__(self, servo_period: float, sensor_period: float, N: int, initial_F_S_applied,
                 arm_mass: float, load_mass: float, ratio: float, min_gain: float = 1.0,
                 max_gain: float = np.inf, compute_offset: float = 1e-5, skip_stale: bool = False):
        super().__init__(servo_period, sensor_period, N, initial_F_S_applied, min_gain, compute_offset)
        self._arm_mass, self._load_mass = arm_mass, load_mass
        self._ratio, self._min_gain, self._max_gain = ratio, min_gain, max_gain
        self.skip_stale, self.initial_last = skip_stale, np.full(6, np.nan)

    def gain_of(self, m_e: float) -> float:
        """g for a load of ``m_e`` kg beyond the sensor."""
        return min(self._max_gain, max(self._min_gain, self._ratio * (self._arm_mass + m_e) / m_e))

    def stale(self, sample, last) -> bool:
        """Whether to skip the compare-add: ``sample`` is bit for bit ``last``, the one the
        previous step used, and held samples are skipped."""
        return self.skip_stale and np.array_equal(sample, last)

    def __call__(self, F_aw, F_mw, F_o, m_e=None) -> np.ndarray:
        """The next F_aw, for a weighed load of ``m_e`` kg (None: the model's)."""
        m_e = self._load_mass if m_e is None else m_e
        error = F_mw - F_o
        return F_aw + self.gain_of(max(m_e, 1e-3)) * error


class LoadMatchedEstimator(ForceConvergentEstimator):
    """The force-convergent estimator, with its add gain chosen from the load's share of
    the moving mass.

    .. pydrake_system::

        name: LoadMatchedEstimator
        input_ports:
        - F_S_desired
        - F_S_measured
        - F_S_gravity
        - load_mass_com (optional)
        output_ports:
        - F_S_applied
        - F_S_observed

    As ``ForceConvergentEstimator``, ``F_aw <- F_aw + g (F_mw - F_o)``, with
    ``g = min(max_gain, max(min_gain, ratio (m_a + m_e) / m_e))``: each compare-add
    removes about ``ratio`` of the mismatch when the load's share of the moving mass is
    ``s ~ m_e / (m_a + m_e)`` (the paper's zeta rule reads the same share). The share
    of the lightest direction is larger than that estimate, and a step is stable only
    while ``g s_max < 2``: ``max_gain`` keeps ``g`` below that edge however small ``m_e``
    is (a weighed mass near zero would otherwise give any gain). ``m_e`` is
    the first entry of ``load_mass_com`` (kg; a weighed load) when it is connected,
    else the constructor's. With ``skip_stale``, a compare-add whose sensor sample is
    bit for bit the one the previous step used (a sample the sensor lost and held: a
    live reading with any noise never repeats exactly) is skipped: it would add the same
    mismatch twice, doubling the step. Wrenches are [moment; force] about S, in S
    (N m, N). State (discrete): F_aw (6) and the last sample used (6). The arithmetic is
    ``step`` (``LoadMatchedCompareAdd``, whose arguments it takes).

    Args:
        servo_period: dt (s).
        sensor_period: dS (s); ``servo_period`` is a multiple of it.
        N: compare-add steps per servo period, 1 <= N <= dt/dS.
        initial_F_S_applied: F_aw(0), F_gw at the initial pose, [moment; force] about S
            in S (N m, N), shape (6,).
        arm_mass: m_a, the moving links' masses summed (kg), the one number about the
            arm the paper's zeta uses.
        load_mass: m_e (kg), hand and object, when ``load_mass_com`` is not connected.
        ratio: target share of the mismatch removed per step, in (0, 1].
        min_gain: the smallest g (1: never below the paper's step).
        max_gain: the largest g, below the loop's stability edge.
        compute_offset: delay (s) from the sample instant to the compare-add.
        skip_stale: skip the compare-add on a repeated (held) sample.
    """

    def __init__(self, servo_period: float, sensor_period: float, N: int, initial_F_S_applied,
                 arm_mass: float, load_mass: float, ratio: float, min_gain: float = 1.0,
                 max_gain: float = np.inf, compute_offset: float = 1e-5, skip_stale: bool = False):
        LeafSystem.__init__(self)  # the base's ports and events, for this step
        self._declare(LoadMatchedCompareAdd(servo_period, sensor_period, N, initial_F_S_applied, arm_mass,
                                            load_mass, ratio, min_gain, max_gain, compute_offset, skip_stale))
        self._load_input = self.DeclareVectorInputPort("load_mass_com", 4)
        self._last = self.DeclareDiscreteState(BasicVector(self.step.initial_last))
        self.DeclareForcedDiscreteUpdateEvent(self._compare_add)  # one step, on request (tests)

    def gain(self, m_e: float) -> float:
        """g for a load of ``m_e`` kg beyond the sensor."""
        return self.step.gain_of(m_e)

    def _compare_add(self, context, discrete_state):
        m_e = self._load_input.Eval(context)[0] if self._load_input.HasValue(context) else None
        sample = self._F_meas.Eval(context)
        if self.step.stale(sample, context.get_discrete_state(self._last).value()):
            return  # the sensor's held sample: nothing new to compare
        discrete_state.get_mutable_vector(self._last).set_value(sample)
        F_aw = context.get_discrete_state(0).value()  # the base's F_aw
        discrete_state.get_mutable_vector(0).set_value(self.step(F_aw, self._F_mw.Eval(context),
                                                                 self._observed(context), m_e))


@dataclasses.dataclass
class LoadMatched(ByTag):
    """g = min(max_gain, max(min_gain, ratio zeta_paper)), for light loads (docs/algorithm.md,
    section 16).

    The defaults are stable in the paper's scenario on every load of its grid (none, 1,
    3 and 8 kg, N = 1 and 2): with no load the paper's servo (zeta = 42.5, wn = 10) diverges from
    g = 4.75 (ratio 0.112) and tracks at g = 4.5, so ``ratio`` 0.08 (g = 3.40) leaves a
    margin of 1.3; the robust variant's capped zeta holds to g = 6 and diverges at 8
    (its scenario sets ``ratio: 0.14``), so ``max_gain`` 6 caps any load, however light.
    """

    block: ClassVar[type] = LoadMatchedEstimator
    ratio: float = param(0.08, "g s_hat per sensor sample, s_hat = m_e/(m_a + m_e)", "", 0, 1, low_open=True)
    min_gain: float = param(1.0, "the least gain", "", 0, 2, low_open=True, high_open=True)
    max_gain: float = param(6.0, "the largest gain, below the loop's stability edge", "", 0, 100, low_open=True)
    skip_stale: bool = param(False, "skip a compare-add on a held (lost) sensor sample")

    def build(self, a) -> LoadMatchedEstimator:
        """The block, from ``a`` (``rmfc.diagrams.blocks.StageArgs``)."""
        ctrl = a.controller
        # The ratio is per sensor sample: with N < dt/dS each step follows a longer hold,
        # and the ratio per step shrinks in proportion (docs/algorithm.md, section 16).
        ratio = self.ratio * ctrl.N * a.sensor_period / ctrl.servo_period
        return LoadMatchedEstimator(
            ctrl.servo_period, a.sensor_period, ctrl.N, a.initial_F_S_gravity,
            a.arm_mass + ctrl.m_g, a.load.mass, ratio, min_gain=self.min_gain, max_gain=self.max_gain,
            compute_offset=a.compute_offset, skip_stale=self.skip_stale,
        )
