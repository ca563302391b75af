"""Controller cost per tick against the number of joints n (figures, not a timed test).

    python benchmarks/controller_cost.py [--ticks 2000] [--quick] [--results FILE]

For n = 6 (the Stanford arm, the paper's scenario), 7 (the iiwa-like arm) and 12, 24, 48
(chains), builds the full diagram of that arm's example scenario twice, with RMFC and
with the OSC baseline (``controller.kind: osc``), simulates it briefly so that the arm
is moving, and times one controller tick at that state, many times over:

- RMFC: every stage once, in the diagram's context (inputs from its caches, as in a
  run): the outputs of ``mass_centre_error``, ``servo``, ``wrist_gravity`` and
  ``jacobian_transpose`` (CalcOutput) and one compare-add step of the ``estimator`` (its
  periodic discrete update, applied; controller.N = 1 makes that update unique);
- OSC: the output of ``osc``.

Prints the median per tick (microseconds) and the growth exponent of each, the log-log
slope of cost against n, and writes the table into ``benchmarks/results.md``.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
from pydrake.systems.analysis import Simulator

from rmfc.diagrams import MakeRmfcDiagram
from rmfc.scenario import Scenario, load_scenario

from results_md import RESULTS, write_section

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"
# n -> (arm, scenario file; None = the paper's scenario)
ARMS = {
    6: ("Stanford arm", None),
    7: ("iiwa-like", "iiwa_like.yaml"),
    12: ("chain", "chain12.yaml"),
    24: ("chain", "chain24.yaml"),
    48: ("chain", "chain48.yaml"),
}
RMFC_OUTPUT_STAGES = ("mass_centre_error", "servo", "wrist_gravity", "jacobian_transpose")
STAGES = RMFC_OUTPUT_STAGES + ("estimator",)
MOVING_AT = 0.3  # s: mid-way through the first segment, the arm moving at full speed


def scenario_of(n: int, kind: str) -> Scenario:
    file = ARMS[n][1]
    scenario = load_scenario(SCENARIOS / file) if file else Scenario()
    scenario = scenario.with_(**{"controller.kind": kind})
    return scenario.with_(**{"controller.N": 1}) if kind == "rmfc" else scenario


def moving_diagram(scenario: Scenario, moving_at: float):
    """The diagram of ``scenario`` and its context after ``moving_at`` s of simulation."""
    diagram = MakeRmfcDiagram(scenario)
    simulator = Simulator(diagram)
    simulator.AdvanceTo(moving_at)
    return diagram, simulator.get_mutable_context()


def _output_caller(diagram, context, name: str):
    system = diagram.GetSubsystemByName("controller").GetSubsystemByName(name)
    system_context, output = system.GetMyContextFromRoot(context), system.AllocateOutput()
    return lambda: system.CalcOutput(system_context, output)


def rmfc_stages(diagram, context) -> list:
    """One callable per RMFC stage, in ``STAGES`` order."""
    estimator = diagram.GetSubsystemByName("controller").GetSubsystemByName("estimator")
    estimator_context = estimator.GetMyMutableContextFromRoot(context)

    def compare_add():
        update = estimator.EvalUniquePeriodicDiscreteUpdate(estimator_context)
        estimator_context.SetDiscreteState(update)

    return [_output_caller(diagram, context, name) for name in RMFC_OUTPUT_STAGES] + [compare_add]


def median_times(calls: list, ticks: int, warmup: int = 20) -> np.ndarray:
    """Median time (s) of each call and of their sum over ``ticks`` ticks, one after the
    other within a tick: shape (len(calls) + 1,)."""
    samples = np.empty((ticks, len(calls)))
    for tick in range(-warmup, ticks):
        for k, call in enumerate(calls):
            start = time.perf_counter_ns()
            call()
            if tick >= 0:
                samples[tick, k] = time.perf_counter_ns() - start
    per_tick = np.column_stack([samples, samples.sum(axis=1)])
    return np.median(per_tick, axis=0) * 1e-9


def measure(n: int, ticks: int, moving_at: float) -> dict:
    """Median per-tick cost (s) of each RMFC stage, RMFC in all and OSC, for arm n."""
    rmfc = median_times(rmfc_stages(*moving_diagram(scenario_of(n, "rmfc"), moving_at)), ticks)
    diagram, context = moving_diagram(scenario_of(n, "osc"), moving_at)
    osc = median_times([_output_caller(diagram, context, "osc")], ticks)[-1]
    return {**dict(zip(STAGES, rmfc)), "rmfc": rmfc[-1], "osc": osc}


def growth_exponent(ns, costs) -> float:
    """The slope of log(cost) against log(n), least squares."""
    return float(np.polyfit(np.log(ns), np.log(costs), 1)[0])


def _us(seconds: float) -> str:
    return f"{seconds * 1e6:.1f}"


def table(results: dict) -> str:
    columns = STAGES + ("rmfc", "osc")
    lines = [
        "| n | arm | " + " | ".join(columns) + " | osc / rmfc |",
        "|---" * (len(columns) + 3) + "|",
    ]
    for n, r in results.items():
        cells = " | ".join(_us(r[c]) for c in columns)
        lines.append(f"| {n} | {ARMS[n][0]} | {cells} | {r['osc'] / r['rmfc']:.2f} |")
    for label, ns in (("all n", list(results)), ("n >= 12", [n for n in results if n >= 12])):
        slopes = " | ".join(f"{growth_exponent(ns, [results[n][c] for n in ns]):.2f}" for c in columns)
        lines.append(f"| exponent, {label} | | {slopes} | |")
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--ticks", type=int, default=2000, help="ticks timed per controller")
    ap.add_argument("--quick", action="store_true", help="a few ticks, to prove the script works")
    ap.add_argument("--results", type=Path, default=RESULTS, help="markdown file to write into")
    args = ap.parse_args(argv)
    ticks, moving_at = (5, 0.01) if args.quick else (args.ticks, MOVING_AT)
    results = {n: measure(n, ticks, moving_at) for n in ARMS}
    text = (
        f"Median cost of one controller tick in microseconds, over {ticks} ticks at a moving "
        f"state (t = {moving_at} s of the arm's example scenario). Columns: each RMFC stage, "
        "`rmfc` = all five stages in one tick (median of the per-tick sums), `osc` = the "
        "operational-space baseline. Exponent = log-log slope of cost against n.\n\n"
        + table(results)
    )
    print(text)
    write_section(args.results, "controller_cost", text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
