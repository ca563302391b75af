"""``rmfc teleop``: the arm follows a target moved in Meshcat, in real time."""

from __future__ import annotations

import math
import time
from typing import Callable, Optional

from pydrake.systems.analysis import Simulator

from rmfc.app.control import fused_or_stages
from rmfc.app.viewer import RunControls
from rmfc.diagrams.teleop import MakeTeleopDiagram
from rmfc.scenario import Scenario

#: s of simulated time between checks of the page's buttons.
STEP = 0.05
#: s of wall-clock time between two reports of the real-time rate.
REPORT_EVERY = 5.0
#: A rate this much below the one asked for is reported as below it (the Simulator's
#: pacing itself lands a little under).
SHORTFALL = 0.05


class RateReport:
    """The real-time rate teleop reaches, said every ``every`` wall seconds and at the
    end: simulated over wall-clock seconds spent advancing (a pause is not counted)."""

    def __init__(self, asked: float, say: Callable[[str], None], every: float = REPORT_EVERY):
        self._asked, self._say, self._every = asked, say, every
        self._window = [0.0, 0.0]  # simulated, wall s since the last report
        self._total = [0.0, 0.0]

    def add(self, simulated: float, wall: float) -> None:
        for sums in (self._window, self._total):
            sums[0] += simulated
            sums[1] += wall
        if self._window[1] >= self._every:
            self._say(self._line(*self._window, f"over the last {self._window[1]:.1f} s"))
            self._window = [0.0, 0.0]

    def end(self) -> None:
        if self._total[1] > 0:
            self._say(self._line(*self._total, f"over the whole run ({self._total[0]:.2f} s simulated)"))

    def _line(self, simulated: float, wall: float, over: str) -> str:
        rate = simulated / wall
        line = f"rmfc: teleop: {rate:.2f} x real time {over}"
        if rate < (1 - SHORTFALL) * self._asked:
            line += (f", below the {self._asked:g} x asked for: this machine cannot run the scenario in real "
                     "time, so the arm answers the sliders late")
        return line


def run_teleop(scenario: Scenario, meshcat, duration: Optional[float] = None, realtime_rate: float = 1.0,
               say: Callable[[str], None] = print, report_every: float = REPORT_EVERY) -> float:
    """Runs the teleoperation diagram until the page's Stop (Escape), Ctrl-C or
    ``duration`` simulated seconds, saying the real-time rate it reaches every
    ``report_every`` wall seconds and at the end; returns the simulated time reached."""
    scenario, diagram = fused_or_stages("teleop", scenario, lambda s: MakeTeleopDiagram(s, meshcat), say)
    controls = RunControls(meshcat)
    simulator = Simulator(diagram)
    simulator.set_target_realtime_rate(realtime_rate)
    simulator.Initialize()
    say(f"rmfc: teleop {scenario.name} at {meshcat.web_url()} (controller_tick {scenario.controller_tick}): move the target with the sliders or the keys "
        "Q/E S/W A/D (roll, pitch, yaw) and J/L K/I U/O (x, y, z); Escape stops")
    end = math.inf if duration is None else duration
    report = RateReport(realtime_rate, say, report_every)
    t = 0.0
    try:
        while t < end - 1e-12 and not controls.stop_requested():
            if controls.pause_requested():
                time.sleep(STEP)
                simulator.ResetStatistics()  # the pacing restarts after a pause: no rush to catch up
                continue
            start, step = time.perf_counter(), min(STEP, end - t)
            simulator.AdvanceTo(t + step)
            t += step
            report.add(step, time.perf_counter() - start)
    except KeyboardInterrupt:
        pass
    report.end()
    return t
