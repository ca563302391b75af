"""Whole-diagram cost of the paper's scenario next to its floor, in instructions (figures,
not a timed test).

    python benchmarks/diagram_instructions.py [--duration 0.5] [--quick] [--results FILE]

The same two diagrams as ``diagram_speed.py`` (``MakeRmfcDiagram`` of the paper's
scenario, and its floor: the same plant held by a constant torque, no Python systems),
with no load and with 8 kg, each simulated from rest under valgrind's callgrind, which
counts the instructions executed inside ``Simulator.AdvanceTo`` (building and
``Initialize`` are not counted, and run uninstrumented). Instructions are not seconds: Python runs fewer of them
per cycle than the plant's C++, so this ratio is below the time ratio. But the count
repeats exactly from run to run whatever else the machine does, where the time ratio on
this machine moves by 20 % from one run to the next: this is the figure to compare two
versions by. The four runs go two at a time; the table goes into
``benchmarks/results.md``.
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

from pydrake.systems.analysis import Simulator

from rmfc.diagrams import MakeRmfcDiagram
from rmfc.scenario import Scenario

from diagram_speed import LOADS, floor_diagram, load_name
from results_md import RESULTS, write_section

DIAGRAMS = ("rmfc", "floor")
TOGGLE = "drake::systems::Simulator<double>::AdvanceTo*"


def simulate(diagram_kind: str, load: float, duration: float) -> None:
    """The child: one diagram advanced ``duration`` s from its default context. It says
    ``ready`` once built and waits for a line on stdin: the parent turns callgrind's
    instrumentation on then, so that the imports and the build run at valgrind's plain
    speed (several times faster than instrumented)."""
    scenario = Scenario().with_(**{"payload.mass": load})
    diagram = MakeRmfcDiagram(scenario) if diagram_kind == "rmfc" else floor_diagram(scenario)
    simulator = Simulator(diagram)
    simulator.Initialize()
    print("ready", flush=True)
    sys.stdin.readline()
    simulator.AdvanceTo(duration)


def instructions(diagram_kind: str, load: float, duration: float) -> int:
    """Instructions callgrind counted inside AdvanceTo for one child run."""
    with tempfile.TemporaryDirectory() as folder:
        out = Path(folder) / "callgrind.out"
        command = [
            "valgrind", "--tool=callgrind", "--instr-atstart=no", f"--toggle-collect={TOGGLE}",
            f"--callgrind-out-file={out}",
            sys.executable, __file__, "--child", diagram_kind, str(load), str(duration),
        ]
        # A fixed hash seed: the same dict and set orders, so the same count each run.
        env = dict(os.environ, PYTHONHASHSEED="0")
        child = subprocess.Popen(command, stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                 text=True, env=env)
        ready = child.stdout.readline().strip() == "ready"
        if ready:
            subprocess.run(["callgrind_control", "--instr=on", str(child.pid)], capture_output=True, check=True)
        _, stderr = child.communicate("go\n")
        if not ready or child.returncode != 0:
            raise RuntimeError(f"{diagram_kind} at {load:g} kg under callgrind: {stderr.strip()[-400:]}")
        for line in out.read_text().splitlines():
            if line.startswith("summary:") or line.startswith("totals:"):
                return int(line.split()[1])
    raise RuntimeError(f"{diagram_kind} at {load:g} kg: callgrind wrote no total")


def table(counts: dict, duration: float) -> str:
    per_ms = {key: count / (duration * 1e3) for key, count in counts.items()}
    lines = [
        "| load | rmfc (instructions / simulated ms) | floor | rmfc / floor |",
        "|---|---|---|---|",
    ]
    for load in LOADS:
        rmfc, floor = per_ms[("rmfc", load)], per_ms[("floor", load)]
        lines.append(f"| {load_name(load)} | {rmfc:,.0f} | {floor:,.0f} | {rmfc / floor:.2f} |")
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=0.5, help="simulated s per run (default 0.5)")
    ap.add_argument("--quick", action="store_true", help="0.01 s per run, to prove the script works")
    ap.add_argument("--results", type=Path, default=RESULTS, help="markdown file to write into")
    ap.add_argument("--child", nargs=3, metavar=("DIAGRAM", "LOAD", "DURATION"), help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.child:
        simulate(args.child[0], float(args.child[1]), float(args.child[2]))
        return 0
    if shutil.which("valgrind") is None:
        print("diagram_instructions: valgrind is not on PATH (Debian's package valgrind)", file=sys.stderr)
        return 2
    duration = 0.01 if args.quick else args.duration
    runs = [(kind, load) for load in LOADS for kind in DIAGRAMS]
    with ThreadPoolExecutor(max_workers=2) as pool:
        counts = dict(zip(runs, pool.map(lambda run: instructions(*run, duration), runs)))
    text = (
        f"The paper's scenario (Stanford arm, N = 2) and its floor, as in `diagram_speed`, "
        f"each {duration:g} simulated s from rest under callgrind: instructions executed in "
        "`AdvanceTo` per simulated ms. Repeatable to the instruction for the same code and "
        "versions; Python does fewer instructions per cycle than the plant, so the time "
        "ratio is higher.\n\n" + table(counts, duration)
    )
    print(text)
    write_section(args.results, "diagram_instructions", text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
