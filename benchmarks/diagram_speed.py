"""Whole-diagram speed of the paper's scenario next to its floor (figures, not a timed test).

    python benchmarks/diagram_speed.py [--repeats 5] [--quick] [--results FILE]

Simulated seconds per wall second of ``MakeRmfcDiagram``, the paper's scenario (N = 2)
with no load and with 8 kg, over its whole duration (motion + settle), with each
``controller_tick`` (``stages``, the stage Diagram, and ``fused``), against the floor
measured in the same run: the same plant (``AddArmPlant`` of the same scenario) at the
first set point, driven by a ``ConstantVectorSource`` of the torque that holds it still
against gravity, with no Python systems, simulated for as long. Their ratio is what the
controller, samplers and loggers cost. Only ``AdvanceTo`` is timed (building is not);
each figure is the median of ``--repeats`` runs. The table goes into
``benchmarks/results.md``.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from rmfc.diagrams.arm_plant import AddArmPlant
from rmfc.diagrams import MakePaulPath, MakeRmfcDiagram
from rmfc.diagrams.trajectory import InitialPositions
from rmfc.scenario import Scenario

from results_md import RESULTS, write_section


def floor_diagram(scenario: Scenario):
    """The plant of ``scenario`` at its first set point, held by a constant torque."""
    builder = DiagramBuilder()
    arm = AddArmPlant(builder, scenario)
    plant = arm.plant
    q0 = InitialPositions(scenario, arm)
    plant.SetDefaultPositions(q0)
    context = plant.CreateDefaultContext()
    # M vdot + C v = tau_g + B u: at rest, u = -B^T tau_g holds the arm (B is a permutation).
    u = -plant.MakeActuationMatrix().T @ plant.CalcGravityGeneralizedForces(context)
    source = builder.AddNamedSystem("holding_torque", ConstantVectorSource(u))
    builder.Connect(source.get_output_port(), plant.get_actuation_input_port())
    return builder.Build()


def sim_rate(diagram, duration: float) -> float:
    """Simulated seconds per wall second of ``duration`` s from the default context."""
    simulator = Simulator(diagram)
    simulator.Initialize()
    start = time.perf_counter()
    simulator.AdvanceTo(duration)
    return duration / (time.perf_counter() - start)


LOADS = (0.0, 8.0)  # kg: the paper's lightest and heaviest


#: The controller ticks measured, each a column.
TICKS = ("stages", "fused")


def measure(scenario: Scenario, duration: float, repeats: int) -> dict:
    """load -> {tick: rate, ..., "floor": rate}, medians; the runs of the three diagrams
    alternate, so that a slower spell of the machine hits each."""
    rates = {}
    for load in LOADS:
        loaded = scenario.with_(**{"payload.mass": load})
        diagrams = {tick: MakeRmfcDiagram(loaded.with_(controller_tick=tick)) for tick in TICKS}
        diagrams["floor"] = floor_diagram(loaded)
        runs = [{name: sim_rate(d, duration) for name, d in diagrams.items()} for _ in range(repeats)]
        rates[load] = {name: float(np.median([run[name] for run in runs])) for name in diagrams}
    return rates


def load_name(load: float) -> str:
    """A table row's name for a load (kg)."""
    return "no load" if load == 0 else f"{load:g} kg"


def table(rates: dict) -> str:
    """Each tick's rate and the floor's, and how many times the floor's time each takes."""
    head = [f"{tick} (sim s / wall s)" for tick in TICKS] + ["floor (sim s / wall s)"] + [f"{tick} / floor" for tick in TICKS]
    lines = ["| load | " + " | ".join(head) + " |", "|---" * (len(head) + 1) + "|"]
    for load, r in rates.items():
        cells = [f"{r[name]:.3f}" for name in (*TICKS, "floor")] + [f"{r['floor'] / r[tick]:.2f}" for tick in TICKS]
        lines.append(f"| {load_name(load)} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5, help="runs per diagram (median)")
    ap.add_argument("--quick", action="store_true", help="0.05 s once, to prove the script works")
    ap.add_argument("--results", type=Path, default=RESULTS, help="markdown file to write into")
    args = ap.parse_args(argv)
    scenario = Scenario()
    path = MakePaulPath(scenario)
    duration = 0.05 if args.quick else path.duration + scenario.trajectory.settle_time
    repeats = 1 if args.quick else args.repeats
    rates = measure(scenario, duration, repeats)
    text = (
        f"The paper's scenario (Stanford arm, N = 2) with no load and with 8 kg, {duration:g} "
        f"simulated s from rest, median of {repeats} runs of each diagram (the stage Diagram, "
        "the fused tick, the floor), alternating; only `AdvanceTo` is timed. The floor is the "
        "same plant, load included, held by a constant torque.\n\n" + table(rates)
    )
    print(text)
    write_section(args.results, "diagram_speed", text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
