"""Controller cost per tick against the number of joints n (figures, not a timed test).

    python benchmarks/controller_cost.py [--ticks 2000] [--quick] [--results FILE]

For n = 6 (the Stanford arm, the paper's scenario), 7 (the iiwa-like arm) and 12, 24, 48
(chains), builds the full diagram of that arm's example scenario twice, with RMFC and
with the OSC baseline (``controller.kind: osc``), simulates it briefly so that the arm
is moving, and times one controller tick at that state, many times over:

- each tick starts as a real one does: the samples feeding the controller (encoders,
  wrist sensor, trajectory, servo sampler) are marked new, so every cache downstream of
  them is stale; each stage's inputs are then evaluated (untimed), and the stage alone is
  timed;
- RMFC: the outputs of ``mass_centre_error``, ``servo``, ``wrist_gravity`` and
  ``jacobian_transpose`` (CalcOutput) and one compare-add step of the ``estimator`` (its
  periodic discrete update, applied; controller.N = 1 makes that update unique);
- OSC: the output of ``osc``.

``rmfc / sensor tick`` amortises the servo-rate stages (``mass_centre_error``, ``servo``)
over the dt/dS sensor ticks of a servo period, as a run does; ``osc / sensor tick`` does
the same for the OSC, which also runs once per servo period. Prints the median per tick
(microseconds), the p99 of RMFC's per-tick total, and the growth exponent of each (the
log-log slope of cost against n), and writes the table into ``benchmarks/results.md``.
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
SERVO_RATE = ("mass_centre_error", "servo")  # once per servo period; the rest per sensor tick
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


SAMPLES = (("station", "encoders"), ("station", "wrist_sensor"), ("trajectory",), ("controller", "servo_encoders"))


def _system(diagram, path):
    for name in path:
        diagram = diagram.GetSubsystemByName(name)
    return diagram


def new_samples(diagram, context):
    """A callable that marks every sample feeding the controller as new, as each tick does."""
    contexts = [_system(diagram, path).GetMyMutableContextFromRoot(context) for path in SAMPLES]
    return lambda: [c.get_mutable_discrete_state() for c in contexts]


def _stage(diagram, context, name: str):
    """(prepare: evaluates the stage's inputs, the stage's system and its context)."""
    system = _system(diagram, ("controller", name))
    system_context = system.GetMyMutableContextFromRoot(context)
    inputs = [system.get_input_port(i) for i in range(system.num_input_ports())]
    prepare = lambda: [port.Eval(system_context) for port in inputs if port.HasValue(system_context)]  # noqa: E731
    return prepare, system, system_context


def _output_caller(diagram, context, name: str):
    prepare, system, system_context = _stage(diagram, context, name)
    output = system.AllocateOutput()
    return prepare, lambda: system.CalcOutput(system_context, output)


def rmfc_stages(diagram, context) -> list:
    """(prepare, call) per RMFC stage, in ``STAGES`` order."""
    prepare, estimator, estimator_context = _stage(diagram, context, "estimator")

    def compare_add():
        update = estimator.EvalUniquePeriodicDiscreteUpdate(estimator_context)
        estimator_context.SetDiscreteState(update)

    return [_output_caller(diagram, context, name) for name in RMFC_OUTPUT_STAGES] + [(prepare, compare_add)]


def tick_times(calls: list, ticks: int, new_tick, warmup: int = 20) -> np.ndarray:
    """Time (s) of each call in each of ``ticks`` ticks, shape (ticks, len(calls)); each
    tick starts with ``new_tick()``, and each call's ``prepare`` is not timed."""
    samples = np.empty((ticks, len(calls)))
    for tick in range(-warmup, ticks):
        new_tick()
        for k, (prepare, call) in enumerate(calls):
            prepare()
            start = time.perf_counter_ns()
            call()
            if tick >= 0:
                samples[tick, k] = time.perf_counter_ns() - start
    return samples * 1e-9


def measure(n: int, ticks: int, moving_at: float) -> dict:
    """Median per-tick cost (s) of each RMFC stage, of RMFC and OSC per sensor tick, and
    the p99 of RMFC's, for arm n."""
    scenario = scenario_of(n, "rmfc")
    per_servo = round(scenario.controller.servo_period / scenario.sensor.period)
    diagram, context = moving_diagram(scenario, moving_at)
    stages = tick_times(rmfc_stages(diagram, context), ticks, new_samples(diagram, context))
    weights = np.array([1 / per_servo if s in SERVO_RATE else 1.0 for s in STAGES])
    rmfc = stages @ weights
    diagram, context = moving_diagram(scenario_of(n, "osc"), moving_at)
    osc = tick_times([_output_caller(diagram, context, "osc")], ticks, new_samples(diagram, context))[:, 0]
    return {
        **dict(zip(STAGES, np.median(stages, axis=0))),
        "rmfc / sensor tick": np.median(rmfc), "rmfc p99": np.percentile(rmfc, 99),
        "osc / sensor tick": np.median(osc) / per_servo,
    }


def growth_exponent(ns, costs) -> float:
    """The slope of log(cost) against log(n), least squares."""
    return float(np.polyfit(np.log(ns), np.log(costs), 1)[0])


def _us(seconds: float) -> str:
    return f"{seconds * 1e6:.1f}"


def table(results: dict) -> str:
    columns = STAGES + ("rmfc / sensor tick", "rmfc p99", "osc / sensor tick")
    lines = [
        "| n | arm | " + " | ".join(columns) + " | osc / rmfc |",
        "|---" * (len(columns) + 3) + "|",
    ]
    for n, r in results.items():
        cells = " | ".join(_us(r[c]) for c in columns)
        ratio = r["osc / sensor tick"] / r["rmfc / sensor tick"]
        lines.append(f"| {n} | {ARMS[n][0]} | {cells} | {ratio:.2f} |")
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
        f"state (t = {moving_at} s of the arm's example scenario), every sample new at each "
        "tick. Columns: each RMFC stage; `rmfc / sensor tick` = the five stages with the "
        "servo-rate ones amortised over a servo period (median of the per-tick sums, and its "
        "p99); `osc / sensor tick` = the operational-space baseline, amortised the same way. "
        "Exponent = log-log slope of cost against n.\n\n"
        + table(results)
    )
    print(text)
    write_section(args.results, "controller_cost", text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
