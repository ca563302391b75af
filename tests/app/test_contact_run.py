"""The force task as a user runs it: the face pressed with the commanded force, the wrist
sensor reading it, the metrics pinned to a committed reference, the report's figure."""

import dataclasses
import json

import numpy as np
import pytest

from contact_reference import BASELINES, METRICS, REFERENCE, SHORT, STIFF, short_run
from helpers import planned_contact_run
from rmfc.app import cli, cmd_run, cmd_sweep
from rmfc.app.contact import contact_metrics, normal_force, probe_depth, verdict
from rmfc.app.exit_codes import MISSED
from rmfc.app.report import write_report
from rmfc.app.report_contact import contact_comparison_figure, contact_table
from rmfc.app.report_sweep import write_sweep_report
from rmfc.app.sweep import execute, load_result, result_path, run_one
from rmfc.contact_task import PHASES, face_normal
from rmfc.models.contact import PROBE_STIFFNESS_RATIO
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


@pytest.fixture(scope="module")
def stiff_run():
    return short_run(STIFF)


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
    # A zero reference (contact_lost_ms: every pinned run keeps its contact) checks only
    # zero; the window it is counted over is test_contact_lost_ms_counts_..._the_hold's.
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
    """Its force loop closes on F_S_observed = reading - F_gw, the baselines' own, and its
    record says that it reads the sensor."""
    result, record = baseline_runs[BASELINES[0]]
    _presses_with_the_force_that_its_sensor_reads(result)
    assert record["model_knowledge"].endswith("+ the wrist sensor (the normal force)")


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


def test_a_run_stopped_before_its_slide_has_no_slide_metrics_and_is_still_reported(run, tmp_path):
    result, _ = run
    k = int(np.flatnonzero(result.contact.phase == PHASES.index("slide"))[0])  # cut at the slide's start
    c = result.contact
    contact = dataclasses.replace(c, f_W_contact=c.f_W_contact[:, :k], force_command=c.force_command[:, :k],
                                  phase=c.phase[:k])
    cut = dataclasses.replace(result, t=result.t[:k], p_error=result.p_error[:, :k], contact=contact,
                              diverged="stopped before the slide (test)")
    metrics = contact_metrics(cut)
    for key in ("force_rms_error_N", "force_peak_error_N", "tangential_peak_mm", "tangential_rms_mm"):
        assert metrics[key] is None, key
    np.testing.assert_allclose(metrics["impact_peak_N"], PINNED["rmfc"]["impact_peak_N"], rtol=0.10)
    record = {"name": "cut", "controller": "rmfc", "diverged": True, "diverged_reason": cut.diverged, "contact": metrics}
    assert contact_table([record]).splitlines()[2].startswith("| cut | rmfc | - | ")
    assert contact_comparison_figure([cut]).startswith(b"\x89PNG")


