"""Every shipped kind, with its defaults, at no load and at 8 kg: the runs that
tests/diagrams/test_every_kind.py pins, and how their reference was made.

    python tests/every_kind_reference.py     # rewrites tests/reference/every_kind.json

Each kind is one key switched by its tag in the paper's scenario: every controller kind,
every kind of every slot, every damping rule. The kinds come from the schema's Unions, so
a new kind is a run here, and the test refuses a run the reference lacks. Each run is the
path's first DURATION seconds: the first 2-inch move and the transition into the second,
long enough for an unstable loop to be stopped by the divergence monitor (the load-matched
gain with the robust variant's ratio did so at 0.39 s with no load). The reference is the
committed code's result on the machine that wrote it (its note says which); the test holds
each peak within 10 % of it. Regenerate it only on purpose, and say why in the commit.
"""

import json
import platform
import sys
from importlib.metadata import version
from pathlib import Path
from typing import get_args

import numpy as np

from rmfc.app.simulate import simulate
from rmfc.controller_config import SLOT_CONFIGS, ControllerConfig, DampingConfig
from rmfc.scenario import load_scenario

REFERENCE = Path(__file__).resolve().parent / "reference" / "every_kind.json"
DURATION = 1.2  # s of the path
LOADS = {"no load": 0.0, "8 kg": 8.0}


def _switched(key: str, kinds) -> dict:
    return {f"{key}: !{kind.__name__}": {key: kind()} for kind in kinds}


# name -> the key switched to that kind, with its defaults. A slot's first kind is the
# paper's, which the run of `controller: !Rmfc` (the paper's scenario) already is.
KINDS = {
    **_switched("controller", get_args(ControllerConfig)),
    **{name: o for slot, union in SLOT_CONFIGS.items()
       for name, o in _switched(f"controller.{slot}", get_args(union)[1:]).items()},
    **_switched("controller.servo.damping", get_args(DampingConfig)[1:]),
}
# name -> overrides of the paper's scenario.
RUNS = {f"{kind}, {load}": {**o, "payload.mass": mass} for kind, o in KINDS.items() for load, mass in LOADS.items()}


def measure(name: str) -> dict:
    """The run's peak control-point error (mm) and whether the monitor stopped it."""
    result = simulate(load_scenario("paper").with_(**RUNS[name]), duration=DURATION)
    peak = float(np.max(np.linalg.norm(result.p_error, axis=0))) * 1e3
    return {"peak_error_mm": peak, "diverged": result.diverged is not None}


if __name__ == "__main__":
    runs = {name: measure(name) for name in RUNS}
    note = (f"python tests/every_kind_reference.py; drake {version('drake')}, "
            f"Python {platform.python_version()}, {platform.machine()}")
    REFERENCE.write_text(json.dumps({"note": note, "runs": runs}, indent=1) + "\n")
    print(f"wrote {REFERENCE} ({len(runs)} runs)", file=sys.stderr)
