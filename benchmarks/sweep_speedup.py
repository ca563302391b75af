"""Speed-up of a sweep with 2 local workers over 1, measured in the same command.

    python benchmarks/sweep_speedup.py      # prints the wall times and their ratio

The sweep is the paper's grid (4 loads x N {1, 2}, 8 runs); each timing starts from an
empty output folder so that nothing is skipped.
"""

import tempfile
import time
from pathlib import Path

from rmfc.scenario import Scenario
from rmfc.sweep import execute, expand, make_sweep

RUNS = expand({"payload.mass": [0.0, 1.0, 3.0, 8.0], "controller.N": [1, 2]})


def wall_time(workers: int) -> float:
    with tempfile.TemporaryDirectory() as out:
        start = time.perf_counter()
        execute(make_sweep(f"workers{workers}", Scenario(), RUNS), Path(out), workers=workers)
        return time.perf_counter() - start


if __name__ == "__main__":
    one, two = wall_time(1), wall_time(2)
    print(f"{len(RUNS)} runs: 1 worker {one:.1f} s, 2 workers {two:.1f} s, speed-up {one / two:.2f}x")
