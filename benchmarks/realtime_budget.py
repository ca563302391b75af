"""The real-time budget of a run over LCM: the controller's compute, the round trip, the slots.

    python benchmarks/realtime_budget.py [--scenario link_8kg] [--runs 3] [--rate 1.0] [--controller-tick TICK]
                                         [--load CORE] [--quick] [--results FILE]

Each run is `rmfc robot` + `rmfc control`, fault-free, as two real-time processes on this
machine, each pinned to a core of its own when it has two (``--cpu``). Each figure is
printed with its median and its range over the runs, beside the target of the issues
"Safe on a real link" and 31: the robot's work per tick (advance, encode, publish, poll)
<= 0.3 ms at p99, controller compute per tick (status received to command published)
<= 0.2 ms at p99 and <= 0.1 ms at p50, status-to-command round trip <= 0.5 ms at p99,
>= 98 % of commands within their slot, <= 0.5 % missed robot deadlines, every run completed
with its peak error within 1.25x of the same scenario's in one process (``rmfc run``), and
the arm never farther than 25 mm from its path (or, after a reflex's stop, from where it
stopped). Run it on a quiet machine: the figures are the machine's as much as the code's.
``--load CORE`` runs a competing busy loop pinned to that core for the whole of each run
(the issue's "under load"; its section is ``realtime_budget_load``).
"""

import argparse
import contextlib
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

from pair_bench import scenario_file, section
from results_md import RESULTS, write_section

from lcm_pair import pair_cores, run_pair
from rmfc.app.simulate import metrics, simulate
from rmfc.scenario import load_scenario

BOUND_MM = 25.0  # from the path while tracking, and from the stop point after (lcm_faults' bound)


def _peak(r) -> float:
    return r["runs"][0]["peak_error_mm"]["norm"]


# (row, target, how it reads a run's (robot metrics, control record, the one-process
# peak in mm), better when lower)
FIGURES = [
    ("robot work per tick, p99 (ms)", 0.3, lambda r, c, base: r["lcm"]["tick_ms"]["p99"], True),
    ("robot work per tick, p50 (ms)", None, lambda r, c, base: r["lcm"]["tick_ms"]["p50"], True),
    ("controller compute per tick, p99 (ms)", 0.2, lambda r, c, base: c["compute_ms"]["p99"], True),
    ("controller compute per tick, p50 (ms)", 0.1, lambda r, c, base: c["compute_ms"]["p50"], True),
    ("status-to-command round trip, p99 (ms)", 0.5, lambda r, c, base: r["lcm"]["latency_ms"]["p99"], True),
    ("status-to-command round trip, p50 (ms)", None, lambda r, c, base: r["lcm"]["latency_ms"]["p50"], True),
    ("commands within their slot (%)", 98.0,
     lambda r, c, base: 100.0 * r["lcm"]["commands_in_time"] / r["lcm"]["ticks_after_start"], False),
    ("missed robot deadlines (%)", 0.5,
     lambda r, c, base: 100.0 * r["lcm"]["missed_deadlines_after_start"] / r["lcm"]["ticks_after_start"], True),
    ("peak error / one process's", 1.25, lambda r, c, base: _peak(r) / base, True),
    ("farthest from the path or the stop point (mm)", BOUND_MM,
     lambda r, c, base: max(_peak(r), r["lcm"].get("drift_after_mm", 0.0)), True),
]


@contextlib.contextmanager
def busy_loop(core):
    """A competing ``while True: pass`` pinned to ``core`` while the block runs (None: none)."""
    if core is None:
        yield
        return
    load = subprocess.Popen([sys.executable, "-c", f"import os; os.sched_setaffinity(0, {{{core}}})\nwhile True: pass"])
    try:
        yield
    finally:
        load.kill()
        load.wait()


def _url(index: int) -> str:
    return f"udpm://239.241.129.92:{24000 + (os.getpid() % 500) * 20 + index}?ttl=0"


def _row(name, target, values, lower) -> str:
    median = statistics.median(values)
    met = "-" if target is None else ("yes" if (median <= target if lower else median >= target) else "no")
    limit = "-" if target is None else f"{'<=' if lower else '>='} {target:g}"
    return f"| {name} | {median:.3f} | {min(values):.3f} to {max(values):.3f} | {limit} | {met} |"


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default="link_8kg", help="a scenario file or shipped name")
    parser.add_argument("--runs", type=int, default=3, help="fault-free runs")
    parser.add_argument("--rate", type=float, default=1.0, help="the robot's wall-clock pace (rmfc robot --rate)")
    parser.add_argument("--controller-tick", choices=("fused", "stages"),
                        help="rmfc control's --set controller_tick (default: its own, fused)")
    parser.add_argument("--results", type=Path, default=RESULTS, help="markdown file to write into")
    parser.add_argument("--load", type=int, metavar="CORE", help="a competing busy loop pinned to this core")
    parser.add_argument("--quick", action="store_true", help="one run of a 0.7 s path, to prove it works")
    args = parser.parse_args(argv)
    runs = 1 if args.quick else args.runs
    records = []
    with tempfile.TemporaryDirectory() as folder:
        folder = Path(folder)
        scenario = scenario_file(folder, args.scenario, args.quick)
        base = metrics(simulate(load_scenario(scenario)))["peak_error_mm"]["norm"]
        for index in range(runs):
            tick = ("--set", f"controller_tick={args.controller_tick}") if args.controller_tick else ()
            with busy_loop(args.load):
                run = run_pair(scenario, _url(index), folder, ("--rate", args.rate), tick, cores=pair_cores())
            records.append((run.robot, run.control))
            print(f"run {index + 1}: {run.robot['outcome']}", flush=True)
    rows = [_row(name, target, [read(r, c, base) for r, c in records], lower) for name, target, read, lower in FIGURES]
    outcomes = ", ".join(r["outcome"] for r, _ in records)
    pace = "real time" if args.rate == 1.0 else f"{args.rate:g} of real time"
    ticks = ", ".join(sorted({c["controller_tick"] for _, c in records}))
    loops = ", ".join(sorted({c["loop"] for _, c in records}))
    robots = ", ".join(sorted({r["lcm"]["loop"] for r, _ in records}))
    cores = ", ".join(sorted({f"{r['lcm']['cpu']} and {c['cpu']}" for r, c in records}))
    body = (
        f"`{args.scenario}`{' (quick: a 0.7 s path)' if args.quick else ''}, fault-free, the robot at {pace}, "
        f"the controller's tick {ticks} ({loops} loop), the robot's {robots} loop, cores {cores}, "
        f"{'a busy loop on core ' + str(args.load) + ', ' if args.load is not None else ''}"
        f"{runs} run{'s' if runs > 1 else ''} ({outcomes}); in one process (`rmfc run`) the peak is {base:.3f} mm.\n\n"
        "| figure | median | range | target | met |\n|---|---|---|---|---|\n" + "\n".join(rows) + "\n"
    )
    print(body)
    name = "realtime_budget" if args.load is None else "realtime_budget_load"
    write_section(args.results, section(name, args.rate), body)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
