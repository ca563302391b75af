"""``rmfc teleop``: the arm follows a target moved in Meshcat, in real time."""

from __future__ import annotations

import math
import time
from typing import Callable, Optional

from pydrake.systems.analysis import Simulator

from rmfc.app.viewer import RunControls
from rmfc.diagrams.teleop import MakeTeleopDiagram
from rmfc.scenario import Scenario

#: s of simulated time between checks of the page's buttons.
STEP = 0.05


def run_teleop(scenario: Scenario, meshcat, duration: Optional[float] = None, realtime_rate: float = 1.0,
               say: Callable[[str], None] = print) -> float:
    """Runs the teleoperation diagram until the page's Stop (Escape), Ctrl-C or
    ``duration`` simulated seconds; returns the simulated time reached."""
    diagram = MakeTeleopDiagram(scenario, meshcat)
    controls = RunControls(meshcat)
    simulator = Simulator(diagram)
    simulator.set_target_realtime_rate(realtime_rate)
    simulator.Initialize()
    say(f"rmfc: teleop {scenario.name} at {meshcat.web_url()}: move the target with the sliders or the keys "
        "Q/E S/W A/D (roll, pitch, yaw) and J/L K/I U/O (x, y, z); Escape stops")
    end = math.inf if duration is None else duration
    t = 0.0
    try:
        while t < end - 1e-12 and not controls.stop_requested():
            if controls.pause_requested():
                time.sleep(STEP)
                continue
            t = min(t + STEP, end)
            simulator.AdvanceTo(t)
    except KeyboardInterrupt:
        pass
    return t
