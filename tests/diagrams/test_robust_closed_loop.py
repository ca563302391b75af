"""The robust variant in closed loop, pinned: one faulted run of the shipped robust sweep
(1 kg, every fault at once, the payload's mass configured at half its value) within 10 %
of a committed reference, and within its 1 mm target.

    python tests/test_robust_closed_loop.py   # rewrites tests/reference/robust_closed_loop.json

Regenerate the reference only on purpose, and say why in the commit.
"""

import json
import platform
import sys
from importlib.metadata import version
from pathlib import Path

import numpy as np
import pytest

from rmfc import metrics, simulate
from rmfc.app.sweep import load_sweep
from helpers import TESTS

REFERENCE = TESTS / "reference" / "robust_closed_loop.json"
RUN = "robust RMFC|1 kg, faults, mass x0.5"


def _measure() -> dict:
    sweep = load_sweep("robust")
    overrides = next(o for o in sweep.runs if o["name"] == RUN)
    m = metrics(simulate(sweep.base.with_(**overrides)))
    return {"peak_error_mm": m["peak_error_mm"]["norm"], "final_error_mm": m["final_error_mm"],
            "diverged": m["diverged"]}


@pytest.mark.slow
def test_robust_variant_under_every_fault_is_pinned_and_ends_within_1_mm():
    ref = json.loads(REFERENCE.read_text())["run"]
    got = _measure()
    assert got["diverged"] is ref["diverged"] is False
    for key in ("peak_error_mm", "final_error_mm"):
        np.testing.assert_allclose(got[key], ref[key], rtol=0.10, err_msg=key)
    assert got["final_error_mm"] < 1.0


if __name__ == "__main__":
    record = {
        "made_by": "python tests/test_robust_closed_loop.py",
        "machine": f"{platform.machine()}, python {sys.version.split()[0]}, drake {version('drake')}",
        "name": RUN,
        "run": _measure(),
    }
    REFERENCE.write_text(json.dumps(record, indent=1) + "\n")
    print(record)
