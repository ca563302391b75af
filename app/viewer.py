"""Drake's Meshcat for rmfc: served on localhost only, run controls, recorded replays."""

from __future__ import annotations

import dataclasses
import logging
import math
import time
from pathlib import Path
from typing import Callable, Dict, List, Optional

from pydrake.geometry import Meshcat, MeshcatParams

from rmfc.app.files import write_atomically
from rmfc.scenario import Scenario
from rmfc.app.simulate import RunResult, simulate

DEFAULT_PORT = 7000
# Looking at the arm's work space (W's origin is the pedestal's foot) from the front
# right, a little above the set points.
CAMERA_W = (1.05, -0.8, 0.65)
TARGET_W = (0.40, 0.0, 0.22)

# Opens a replay paused at an instant: replay.html#t=2.5 (seconds into the recording).
SEEK_SCRIPT = """<script>
// rmfc: replay.html#t=SECONDS opens the recording paused at that instant.
(function () {
  const match = /[#&?]t=([0-9.]+)/.exec(location.hash + "&" + location.search);
  if (!match) return;
  const t = parseFloat(match[1]);
  const timer = setInterval(function () {
    const animator = viewer.animator;
    if (!animator || !animator.actions || animator.actions.length === 0) return;
    clearInterval(timer);
    animator.pause();
    animator.seek(t);
  }, 20);
})();
</script>
"""


def start_meshcat(
    port: int = DEFAULT_PORT, say: Callable[[str], None] = print, quiet: bool = False
) -> Meshcat:
    """Starts Drake's Meshcat listening on localhost only (never every interface).

    ``port`` 0 takes any free port. If ``port`` is busy, falls back to a free one and
    says which through ``say``. Sets the default camera on the arm. ``quiet`` silences
    Drake's "Meshcat listening" line (for headless recording).
    """
    if port != 0 and not 1024 <= port <= 65535:  # Meshcat would abort the process
        raise ValueError(f"Meshcat port {port} is not 0 or in 1024-65535")
    if quiet:
        drake_log = logging.getLogger("drake")
        level = drake_log.level
        drake_log.setLevel(logging.WARNING)
        try:
            return start_meshcat(port, say)
        finally:
            drake_log.setLevel(level)
    try:
        meshcat = Meshcat(MeshcatParams(host="localhost", port=port))
    except RuntimeError:
        if port == 0:
            raise
        meshcat = Meshcat(MeshcatParams(host="localhost", port=0))
        say(f"rmfc: port {port} is busy; Meshcat is on port {meshcat.port()} instead")
    meshcat.SetCameraPose(CAMERA_W, TARGET_W)
    return meshcat


class RunControls:
    """The Meshcat buttons that pause (and resume) or stop a run.

    ``simulate(..., controls=RunControls(meshcat))`` waits while paused and ends the run
    cleanly (its logs up to then are kept) on Stop; Stop also ends ``hold``.
    Keys: Space pauses or resumes, Escape stops.
    """

    STOP = "Stop"
    PAUSE = "Pause / resume"

    def __init__(self, meshcat: Meshcat):
        self._meshcat = meshcat
        meshcat.AddButton(self.STOP, "Escape")
        meshcat.AddButton(self.PAUSE, "Space")

    def stop_requested(self) -> bool:
        return self._meshcat.GetButtonClicks(self.STOP) > 0

    def pause_requested(self) -> bool:
        return self._meshcat.GetButtonClicks(self.PAUSE) % 2 == 1


def hold(
    meshcat: Meshcat, seconds: Optional[float] = None, controls: Optional[RunControls] = None,
    say: Callable[[str], None] = print,
) -> None:
    """Keeps serving ``meshcat`` for ``seconds`` (None: until Ctrl-C) or until Stop."""
    until = "Ctrl-C" if seconds is None else f"{seconds:g} s or Ctrl-C"
    say(f"rmfc: serving {meshcat.web_url()} until {until}")
    end = math.inf if seconds is None else time.monotonic() + seconds
    try:
        while time.monotonic() < end and not (controls and controls.stop_requested()):
            time.sleep(min(0.1, max(0.0, end - time.monotonic())))
    except KeyboardInterrupt:
        pass


def replay_html(meshcat: Meshcat) -> str:
    """Meshcat's self-contained snapshot (scene and published recording), which plays
    offline from ``file://``, with ``#t=SECONDS`` support (see ``SEEK_SCRIPT``)."""
    html = meshcat.StaticHtml()
    end = html.rfind("</body>")
    return html[:end] + SEEK_SCRIPT + html[end:] if end >= 0 else html + SEEK_SCRIPT


def write_replay(meshcat: Meshcat, path: Path) -> int:
    """Writes ``replay_html(meshcat)`` to ``path`` atomically; returns its size (bytes)."""
    data = replay_html(meshcat).encode()
    write_atomically(Path(path), data)
    return len(data)


def replay_name(scenario: Scenario, stem: str = "replay") -> str:
    """``<stem>_noload_N1.html``, ``<stem>_8kg_N2.html``: a grid run's replay file."""
    load = "noload" if scenario.payload.mass == 0 else f"{scenario.payload.mass:g}kg"
    return f"{stem}_{load}_N{scenario.controller.N}.html"


@dataclasses.dataclass
class SimulateRecording:
    """Simulates one scenario; those named in ``replays`` are also recorded, headless,
    into a Meshcat of their own (any free localhost port) and written to their paths.

    Picklable, so that ``rmfc.app.sweep.execute(..., simulate_fn=SimulateRecording(...))`` records in
    its worker processes.
    """

    replays: Dict[str, List[Path]]  # scenario name -> its replay files

    def __call__(self, scenario: Scenario) -> RunResult:
        paths = self.replays.get(scenario.name)
        if not paths:
            return simulate(scenario)
        meshcat = start_meshcat(0, quiet=True)
        result = simulate(scenario, meshcat, record=True)
        for path in paths:
            write_replay(meshcat, path)
        return result
