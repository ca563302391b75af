"""Meshcat in a real (headless) browser: the live page of a run, and its offline replay.

Needs Debian's ``chromium``; ``make test`` installs it (``.ci/ensure-chromium``) or this
module skips with the reason, and fails under CI=true.
"""

import http.server
import os
import re
import shutil
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from helpers import REPO, missing_dependency

pytestmark = pytest.mark.slow

CHROMIUM_FLAGS = [
    "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
    "--disable-background-networking", "--disable-component-update", "--disable-sync",
    "--use-angle=swiftshader", "--enable-unsafe-swiftshader", "--window-size=1280,720",
]
# ms of page time to load, connect and render; it never runs out on a page that keeps
# receiving messages, so a page shot while a run goes waits the wall-clock TIMEOUT instead.
STILL, LIVE = "--virtual-time-budget=2000", "--timeout=30000"
ARM_ORANGE = (0.95, 0.45, 0.05)  # models/stanford_arm.urdf, material rmfc_orange
SHORT_RUN = "name: short\ntrajectory:\n  settle_time: 0.1\n"
EARLY, LATE = 0.6, 2.0  # s: instants of the replay, before and after the 90 deg turn


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="module")
def chromium():
    path = shutil.which("chromium")
    if path is None:
        note = REPO / ".venv" / "chromium-unavailable"
        why = note.read_text().strip() if note.exists() else "not on PATH (make test installs it)"
        missing_dependency(f"chromium not available: {why}")
    return path


