"""Whole-diagram speed of the paper's scenario next to its floor (figures, not a timed test).

    python benchmarks/diagram_speed.py [--repeats 3] [--quick] [--results FILE]

Simulated seconds per wall second of ``MakeRmfcDiagram(Scenario())``, the paper's
scenario (no load, N = 2), over its whole duration (motion + settle), against the floor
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


def measure(scenario: Scenario, duration: float, repeats: int) -> dict:
    diagrams = {"rmfc": MakeRmfcDiagram(scenario), "floor": floor_diagram(scenario)}
    return {name: float(np.median([sim_rate(d, duration) for _ in range(repeats)]))
            for name, d in diagrams.items()}


def table(rates: dict) -> str:
    return "\n".join([
        "| diagram | sim s / wall s |",
        "|---|---|",
        f"| rmfc (paper's scenario) | {rates['rmfc']:.3f} |",
        f"| floor (plant + constant torque) | {rates['floor']:.3f} |",
        f"| ratio floor / rmfc | {rates['floor'] / rates['rmfc']:.1f} |",
    ])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3, help="runs per diagram (median)")
    ap.add_argument("--quick", action="store_true", help="0.05 s once, to prove the script works")
    ap.add_argument("--results", type=Path, default=RESULTS, help="markdown file to write into")
    args = ap.parse_args(argv)
    scenario = Scenario()
    path = MakePaulPath(scenario)
    duration = 0.05 if args.quick else path.duration + scenario.trajectory.settle_time
    repeats = 1 if args.quick else args.repeats
    rates = measure(scenario, duration, repeats)
    text = (
        f"The paper's scenario (Stanford arm, no load, N = 2), {duration:g} simulated s "
        f"from rest, median of {repeats} runs; only "
        "`AdvanceTo` is timed.\n\n" + table(rates)
    )
    print(text)
    write_section(args.results, "diagram_speed", text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