def test_contact_lost_ms_counts_the_samples_below_lost_below_from_the_contact_to_the_end_of_the_hold(rng):
    """docs/contact.md's window: ramp_up, press, slide and hold; not the approach, nor the
    ramp down that lets go on purpose, nor the lift off the face."""
    scenario = load_scenario("contact").with_(**SHORT)
    planned = planned_contact_run(scenario, rng)
    config, dS, c = scenario.contact, scenario.sensor.period, planned.contact
    n = face_normal(config, true=True)

    def lost_ms(dips: dict) -> float:
        """contact_lost_ms with the normal force at half lost_below for dips[phase]
        samples in the middle of each phase named."""
        f = normal_force(planned)
        for name, samples in dips.items():
            k = np.flatnonzero(c.phase == PHASES.index(name))
            f[k[len(k) // 2:][:samples]] = 0.5 * config.lost_below
        dipped = dataclasses.replace(planned, contact=dataclasses.replace(c, f_W_contact=np.outer(n, f)))
        return contact_metrics(dipped)["contact_lost_ms"]

    # The plan's own force is below lost_below before the contact, at the end of the ramp
    # down and over the lift: none of it counts.
    assert np.count_nonzero(normal_force(planned) < config.lost_below) > 0.2 / dS
    assert lost_ms({}) == 0.0
    np.testing.assert_allclose(lost_ms({"press": 30, "hold": 20}), 50 * dS * 1e3, rtol=1e-12)  # not in the slide
    np.testing.assert_allclose(lost_ms({"slide": 40}), 40 * dS * 1e3, rtol=1e-12)  # only in the slide
    np.testing.assert_allclose(lost_ms({"ramp_up": 5, "ramp_down": 60}), 5 * dS * 1e3, rtol=1e-12)


def test_at_the_end_of_the_press_the_probe_is_as_deep_in_the_face_as_the_force_over_the_stiffness(run):
    """probe_depth is C's height above the simulated face, from the plant's C: at rest the
    point contact's force is k x, k the face's and the probe's stiffness in series."""
    result, _ = run
    k = _end_of(result, "press")
    config = result.scenario.contact
    stiffness = config.stiffness / (1 + 1 / PROBE_STIFFNESS_RATIO)
    np.testing.assert_allclose(probe_depth(result)[k], normal_force(result)[k] / stiffness, rtol=1e-4)


def test_on_a_face_50_times_stiffer_the_probe_bounces_and_the_contact_it_loses_is_pinned(stiff_run):
    """A real run that loses contact (issue 32: the force loop cannot hold a 1e6 N/m face):
    the time lost, after the ramp and in all, and the force RMS within 10 % of the
    reference, and the verdict says what it missed, by how much."""
    contact, pinned = stiff_run[1]["contact"], PINNED[STIFF]
    for key in ("contact_lost_ms", "contact_lost_after_ramp_ms", "force_rms_error_N"):
        np.testing.assert_allclose(contact[key], pinned[key], rtol=0.10, err_msg=key)
    assert contact["missed"] == (
        f"contact lost {contact['contact_lost_after_ramp_ms']:.0f} ms after the ramp (contact.max_lost_ms 20), "
        f"force RMS {contact['force_rms_error_N']:.3f} N over the slide (contact.tolerance_N 1)")


def test_a_force_task_misses_on_contact_lost_after_the_ramp_on_the_force_rms_and_on_the_probes_depth(rng):
    """The three bounds of the verdict, each just passed and just kept, on the plan's own
    run (the face pushing back with the commanded force, C on its path), the face raised
    5 mm off W's origin so that its height counts in the probe's depth."""
    scenario = load_scenario("contact").with_(**SHORT, **{"contact.position": [0.75, 0.25, 0.005]})
    planned = planned_contact_run(scenario, rng)
    config, dS, c = scenario.contact, scenario.sensor.period, planned.contact
    n, f = face_normal(config, true=True), normal_force(planned)
    on_path = np.zeros_like(planned.p_error)
    in_phase = {name: np.flatnonzero(c.phase == PHASES.index(name)) for name in PHASES}

    def missed(f=f, p_error=on_path):
        run = dataclasses.replace(planned, p_error=p_error, contact=dataclasses.replace(c, f_W_contact=np.outer(n, f)))
        return contact_metrics(run)["missed"]

    def lost_in(phase: str, samples: int):
        dipped = f.copy()
        dipped[in_phase[phase][:samples]] = 0.0
        return missed(dipped)

    def sunk(depth: float):  # C this far below its path along n, through the slide
        p_error = on_path.copy()
        p_error[:, in_phase["slide"]] = -depth * n[:, None]
        return missed(p_error=p_error)

    allowed = round(config.max_lost_ms * 1e-3 / dS)
    assert missed() is None
    assert lost_in("press", allowed) is None
    assert lost_in("hold", allowed + 1) == f"contact lost {(allowed + 1) * dS * 1e3:.0f} ms after the ramp (contact.max_lost_ms 20)"
    assert lost_in("ramp_up", 10 * allowed) is None  # the impact's transient, not judged
    slide = np.isin(np.arange(len(f)), in_phase["slide"])
    assert missed(f + 0.99 * config.tolerance_N * slide) is None
    assert missed(f + 1.01 * config.tolerance_N * slide) == "force RMS 1.010 N over the slide (contact.tolerance_N 1)"
    assert sunk(0.99 * config.probe_radius) is None  # the probe's surface 9.9 mm in: C still above the face
    assert sunk(1.01 * config.probe_radius) == "the probe 10.1 mm into the face, deeper than its radius (10 mm)"


def test_a_force_task_that_never_touched_the_face_missed_it(rng):
    planned = planned_contact_run(load_scenario("contact").with_(**SHORT), rng)
    c = planned.contact
    in_the_air = dataclasses.replace(planned, contact=dataclasses.replace(
        c, f_W_contact=np.zeros_like(c.f_W_contact), phase=np.zeros_like(c.phase), found=None))
    record = {"diverged": False, "contact": contact_metrics(in_the_air)}
    assert verdict(record) == "missed: never touched the face"


def _set(overrides: dict) -> list:
    """The command line's ``--set`` of ``overrides``."""
    return [arg for key, value in overrides.items() for arg in ("--set", f"{key}={value}")]


def _as(result):
    """A simulate_fn that gives ``result`` (a RunResult of the same task) for a scenario."""
    return lambda scenario, *args, **kwargs: dataclasses.replace(result, scenario=scenario)


def test_a_run_whose_force_task_missed_says_so_in_its_line_and_metrics_and_exits_6(stiff_run, tmp_path, capsys,
                                                                                    monkeypatch):
    result, record = stiff_run
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(cmd_run, "simulate", _as(result))
    code = cli.main(["run", "contact", "--out", "o", *_set({**SHORT, "contact.stiffness": 1e6})])
    out, err = capsys.readouterr()
    what = record["contact"]["missed"]
    assert code == MISSED == 6
    assert f"; missed: {what}; table in o/table.md" in out.splitlines()[0]
    assert err == f"rmfc: contact: missed: {what}\n"
    assert json.loads((tmp_path / "o" / "metrics.json").read_text())["runs"][0]["contact"]["missed"] == what


def test_a_sweep_records_a_missed_force_task_in_its_tables_runs_the_rest_and_exits_6(run, stiff_run, tmp_path,
                                                                                    capsys, monkeypatch):
    (tmp_path / "s.yaml").write_text(
        "name: s\nbase: contact\nvariants:\n  - {name: stiff, contact.stiffness: 1.0e6}\n  - {name: soft}\n")
    by_stiffness = {1e6: stiff_run[0], 3e5: run[0]}  # the shipped table top is 3e5 N/m

    def simulate_fn(scenario):  # the runs of the same tasks, already made
        return _as(by_stiffness[scenario.contact.stiffness])(scenario)

    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(cmd_sweep, "execute", lambda sweep, out, *args: execute(sweep, out, simulate_fn=simulate_fn))
    code = cli.main(["sweep", "s.yaml", "--out", "o", *_set(SHORT)])
    out, err = capsys.readouterr()
    what = stiff_run[1]["contact"]["missed"]
    assert code == 6
    assert "(2 runs, 0 failed, 0 diverged, 1 missed)" in out
    assert [line.endswith(f", missed: {what}") for line in err.splitlines()] == [True, False]  # a line per run
    rows = [row.split(" | ") for row in (tmp_path / "o" / "contact.md").read_text().splitlines()[2:]]
    assert [(row[0], row[-1]) for row in rows] == [
        ("| stiff", f"missed: {what} |"), ("| soft", "tracked |")]


@pytest.mark.parametrize("load", [{}, {"payload.mass": 3.0, "controller.tare": "!Weigh {}"}])
def test_the_fused_tick_feeds_the_friction_forward_as_the_stage_diagram_does(load):
    """The shipped task (its friction feedforward on F_mw, at 20 N) to 0.3 s into the slide,
    in the stage Diagram and in the fused tick (``controller_tick: fused``), also with a
    weighed 3 kg load (the fused tick's F_mw then a cache, not a state): every logged signal
    and the plant's state agree to 1e-12 relative, sample by sample; at the end the arm
    pushes C along the slide (W's x) with the face's friction, 0.3 x 20 N = 6 N, and into
    the face with the 20 N."""
    from pydrake.systems.analysis import Simulator

    from rmfc import MakeRmfcDiagram
    from rmfc.contact_task import ContactPlan
    from rmfc.diagrams.signal_log import LoggedSignals

    scenario = load_scenario("contact").with_(**{**SHORT, "contact.force": 20.0, "contact.ramp_time": 0.2,
                                                 "contact.dwell_time": 0.1, **load})
    plan = ContactPlan(scenario.contact, set_point_pose(scenario, 0))
    duration = round(plan.phase_starts(plan.nominal_contact_time)["slide"] + 0.3, 2)

    def signals(s):
        diagram = MakeRmfcDiagram(s)
        simulator = Simulator(diagram)
        simulator.AdvanceTo(duration)
        context = simulator.get_context()
        return LoggedSignals(diagram, context)[1], diagram.GetSubsystemByName("state_log").FindLog(context).data()

    stages, stages_state = signals(scenario)
    fused, fused_state = signals(scenario.with_(controller_tick="fused"))
    assert fused.keys() == stages.keys()
    for name in stages:
        np.testing.assert_allclose(fused[name], stages[name], rtol=1e-12, atol=0, err_msg=name)
    np.testing.assert_allclose(fused_state, stages_state, rtol=1e-12, atol=0)
    R_WS = set_point_pose(scenario, 0).rotation().matrix()
    np.testing.assert_allclose(R_WS @ stages["F_S_desired"][3:, -1], [6.0, 0.0, -20.0], atol=0.1)
