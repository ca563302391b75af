"""Where a tick's time goes, stage by stage (figures, not a timed test).

    python benchmarks/profile.py [--seconds 1.0] [--scenario paper_8kg] [--load KG]

Simulates a shipped scenario (the paper's with 8 kg; ``contact`` for a force task)
under cProfile and charges each Python callback's own
time, and that of the numpy and pydrake calls it makes, to the module (the stage) it
belongs to; whatever is left of the wall time is C++: the plant, the framework (with its
calls into Python) and the loggers. Prints microseconds per sensor tick; the profiler
itself adds about a fifth to the Python side.
"""

from __future__ import annotations

import sys
from pathlib import Path

# This script's name shadows the standard library's ``profile``, which cProfile imports.
sys.path[:] = [p for p in sys.path if Path(p or ".").resolve() != Path(__file__).resolve().parent]

import argparse  # noqa: E402
import cProfile  # noqa: E402
import collections  # noqa: E402
import pstats  # noqa: E402
import time  # noqa: E402

from pydrake.systems.analysis import Simulator  # noqa: E402

from rmfc import MakeRmfcDiagram  # noqa: E402
from rmfc.scenario import load_scenario  # noqa: E402

REPO = Path(__file__).resolve().parents[1]
CPP = "C++: plant, framework, loggers"


def _owner(filename: str) -> str:
    """The repository module a Python function is in, or "Python libraries"."""
    path = Path(filename)
    if REPO in path.parents and ".venv" not in path.parts:
        return path.relative_to(REPO).as_posix()
    return "Python libraries"


def profile(scenario, seconds: float) -> tuple[dict, float, int]:
    """(module -> own seconds, wall seconds, sensor ticks) of ``seconds`` simulated."""
    simulator = Simulator(MakeRmfcDiagram(scenario))
    simulator.AdvanceTo(0.05)  # past the first ticks' allocations
    profiler = cProfile.Profile()
    start = time.perf_counter()
    profiler.enable()  # not runcall: it misses the call of a built-in such as AdvanceTo
    simulator.AdvanceTo(0.05 + seconds)
    profiler.disable()
    wall = time.perf_counter() - start
    own = collections.Counter()
    for (filename, _, name), (_, _, tottime, _, callers) in pstats.Stats(profiler).stats.items():
        if "AdvanceTo" in name:  # Python 3.12+ does not report this built-in's call
            continue
        if filename == "~":  # a numpy or pydrake call: its callers' cost, split by the
            # time spent under each caller (an edge's third entry); none: the profiler's own
            under = {caller: edge[2] for caller, edge in callers.items()}
            for (caller_file, _, _), t in under.items():
                own[_owner(caller_file)] += tottime * t / (sum(under.values()) or 1.0)
        else:
            own[_owner(filename)] += tottime
    # The simulator's own time: all of the wall time that no Python callback took.
    own[CPP] = wall - sum(own.values())
    return own, wall, round(seconds / scenario.sensor.period)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=1.0, help="simulated seconds profiled")
    ap.add_argument("--scenario", default="paper_8kg", help="a shipped scenario, or a file")
    ap.add_argument("--load", type=float, default=None, help="payload mass (kg); default: the scenario's")
    args = ap.parse_args(argv)
    scenario = load_scenario(args.scenario)
    if args.load is not None:
        scenario = scenario.with_(**{"payload.mass": args.load})
    own, wall, ticks = profile(scenario, args.seconds)
    total = sum(own.values())
    print(f"The {scenario.name} scenario, {scenario.payload.mass:g} kg, {args.seconds:g} simulated s under cProfile "
          f"({wall:.2f} s wall, {ticks} sensor ticks); microseconds per sensor tick:\n")
    print("| where | us / tick | share |\n|---|---|---|")
    for where, seconds in own.most_common():
        print(f"| {where} | {seconds / ticks * 1e6:.1f} | {seconds / total:.0%} |")
    print(f"| total (profiled) | {total / ticks * 1e6:.1f} | 100% |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
