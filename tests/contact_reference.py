"""The contact run that tests/app/test_contact_run.py pins, and how its reference was made.

    python tests/contact_reference.py     # rewrites tests/reference/contact.json

The shipped ``contact`` scenario, with shorter phases so that the test runs in seconds,
under RMFC and under the two baselines of ``rmfc sweep contact`` (``BASELINES``: the
sweep's own variants, by name), the Panda's wipe (``panda_contact``), as short, and RMFC
on a face of 1e6 N/m with the fixed damping and the full-speed touch (``STIFF``: the
stiff face's blocks ablated), which it bounces on: a real run that loses contact.
The reference is the committed code's result on the machine that wrote it (its note
says which); the test holds every number within 10 % of it. Regenerate it only on
purpose, and say why in the commit.
"""

import json
import platform
import sys
from importlib.metadata import version
from pathlib import Path

from rmfc.app.simulate import metrics, simulate
from rmfc.app.sweep import load_sweep
from rmfc.scenario import load_scenario

REFERENCE = Path(__file__).resolve().parent / "reference" / "contact.json"
#: The shipped task, shortened: a 4 cm slide, short dwells, a 1 cm lift.
SHORT = {"contact.slide": [0.04, 0.0], "contact.dwell_time": 0.2, "contact.lift": 0.01,
         "trajectory.settle_time": 0.1}
#: The contact metrics pinned.
METRICS = ("contact_time_s", "force_rms_error_N", "force_peak_error_N", "impact_peak_N", "settle_time_s",
           "contact_lost_ms", "contact_lost_after_ramp_ms", "probe_depth_peak_mm", "tangential_peak_mm",
           "tangential_rms_mm")


#: The baselines pinned beside RMFC: the names of their runs in scenarios/sweeps/contact.yaml.
BASELINES = ("hybrid OSC (baseline)", "impedance push 5 mm, JT PD (baseline)")


#: RMFC on a face of 1e6 N/m without the damping from k̂ and the slowed touch: the probe
#: bounces (the shipped blocks hold it, benchmarks/contact_stiffness.py).
STIFF = "stiff face 1e6 N/m"


#: Every run pinned, by its key in the reference.
RUNS = ("rmfc", *BASELINES, "panda_contact", STIFF)


def short_run(name: str = "rmfc"):
    """(RunResult, metrics.json record) of the shortened contact task of ``name`` (one of
    ``RUNS``): under RMFC, a baseline, the Panda's (its 4 cm wipe along the table's y), or
    RMFC on the stiff face."""
    overrides, scenario = {}, "contact"
    if name in BASELINES:
        (overrides,) = [o for o in load_sweep("contact").runs if o["name"] == name]
    if name == "panda_contact":
        overrides, scenario = {"contact.slide": [0.0, 0.04]}, name
    if name == STIFF:
        overrides = {"contact.stiffness": 1e6, "contact.normal_damping_law": "!Fixed {}", "contact.impact": "!FullSpeed {}"}
    result = simulate(load_scenario(scenario).with_(**{**SHORT, **overrides}))
    return result, metrics(result)


def main() -> int:
    note = (f"written by tests/contact_reference.py on {platform.machine()}, Python "
            f"{platform.python_version()}, drake {version('drake')}")
    pinned = {}
    for name in RUNS:
        record = short_run(name)[1]
        pinned[name] = {key: record["contact"][key] for key in METRICS}
    REFERENCE.write_text(json.dumps({"note": note, "overrides": SHORT, "contact": pinned}, indent=2) + "\n")
    print(json.dumps(pinned, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
