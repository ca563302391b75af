"""The face's stiffness k̂, taken on touch: the force the wrist sensor observes against
the probe's penetration over the first ``window`` of contact (docs/contact.md, "Stiff
faces"). The damping and the force integral are set from it."""

import dataclasses

import numpy as np

from rmfc.schema import ByTag, param

#: Least-squares sums over the window: [samples, sum x, sum f, sum x^2, sum x f], x the
#: penetration from the first sample's (m), f the normal force (N).
EMPTY_SUMS = np.zeros(5)


def line_slope(sums) -> float:
    """The least-squares slope df/dx of the samples ``sums`` holds, or nan when they do not
    span a line (fewer than 3 samples, or all at one penetration)."""
    n, sx, sf, sxx, sxf = sums
    spread = n * sxx - sx * sx
    return (n * sxf - sx * sf) / spread if n >= 3 and spread > 1e-12 * max(n * sxx, 1e-300) else float("nan")


class AssumedStiffness:
    """k̂ is ``expected`` throughout: no estimate (the ablation); no state."""

    initial: dict = {}

    def __init__(self, expected: float):
        self.expected = expected

    def stiffness(self, held: dict) -> float:
        return self.expected

    def update(self, held: dict, depth: float, force: float, pressing: bool) -> dict:
        return {}


class TouchStiffness(AssumedStiffness):
    """k̂ = the slope of the observed normal force against the probe's penetration, fitted
    over the first ``ticks`` servo ticks under force control (the guard tripped), then held;
    ``expected`` until the window is over, or if its samples give no positive slope. Only
    samples pressed with at least ``min_force`` (N) are fitted: a probe that bounces off
    at the touch reads no spring while it is off.

    The pairs are of one instant: ``update`` gets the penetration of the servo's sample
    before the tick and the force of the newest sensor sample, so it pairs the
    penetration with the force it held from the tick before."""

    def __init__(self, expected: float, ticks: int, min_force: float):
        super().__init__(expected)
        self.ticks, self.min_force = ticks, min_force
        # [x0 (m), the force held (N), ticks so far]: x0 nan before the first tick.
        self.initial = {"k_sums": EMPTY_SUMS.copy(), "k_origin": np.array([np.nan, np.nan, 0.0])}

    def stiffness(self, held: dict) -> float:
        if held["k_origin"][2] < self.ticks:
            return self.expected
        k = line_slope(held["k_sums"])
        return k if k > 0 else self.expected

    def update(self, held: dict, depth: float, force: float, pressing: bool) -> dict:
        """The groups after a servo tick: ``depth`` (m, along -n, of the sample before the
        tick), ``force`` (N, the newest sample's), ``pressing`` (the normal under force
        control)."""
        sums, (x0, f_before, ticks) = held["k_sums"], held["k_origin"]
        if not pressing or ticks >= self.ticks:
            return {}
        if np.isnan(x0):  # the first tick: the origin, and nothing paired yet
            return {"k_origin": np.array([depth, force, 1.0])}
        x = depth - x0
        pressed = f_before >= self.min_force
        return {"k_sums": sums + pressed * np.array([1.0, x, f_before, x * x, x * f_before]),
                "k_origin": np.array([x0, force, ticks + 1])}


@dataclasses.dataclass
class Assumed(ByTag):
    """No estimate: k̂ is ``contact.expected_stiffness`` throughout (the ablation)."""

    def build(self, expected: float, servo_period: float, min_force: float) -> AssumedStiffness:
        return AssumedStiffness(expected)


@dataclasses.dataclass
class OnTouch(ByTag):
    """k̂ fitted to the force against the penetration over the first ``window`` of contact."""

    window: float = param(0.2, "how long after the guard trips the force and the penetration are fitted", "s", 0, 10, low_open=True)

    def build(self, expected: float, servo_period: float, min_force: float) -> TouchStiffness:
        """The step; samples pressed with at least ``min_force`` (N, the guard's threshold) are fitted."""
        return TouchStiffness(expected, max(3, round(self.window / servo_period)), min_force)
