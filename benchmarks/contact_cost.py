"""What a contact run costs against a free-space run of the same length (figures, not a test).

    python benchmarks/contact_cost.py [--repeats 3] [--quick] [--results FILE]

The shipped ``contact`` scenario (the Stanford arm's probe pressing, sliding, letting go)
against the same arm, controller and start in free space: ``contact: !NoContact`` and a
Paul path from the start to the slide's end, 10 cm along the face's plane. Both are
simulated for the contact task's whole length (its nominal plan plus the settle) from
the default context; only ``AdvanceTo`` is timed, the two diagrams alternating, and each
figure is the median of ``--repeats`` runs. The table goes into ``benchmarks/results.md``.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from rmfc.diagrams import MakeRmfcDiagram
from rmfc.diagrams.trajectory import MakePath
from rmfc.scenario import load_scenario

from diagram_speed import sim_rate
from results_md import RESULTS, write_section


def free_space(contact):
    """``contact``'s arm and controller from the same start, in free space: a Paul path
    to where the slide ends, over the task's length."""
    plan = MakePath(contact)
    start = contact.trajectory.set_points[0]
    end = [list(row) for row in start.rows]
    for i in range(3):
        end[i][3] = end[i][3] + float(plan.slide_length * plan.slide_direction[i])
    return contact.with_(**{
        "contact": "!NoContact {}",
        "trajectory.set_points": [{"name": start.name, "rows": start.rows}, {"name": "slid", "rows": end}],
        "trajectory.segment_time": 2.0,
    })


def measure(duration: float, repeats: int) -> dict:
    contact = load_scenario("contact")
    diagrams = {"contact": MakeRmfcDiagram(contact), "free space": MakeRmfcDiagram(free_space(contact))}
    runs = [{name: sim_rate(d, duration) for name, d in diagrams.items()} for _ in range(repeats)]
    return {name: float(np.median([run[name] for run in runs])) for name in diagrams}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3, help="runs per diagram (median)")
    ap.add_argument("--quick", action="store_true", help="0.05 s once, to prove the script works")
    ap.add_argument("--results", type=Path, default=RESULTS, help="markdown file to write into")
    args = ap.parse_args(argv)
    contact = load_scenario("contact")
    duration = 0.05 if args.quick else MakePath(contact).duration + contact.trajectory.settle_time
    repeats = 1 if args.quick else args.repeats
    rates = measure(duration, repeats)
    ratio = rates["free space"] / rates["contact"]
    text = (
        f"The shipped `contact` scenario against the same arm and controller in free space "
        f"(a Paul path to the slide's end), {duration:g} simulated s each, median of {repeats} "
        "runs, the two alternating; only `AdvanceTo` is timed.\n\n"
        "| run | sim s / wall s |\n|---|---|\n"
        f"| contact | {rates['contact']:.3f} |\n| free space | {rates['free space']:.3f} |\n"
        f"| contact costs | {ratio:.2f}x |"
    )
    print(text)
    write_section(args.results, "contact_cost", text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