def screenshot(chromium, url: str, png: Path, wait: str = STILL) -> np.ndarray:
    """Chromium's headless screenshot of ``url`` as RGB floats in [0, 1], (720, 1280, 3)."""
    profile = png.with_suffix(".profile")  # a fresh profile per shot
    browser = subprocess.Popen(
        [chromium, *CHROMIUM_FLAGS, wait, f"--user-data-dir={profile}", f"--screenshot={png}", url],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True,
    )
    try:
        _, stderr = browser.communicate(timeout=60)
    finally:  # chromium's renderer and GPU processes go with it
        try:
            os.killpg(browser.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
        browser.wait(timeout=10)
    assert browser.returncode == 0 and png.exists(), stderr[-2000:]
    return np.asarray(Image.open(png).convert("RGB"), dtype=float) / 255.0


def orange(image: np.ndarray) -> np.ndarray:
    """Pixels of the arm's orange, lit or shaded: red high, green about half, blue low."""
    r, g, b = image[..., 0], image[..., 1], image[..., 2]
    return (r > 0.45) & (b < 0.25 * r) & (g > 0.25 * r) & (g < 0.70 * r)


def wait_for_line(log: Path, pattern: str, process, timeout: float) -> re.Match:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        match = re.search(pattern, log.read_text())
        if match:
            return match
        assert process.poll() is None, f"rmfc exited early:\n{log.read_text()}"
        time.sleep(0.1)
    raise AssertionError(f"no {pattern!r} within {timeout} s:\n{log.read_text()}")


def _default_ctrl_c() -> None:
    """In the child: Ctrl-C as a terminal gives it, even when this test runs in the
    background of a shell, which starts its jobs with SIGINT ignored."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def stop(process) -> None:
    """Ctrl-C to rmfc's process group, then SIGKILL if it lingers."""
    if process.poll() is None:
        os.killpg(process.pid, signal.SIGINT)
        try:
            process.wait(timeout=10)
        except subprocess.TimeoutExpired:
            os.killpg(process.pid, signal.SIGKILL)
            process.wait(timeout=10)


@pytest.fixture(scope="module")
def shots(chromium, tmp_path_factory):
    """Runs ``rmfc run --meshcat --record``, screenshots its live page while it holds,
    ends it, then screenshots the replay from ``file://`` at two instants. Every
    process has ended when this returns."""
    tmp = tmp_path_factory.mktemp("browser")
    (tmp / "short.yaml").write_text(SHORT_RUN)
    port, log = free_port(), tmp / "rmfc.log"
    started = time.perf_counter()
    with open(log, "w") as out:
        process = subprocess.Popen(
            [sys.executable, "-m", "rmfc.app.cli", "run", "short.yaml", "--out", "res", "--meshcat",
             "--port", str(port), "--realtime", "0", "--hold", "120", "--record", "replay.html"],
            cwd=tmp, stdout=out, stderr=subprocess.STDOUT, start_new_session=True,
            preexec_fn=_default_ctrl_c,
        )
    try:
        url = wait_for_line(log, r"rmfc: Meshcat at (http://\S+)", process, 60).group(1)
        wait_for_line(log, r"rmfc: serving ", process, 120)
        live = screenshot(chromium, url, tmp / "live.png")
    finally:
        stop(process)
    replay = (tmp / "replay.html").as_uri()
    return {
        "url": url, "port": port, "log": log.read_text(), "returncode": process.returncode,
        "live": live,
        "early": screenshot(chromium, f"{replay}#t={EARLY}", tmp / "replay_early.png"),
        "late": screenshot(chromium, f"{replay}#t={LATE}", tmp / "replay_late.png"),
        "replay_bytes": (tmp / "replay.html").stat().st_size,
        "seconds": time.perf_counter() - started,
    }


def test_live_page_is_on_localhost_and_shows_the_arm(shots):
    assert shots["url"] == f"http://localhost:{shots['port']}"
    share = orange(shots["live"]).mean()
    assert share > 0.01, f"the arm's orange covers {share:.2%} of the live page"


def test_server_ends_cleanly_and_frees_its_port(shots):
    assert shots["returncode"] == 0, shots["log"]  # Ctrl-C during --hold ends it cleanly
    with pytest.raises(OSError):
        socket.create_connection(("127.0.0.1", shots["port"]), timeout=2).close()


def test_replay_plays_offline_and_the_arm_moves(shots):
    early, late = orange(shots["early"]), orange(shots["late"])
    assert early.mean() > 0.01 and late.mean() > 0.01, (early.mean(), late.mean())
    moved = (early ^ late).mean()
    assert moved > 0.005, f"only {moved:.2%} of the pixels change between {EARLY} s and {LATE} s"
    assert 1e6 < shots["replay_bytes"] < 20e6


class _Late(http.server.BaseHTTPRequestHandler):
    """Answers every request LATE seconds late: an image that holds a page's load event."""

    LATE = 8.0

    def do_GET(self):
        time.sleep(self.LATE)
        self.send_response(204)
        self.end_headers()

    def log_message(self, *args):
        pass


def live_screenshot(chromium, url: str, png: Path) -> np.ndarray:
    """A screenshot of a page that keeps receiving the scene (a run going on). Virtual time
    never runs out on it, and its load event comes before the scene: the shot is of a
    page that frames ``url`` and whose load waits ``_Late.LATE`` s for an image."""
    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), _Late)
    threading.Thread(target=server.serve_forever, daemon=True).start()
    page = png.with_suffix(".html")
    page.write_text(
        f'<html><body style="margin:0"><iframe src="{url}" style="border:0;width:1280px;height:720px"></iframe>'
        f'<img src="http://127.0.0.1:{server.server_address[1]}/late" style="display:none"></body></html>'
    )
    try:
        return screenshot(chromium, page.as_uri(), png, wait=LIVE)
    finally:
        server.shutdown()


def test_the_live_page_loads_in_headless_chromium_while_a_run_is_going(chromium, tmp_path):
    """``rmfc teleop`` sends the scene every step while it runs; the page still loads."""
    port, log = free_port(), tmp_path / "rmfc.log"
    with open(log, "w") as out:
        process = subprocess.Popen(
            [sys.executable, "-m", "rmfc.app.cli", "teleop", "paper_8kg", "--port", str(port), "--duration", "600"],
            cwd=tmp_path, stdout=out, stderr=subprocess.STDOUT, start_new_session=True, preexec_fn=_default_ctrl_c,
        )
    try:
        wait_for_line(log, r"rmfc: teleop paper_8kg at http://localhost:\d+", process, timeout=120)
        image = live_screenshot(chromium, f"http://localhost:{port}", tmp_path / "live.png")
        assert process.poll() is None  # still running when the page was shot
    finally:
        stop(process)
    assert orange(image).mean() > 0.01  # the arm, as on the page of a finished run
