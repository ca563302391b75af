"""The force task as a user runs it: the face pressed with the commanded force, the wrist
sensor reading it, the metrics pinned to a committed reference, the report's figure."""

import json

import numpy as np
import pytest

from contact_reference import METRICS, REFERENCE, short_run
from rmfc.app.contact import normal_force
from rmfc.app.report import write_report
from rmfc.contact_task import PHASES
from rmfc.scenario import set_point_pose

PINNED = json.loads(REFERENCE.read_text())["contact"]


@pytest.fixture(scope="module")
def run():
    return short_run()


def _end_of(result, phase: str) -> int:
    """The index of the last sample of ``phase``."""
    return int(np.flatnonzero(result.contact.phase == PHASES.index(phase))[-1])


def test_at_the_end_of_the_press_the_face_pushes_back_with_the_commanded_force(run):
    result, _ = run
    k = _end_of(result, "press")
    np.testing.assert_allclose(normal_force(result)[k], result.scenario.contact.force, rtol=0.01)


def test_the_wrist_sensor_reads_the_contact_through_the_hand(run):
    result, _ = run
    k = _end_of(result, "press")
    R_WS = set_point_pose(result.scenario, 0).rotation().matrix()  # C has S's orientation; held within mrad
    f_W_sensor = R_WS @ result.F_S_observed[3:, k]  # what the arm pushes the hand with, beyond gravity
    np.testing.assert_allclose(f_W_sensor, -result.contact.f_W_contact[:, k], atol=0.05)


@pytest.mark.parametrize("key", METRICS)
def test_each_contact_metric_is_within_10_percent_of_the_reference(run, key):
    _, record = run
    reference = PINNED[key]
    np.testing.assert_allclose(record["contact"][key], reference, rtol=0.10, atol=1e-3 if reference == 0 else 0)


def test_the_report_has_the_contact_section_and_the_force_figure(run, tmp_path):
    result, _ = run
    (record,) = write_report([result], tmp_path, {"command": "test"})
    written = json.loads((tmp_path / "metrics.json").read_text())["runs"][0]
    assert written["contact"]["phases"] == record["contact"]["phases"]
    assert list(written["contact"]["phases"]) == list(PHASES)
    assert (tmp_path / f"contact_force_{result.scenario.name}.png").stat().st_size > 10_000
