"""Speed-up of a sweep with 2 local workers over 1, measured in the same command.

    python benchmarks/sweep_speedup.py [--results FILE]

The sweep is the paper's grid (4 loads x N {1, 2}, 8 runs); each timing starts from an
empty output folder so that nothing is skipped. Run it on an otherwise idle machine.
"""

import argparse
import tempfile
import time
from pathlib import Path

from results_md import RESULTS, write_section

from rmfc.scenario import Scenario
from rmfc.app.sweep import execute, load_sweep, make_sweep

# --quick: two runs of a 2 s path (the shortest within the joints' speed limits), to prove the script works.
QUICK = {"trajectory.segment_time": 0.6, "trajectory.transition_time": 0.1, "trajectory.settle_time": 0.0}


def wall_time(runs, workers: int) -> float:
    with tempfile.TemporaryDirectory() as out:
        start = time.perf_counter()
        execute(make_sweep(f"workers{workers}", Scenario(), runs), Path(out), workers=workers)
        return time.perf_counter() - start


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--results", type=Path, default=RESULTS, help="markdown file to write into")
    parser.add_argument("--quick", action="store_true", help="two short runs, to prove the script works")
    args = parser.parse_args(argv)
    runs = [{**QUICK, "payload.mass": m} for m in (3.0, 8.0)] if args.quick else load_sweep("paper").runs
    one, two = wall_time(runs, 1), wall_time(runs, 2)
    text = (
        f"The paper's grid ({len(runs)} runs) as a sweep, from empty output folders.\n\n"
        "| workers | wall s |\n|---|---|\n"
        f"| 1 | {one:.3f} |\n| 2 | {two:.3f} |\n| speed-up | {one / two:.3f}x |\n"
    )
    print(text)
    write_section(args.results, "sweep_speedup", text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
