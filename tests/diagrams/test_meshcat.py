"""The Meshcat pieces without a browser: ports, replays, the overlay, pause and stop."""

import base64
import os
import re
import socket
import time
from pathlib import Path

import numpy as np
import pytest
from pydrake.geometry import MeshcatVisualizer
from pydrake.systems.analysis import Simulator

from rmfc.diagrams import LoggedSignals, MakeRmfcDiagram
from rmfc.contact_task import ContactPlan
from rmfc.scenario import Scenario, load_scenario, set_point_pose
from rmfc.app.simulate import simulate
from rmfc.systems.monitoring.meshcat_overlay import F_MW_SLIDER, F_O_SLIDER, MeshcatOverlay
from rmfc.app.viewer import (
    SEEK_SCRIPT, RunControls, SimulateRecording, replay_name, start_meshcat, write_replay,
)

from helpers import missing_dependency


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def packed_commands(html: str):
    """The msgpack commands a StaticHtml page replays (its base64 data: URLs)."""
    return [
        base64.b64decode(data)
        for data in re.findall(r"data:application/octet-binary;base64,([A-Za-z0-9+/=]+)", html)
    ]


def _listening_addresses(port: int) -> set:
    """The IPv4 addresses a TCP port listens on, from /proc/net/tcp (state 0A: LISTEN)."""
    found = set()
    for line in Path("/proc/net/tcp").read_text().splitlines()[1:]:
        local, state = line.split()[1], line.split()[3]
        address, port_hex = local.split(":")
        if state == "0A" and int(port_hex, 16) == port:
            found.add(socket.inet_ntoa(bytes.fromhex(address)[::-1]))
    return found


def click(meshcat, button: str):
    """A browser's click on ``button``, as the websocket message it sends (msgpack map)."""
    if not hasattr(meshcat, "_InjectWebsocketMessage"):  # drake >= 1.51, which make test installs
        missing_dependency("this pydrake cannot inject a websocket message")

    def text(s):
        return bytes([0xA0 | len(s)]) + s.encode()

    meshcat._InjectWebsocketMessage(b"\x82" + text("type") + text("button") + text("name") + text(button))


def test_free_port_is_taken_as_asked():
    port = free_port()
    said = []
    meshcat = start_meshcat(port, say=said.append)
    assert (meshcat.port(), meshcat.web_url(), said) == (port, f"http://localhost:{port}", [])


def test_busy_port_falls_back_to_a_free_one_and_says_which():
    with socket.socket() as busy:
        busy.bind(("127.0.0.1", 0))
        busy.listen()
        port = busy.getsockname()[1]
        said = []
        meshcat = start_meshcat(port, say=said.append)
    assert meshcat.port() != port
    assert said == [f"rmfc: port {port} is busy; Meshcat is on port {meshcat.port()} instead"]


def test_meshcat_listens_on_loopback_only():
    meshcat = start_meshcat(free_port())
    with socket.create_connection(("127.0.0.1", meshcat.port()), timeout=2):
        pass
    # The kernel's table of listening sockets says where the port is bound: loopback only.
    assert _listening_addresses(meshcat.port()) == {"127.0.0.1"}
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as probe:
        try:
            probe.connect(("10.255.255.255", 1))  # sends nothing; picks the outgoing address
            address = probe.getsockname()[0]
        except OSError:
            address = "127.0.0.1"
    if not address.startswith("127."):  # and a connection from outside is refused
        with pytest.raises(OSError):
            socket.create_connection((address, meshcat.port()), timeout=2).close()


def test_replay_write_is_atomic(tmp_path, monkeypatch):
    meshcat = start_meshcat(0)
    target = tmp_path / "replay.html"
    target.write_text("the previous replay")
    monkeypatch.setattr(os, "replace", lambda *a: (_ for _ in ()).throw(OSError("disk full")))
    with pytest.raises(OSError):
        write_replay(meshcat, target)
    assert target.read_text() == "the previous replay"
    assert os.listdir(tmp_path) == ["replay.html"]  # no temporary left behind
    monkeypatch.undo()
    size = write_replay(meshcat, target)
    html = target.read_text()
    assert size == len(html.encode()) > 100_000  # meshcat.js is inside: it plays offline
    assert html.rstrip().endswith("</html>") and SEEK_SCRIPT in html
    assert os.listdir(tmp_path) == ["replay.html"]


def test_without_meshcat_nothing_is_drawn():
    diagram = MakeRmfcDiagram(Scenario())
    names = {s.get_name() for s in diagram.GetSystems()}
    names |= {s.get_name() for s in diagram.GetSubsystemByName("station").GetSystems()}
    assert "meshcat_overlay" not in names
    assert not any(n.startswith("meshcat_visualizer") for n in names)


