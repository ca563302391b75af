"""Every shipped kind with its defaults on the paper's lightest and heaviest load: each run
of tests/every_kind_reference.py within 10 % of its committed peak error, tracking the
first move, and only the ablations stopped by the divergence monitor."""

import json

import numpy as np
import pytest

from every_kind_reference import REFERENCE, RUNS, measure

PINNED = json.loads(REFERENCE.read_text())["runs"]
# The ablations of docs/sweeps.md, which diverge by design: no force loop (every load), and
# zeta = 1, which underdamps the bare hand.
ABLATIONS = {
    "controller.estimator: !Feedforward, no load", "controller.estimator: !Feedforward, 8 kg",
    "controller.estimator: !NoEstimator, no load", "controller.estimator: !NoEstimator, 8 kg",
    "controller.servo.damping: !UnitDamping, no load",
}
MOVE_MM = 2 * 25.4  # the first move, POSC1 -> POSC2


def test_the_reference_covers_every_kind_and_only_the_ablations_diverge():
    assert set(PINNED) == set(RUNS)
    assert {name for name, run in PINNED.items() if run["diverged"]} == ABLATIONS


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(RUNS))
def test_every_kind_with_its_defaults_runs_as_pinned(name):
    got, ref = measure(name), PINNED[name]
    assert got["diverged"] == (name in ABLATIONS)
    np.testing.assert_allclose(got["peak_error_mm"], ref["peak_error_mm"], rtol=0.10)
    if name not in ABLATIONS:  # it tracks: off by well under the move it makes
        assert got["peak_error_mm"] < 0.4 * MOVE_MM
