"""What the two-process benchmarks share: their scenario file and their section's name,
and the table of the loop-cost scripts."""

from pathlib import Path

import numpy as np

from rmfc.scenario import resolve_file

#: ``--quick``: the same scenario on a 2 s path, whose joints move at up to 2.5 rad/s,
#: within the Stanford arm's speed limits.
QUICK = "\ntrajectory:\n  segment_time: 0.6\n  transition_time: 0.1\n  settle_time: 0.1\n"


def scenario_file(folder: Path, scenario: str, quick: bool) -> Path:
    """The scenario (a file or a shipped name) written into ``folder``, shortened if ``quick``."""
    path = folder / "scenario.yaml"
    path.write_text(resolve_file(scenario).read_text() + (QUICK if quick else ""))
    return path


def section(name: str, rate: float) -> str:
    """The results section of a benchmark run with the robot at ``rate`` of real time."""
    return name if rate == 1.0 else f"{name}_rate_{rate:g}"


def loop_cost_table(column: str, direct, simulator) -> str:
    """p50 and p99 (ms) of each loop's tick times (s), and the Simulator's over the direct."""
    (d50, d99), (s50, s99) = (np.percentile(np.asarray(t) * 1e3, [50, 99]) for t in (direct, simulator))
    return "\n".join([
        f"| {column} | p50 (ms) | p99 (ms) |", "|---|---|---|",
        f"| direct | {d50:.3f} | {d99:.3f} |",
        f"| simulator | {s50:.3f} | {s99:.3f} |",
        f"| simulator / direct | {s50 / d50:.2f}x | {s99 / d99:.2f}x |",
    ])