def test_overlay_draws_frames_path_and_wrenches_and_records_them():
    meshcat = start_meshcat(0)
    diagram = MakeRmfcDiagram(Scenario().with_(**{"payload.mass": 8.0}), meshcat)
    overlay = diagram.GetSubsystemByName("meshcat_overlay")
    assert isinstance(overlay, MeshcatOverlay)
    visualizer = diagram.GetSubsystemByName("station").GetSubsystemByName("meshcat_visualizer")
    assert isinstance(visualizer, MeshcatVisualizer)
    simulator = Simulator(diagram)
    visualizer.StartRecording()
    simulator.AdvanceTo(0.25)  # accelerating towards POSC2: both wrenches are > 1 N
    visualizer.StopRecording()
    visualizer.PublishRecording()
    for path in ("C_desired/x", "C_actual/z", "C_path", "F_mw/shaft/cylinder", "F_o/head"):
        assert meshcat.HasPath(f"/rmfc/{path}"), path
    _, logged = LoggedSignals(diagram, simulator.get_context())
    for slider, name in ((F_MW_SLIDER, "F_S_desired"), (F_O_SLIDER, "F_S_observed")):
        F = logged[name][:, -1]
        assert np.linalg.norm(F[3:]) > 1.0
        # The readout is the force's magnitude at the last publish, on a 0.01 N slider.
        assert meshcat.GetSliderValue(slider) == pytest.approx(np.linalg.norm(F[3:]), abs=0.006)
    (animation,) = [c for c in packed_commands(meshcat.StaticHtml()) if b"set_animation" in c]
    for track in (b"/rmfc/C_desired", b"/rmfc/C_actual", b"/rmfc/F_mw/shaft", b"/rmfc/F_o/head"):
        assert track in animation, track
    assert b".scale" in animation and b".visible" in animation


def test_a_contact_task_draws_the_face_the_probe_and_the_contact_force_live_and_recorded():
    meshcat = start_meshcat(0)
    scenario = load_scenario("contact")
    diagram = MakeRmfcDiagram(scenario, meshcat)
    visualizer = diagram.GetSubsystemByName("station").GetSubsystemByName("meshcat_visualizer")
    simulator = Simulator(diagram)
    visualizer.StartRecording()
    touch = ContactPlan(scenario.contact, set_point_pose(scenario, 0)).nominal_contact_time
    simulator.AdvanceTo(touch + 0.2)  # pressing
    visualizer.StopRecording()
    visualizer.PublishRecording()
    force = "/drake/contact_forces/point/world+hand"  # Drake's ContactVisualizer: the face on the hand
    for path in ("/drake/visualizer/surface_visual", "/drake/visualizer/stanford_arm/hand/stanford_arm/probe_visual",
                 force):
        assert meshcat.HasPath(path), path
    (animation,) = [c for c in packed_commands(meshcat.StaticHtml()) if b"set_animation" in c]
    assert force.encode() in animation


def test_stop_button_ends_the_run_cleanly_with_its_logs():
    meshcat = start_meshcat(0)
    controls = RunControls(meshcat)
    sim_time = []

    def progress(step):
        sim_time.append(step)
        if sum(sim_time) > 0.25:
            click(meshcat, RunControls.STOP)

    result = simulate(Scenario(), meshcat, progress=progress, controls=controls, duration=2.0)
    assert controls.stop_requested()
    assert result.t[-1] == pytest.approx(0.3, abs=1e-9)  # stopped at the next check
    assert result.p_error.shape == (3, len(result.t))


def test_pause_button_toggles():
    meshcat = start_meshcat(0)
    controls = RunControls(meshcat)
    states = [controls.pause_requested()]
    for _ in range(3):
        click(meshcat, RunControls.PAUSE)
        states.append(controls.pause_requested())
    assert states == [False, True, False, True]
    assert not controls.stop_requested()


class PausedFor:
    """Run controls that ask for a pause during their first ``seconds`` (wall time)."""

    def __init__(self, seconds):
        self._until = time.perf_counter() + seconds

    def pause_requested(self):
        return time.perf_counter() < self._until

    def stop_requested(self):
        return False


def test_pause_holds_the_run_until_resumed():
    start = time.perf_counter()
    result = simulate(Scenario(), controls=PausedFor(1.0), duration=0.2)
    assert time.perf_counter() - start > 1.0
    assert result.t[-1] == pytest.approx(0.2, abs=1e-9)


@pytest.mark.slow
def test_grid_worker_writes_the_replay_of_a_recorded_run(tmp_path):
    scenario = Scenario().with_(**{"name": "short", "trajectory.settle_time": 0.1})
    assert replay_name(scenario) == "replay_noload_N2.html"
    path = tmp_path / replay_name(scenario)
    result = SimulateRecording({"short": [path]})(scenario)
    assert result.t[-1] == pytest.approx(result.motion_end + 0.1, abs=1e-9)
    (animation,) = [c for c in packed_commands(path.read_text()) if b"set_animation" in c]
    assert b"/drake/visualizer/" in animation and b"/rmfc/C_actual" in animation
