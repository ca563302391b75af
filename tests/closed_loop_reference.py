"""The closed-loop runs that tests/test_pinned.py pins, and how their reference was made.

    python tests/closed_loop_reference.py     # rewrites tests/reference/closed_loop.json

The reference is the committed code's result on the machine that wrote it (its note says
which); the tests hold every number within 10 % of it. Regenerate it only on purpose,
and say why in the commit.
"""

import json
import platform
import sys
import tempfile
from importlib.metadata import version
from pathlib import Path

from rmfc.app.sweep import execute, load_sweep, make_sweep
from rmfc.scenario import load_scenario

REFERENCE = Path(__file__).resolve().parent / "reference" / "closed_loop.json"
# Every metric pinned, by its path in the metrics.json record.
METRICS = ("peak_error_mm.norm", "final_error_mm", "rms_error_mm", "peak_orientation_error_deg",
           "force_tracking_rms_ratio", "torque_saturated_fraction")


def _six(moment: float, force: float) -> list:
    return [moment] * 3 + [force] * 3


THREE_KG = {"payload.mass": 3.0}
# name -> overrides of the paper's scenario; the paper grid comes from its shipped sweep.
PAPER_RUNS = {
    **{o["name"]: o for o in load_sweep("paper").runs},
    "ablation feedforward 3kg": {**THREE_KG, "controller.estimator": "!Feedforward {}"},
    "ablation none 3kg": {**THREE_KG, "controller.estimator": "!NoEstimator {}"},
    "ablation unit damping 3kg": {**THREE_KG, "controller.servo.damping": "!UnitDamping {}"},
    "ablation unit damping 8kg": {"payload.mass": 8.0, "controller.servo.damping": "!UnitDamping {}"},
    "baseline osc 3kg": {**THREE_KG, "controller.kind": "osc"},
    "baseline jt_gravity 3kg": {**THREE_KG, "controller.kind": "jt_gravity"},
    "baseline joint_inverse_dynamics 3kg": {**THREE_KG, "controller.kind": "joint_inverse_dynamics"},
    "fault bias 0.5 N 3kg": {**THREE_KG, "sensor.bias": _six(0.05, 0.5)},
    "fault noise 2 N 3kg": {**THREE_KG, "sensor.noise_sigma": _six(0.2, 2.0)},
    "fault dropout 0.6 3kg": {**THREE_KG, "sensor.dropout_probability": 0.6},
    "fault saturation 20 N 3kg": {**THREE_KG, "sensor.saturation": _six(2.0, 20.0)},
    "fault torque limit 50 3kg": {**THREE_KG, "plant.torque_limits": [50.0] * 6},
}
# name -> (shipped base scenario, overrides): the paper's, and the arms of example-robot-data
# with their 1 kg cube.
RUNS = {
    **{name: ("paper", o) for name, o in PAPER_RUNS.items()},
    "panda rmfc 1kg": ("panda", {}),
    "ur5 rmfc 1kg": ("ur5", {}),
}


def metric(record: dict, path: str):
    for key in path.split("."):
        record = record[key]
    return record


def measure(out: Path, workers: int = 2) -> dict:
    """name -> {metric: value, "diverged": bool} of every run, as a sweep in ``out``."""
    records = []
    for base in dict.fromkeys(base for base, _ in RUNS.values()):
        runs = [{**o, "name": name} for name, (b, o) in RUNS.items() if b == base]
        records += execute(make_sweep("pinned", load_scenario(base), runs), out / base, workers=workers)
    failed = [r for r in records if "error" in r]
    assert not failed, failed[0]["error"]
    return {r["name"]: {**{m: metric(r, m) for m in METRICS}, "diverged": r["diverged"]} for r in records}


if __name__ == "__main__":
    with tempfile.TemporaryDirectory() as out:
        runs = measure(Path(out))
    note = (f"python tests/closed_loop_reference.py; drake {version('drake')}, "
            f"Python {platform.python_version()}, {platform.machine()}")
    REFERENCE.parent.mkdir(exist_ok=True)
    REFERENCE.write_text(json.dumps({"note": note, "runs": runs}, indent=1) + "\n")
    print(f"wrote {REFERENCE} ({len(runs)} runs)", file=sys.stderr)
