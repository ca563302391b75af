"""Wire the station, the trajectory and the RMFC controller by hand, as for your own
station or robot: exactly what MakeRmfcDiagram builds, less its extra loggers.

    python examples/station_and_controller.py [SECONDS]     # default: the whole scenario
"""

import sys

import numpy as np

from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import LogVectorOutput

from rmfc import MakeArmStation, MakeRmfcController, MakeTrajectorySource, load_scenario
from rmfc.app.simulate import control_point_errors


def build(scenario):
    builder = DiagramBuilder()
    station = builder.AddNamedSystem("station", MakeArmStation(scenario))
    trajectory = builder.AddNamedSystem("trajectory", MakeTrajectorySource(scenario))
    controller = builder.AddNamedSystem("controller", MakeRmfcController(scenario))
    for name in ("estimated_state", "wrist_wrench"):
        builder.Connect(station.GetOutputPort(name), controller.GetInputPort(name))
    for name in ("X_WC_desired", "V_WC_desired", "A_WC_desired"):
        builder.Connect(trajectory.GetOutputPort(name), controller.GetInputPort(name))
    builder.Connect(controller.GetOutputPort("actuation"), station.GetInputPort("actuation"))
    LogVectorOutput(station.GetOutputPort("state"), builder, scenario.sensor.period).set_name("state_log")
    return builder.Build()


if __name__ == "__main__":
    scenario = load_scenario("paper").with_(**{"payload.mass": 8.0})
    diagram = build(scenario)
    simulator = Simulator(diagram)
    duration = float(sys.argv[1]) if len(sys.argv) > 1 else 4.9
    simulator.AdvanceTo(duration)
    p_error, _ = control_point_errors(scenario, diagram, simulator.get_context())
    print(f"final error {1e3 * np.linalg.norm(p_error[:, -1]):.4f} mm after {duration} s")  # the norm, as metrics.json
