"""The contact run that tests/app/test_contact_run.py pins, and how its reference was made.

    python tests/contact_reference.py     # rewrites tests/reference/contact.json

The shipped ``contact`` scenario, with shorter phases so that the test runs in seconds.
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
from rmfc.scenario import load_scenario

REFERENCE = Path(__file__).resolve().parent / "reference" / "contact.json"
#: The shipped task, shortened: a 4 cm slide, short dwells, a 1 cm lift.
SHORT = {"contact.slide": [0.04, 0.0], "contact.dwell_time": 0.2, "contact.lift": 0.01,
         "trajectory.settle_time": 0.1}
#: The contact metrics pinned.
METRICS = ("contact_time_s", "force_rms_error_N", "force_peak_error_N", "impact_peak_N", "settle_time_s",
           "contact_lost_ms", "tangential_peak_mm", "tangential_rms_mm")


def short_run():
    """(RunResult, metrics.json record) of the shortened contact task."""
    result = simulate(load_scenario("contact").with_(**SHORT))
    return result, metrics(result)


def main() -> int:
    _, record = short_run()
    note = (f"written by tests/contact_reference.py on {platform.machine()}, Python "
            f"{platform.python_version()}, drake {version('drake')}")
    pinned = {key: record["contact"][key] for key in METRICS}
    REFERENCE.write_text(json.dumps({"note": note, "overrides": SHORT, "contact": pinned}, indent=2) + "\n")
    print(json.dumps(pinned, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
