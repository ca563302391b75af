"""The force task as a user runs it: the face pressed with the commanded force, the wrist
sensor reading it, the metrics pinned to a committed reference, the report's figure."""

import json

import numpy as np
import pytest

from contact_reference import BASELINES, METRICS, REFERENCE, SHORT, short_run
from rmfc.app.contact import normal_force
from rmfc.app.report import write_report, write_sweep_report
from rmfc.app.sweep import load_result, result_path, run_one
from rmfc.contact_task import PHASES
from rmfc.scenario import load_scenario, set_point_pose

PINNED = json.loads(REFERENCE.read_text())["contact"]


@pytest.fixture(scope="module")
def run():
    return short_run()


@pytest.fixture(scope="module")
def baseline_runs():
    """name -> (RunResult, record) of each baseline on the same shortened task."""
    return {name: short_run(name) for name in BASELINES}


@pytest.fixture(scope="module")
def panda_run():
    return short_run("panda_contact")


def _end_of(result, phase: str) -> int:
    """The index of the last sample of ``phase``."""
    return int(np.flatnonzero(result.contact.phase == PHASES.index(phase))[-1])


def _presses_with_the_force_that_its_sensor_reads(result):
    """At the end of the press the face pushes back with f_d, and F_o (the sensor beyond
    the load's weight, turned into W) is the contact's reaction."""
    k = _end_of(result, "press")
    np.testing.assert_allclose(normal_force(result)[k], result.scenario.contact.force, rtol=0.01)
    R_WS = set_point_pose(result.scenario, 0).rotation().matrix()  # C has S's orientation; held within mrad
    np.testing.assert_allclose(R_WS @ result.F_S_observed[3:, k], -result.contact.f_W_contact[:, k], atol=0.05)


def test_at_the_end_of_the_press_the_face_pushes_back_with_f_d_and_the_sensor_reads_it(run):
    _presses_with_the_force_that_its_sensor_reads(run[0])


def _pinned(record, reference, key):
    if reference[key] is None:  # never (settled)
        assert record["contact"][key] is None
        return
    np.testing.assert_allclose(record["contact"][key], reference[key], rtol=0.10,
                               atol=1e-3 if reference[key] == 0 else 0)


@pytest.mark.parametrize("key", METRICS)
def test_each_contact_metric_is_within_10_percent_of_the_reference(run, key):
    _pinned(run[1], PINNED["rmfc"], key)


@pytest.mark.parametrize("key", METRICS)
@pytest.mark.parametrize("name", BASELINES)
def test_each_baselines_contact_metric_is_within_10_percent_of_its_reference(baseline_runs, name, key):
    _pinned(baseline_runs[name][1], PINNED[name], key)


@pytest.mark.parametrize("key", METRICS)
def test_each_of_the_pandas_contact_metrics_is_within_10_percent_of_its_reference(panda_run, key):
    _pinned(panda_run[1], PINNED["panda_contact"], key)


def test_the_panda_presses_the_table_with_the_commanded_force_and_its_sensor_reads_it(panda_run):
    _presses_with_the_force_that_its_sensor_reads(panda_run[0])


def test_the_hybrid_osc_presses_with_the_commanded_force_and_observes_it_as_rmfc_does(baseline_runs):
    """Its force loop closes on F_S_observed = reading - F_gw, the baselines' own."""
    _presses_with_the_force_that_its_sensor_reads(baseline_runs[BASELINES[0]][0])


def test_the_impedance_push_has_no_force_command(baseline_runs):
    push, _ = baseline_runs[BASELINES[1]]
    np.testing.assert_array_equal(push.contact.force_command, 0.0)


def test_the_report_has_the_contact_section_and_the_force_figure(run, tmp_path):
    result, _ = run
    (record,) = write_report([result], tmp_path, {"command": "test"})
    written = json.loads((tmp_path / "metrics.json").read_text())["runs"][0]
    assert written["contact"]["phases"] == record["contact"]["phases"]
    assert list(written["contact"]["phases"]) == list(PHASES)
    assert (tmp_path / f"contact_force_{result.scenario.name}.png").stat().st_size > 10_000


def test_a_sweep_keeps_each_contact_runs_logs_and_plots_the_runs_side_by_side(run, baseline_runs, tmp_path):
    results = {r.scenario.name: r for r, _ in (run, *baseline_runs.values())}
    base = load_scenario("contact")
    runs = [dict(SHORT, name=name) for name in results]
    (tmp_path / "runs").mkdir()
    records = [run_one(base, o, str(tmp_path / "runs"), lambda s: results[s.name]) for o in runs]
    loaded = [load_result(base, o, result_path(tmp_path, base, o)) for o in runs]
    for result, again in zip(results.values(), loaded):
        for name in ("f_W_contact", "force_command", "phase"):
            np.testing.assert_array_equal(getattr(again.contact, name), getattr(result.contact, name))
        assert again.contact.found[0] == result.contact.found[0]
        np.testing.assert_array_equal(again.contact.found[1], result.contact.found[1])
    write_sweep_report(records, tmp_path, loaded)
    rows = (tmp_path / "contact.md").read_text().splitlines()[2:]
    assert [row.split(" | ")[0] for row in rows] == [f"| {name}" for name in results]
    assert (tmp_path / "contact_comparison.png").stat().st_size > 20_000
