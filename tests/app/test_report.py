"""Results are written atomically: the old file or the new one, never half of one. Each
figure plots the data it is named for: its lines' data are the runs' arrays."""

import dataclasses
import os

import numpy as np
import pytest

from contact_reference import SHORT
from helpers import planned_contact_run, synthetic_run
from rmfc.app import report, report_parts, report_sweep
from rmfc.app.files import write_atomically
from rmfc.app.report import table_markdown
from rmfc.app.simulate import metrics
from rmfc.contact_task import face_normal
from rmfc.scenario import Scenario, load_scenario, set_point_pose


def test_write_replaces_the_file_and_leaves_no_temporary(tmp_path):
    target = tmp_path / "sub" / "metrics.json"
    write_atomically(target, b"old")
    write_atomically(target, b"new")
    assert target.read_bytes() == b"new"
    assert sorted(os.listdir(target.parent)) == ["metrics.json"]
    assert oct(target.stat().st_mode & 0o777) != oct(0o600)


def test_a_failed_write_keeps_the_old_file(tmp_path):
    target = tmp_path / "table.md"
    write_atomically(target, b"old")
    with pytest.raises(TypeError):
        write_atomically(target, "not bytes")
    assert target.read_bytes() == b"old"
    assert os.listdir(tmp_path) == ["table.md"]


def test_table_has_one_row_per_run_with_the_rounded_numbers():
    record = {
        "load_kg": 8.0, "N": 2, "sensor": "physical",
        "peak_error_mm": {"x": 0.2494, "y": 0.4261, "z": 0.9271, "norm": 1.0466},
        "rms_error_mm": 0.378, "final_error_mm": 0.02161, "peak_orientation_error_deg": 0.571,
        "force_tracking_rms_ratio": 0.0414,
    }
    rows = [line for line in table_markdown([record]).splitlines() if line.startswith("| 8 kg")]
    assert rows == ["| 8 kg | 2 | physical | 0.249 | 0.426 | 0.927 | 1.047 | 0.378 | 0.0216 | 0.571 | 0.041 |"]


@pytest.fixture
def drawn(monkeypatch):
    """PNG bytes -> the matplotlib Figure they were rendered from, for each figure the
    report renders while the test runs: what a written file plots."""
    figures = {}
    render = report_parts.png

    def keep(fig):
        figures[data := render(fig)] = fig
        return data

    monkeypatch.setattr(report_parts, "png", keep)
    return figures


def _lines(ax) -> dict:
    return {line.get_label(): line for line in ax.get_lines()}


def _assert_plots(line, x, y):
    np.testing.assert_allclose(line.get_xdata(), x, rtol=1e-12)
    np.testing.assert_allclose(line.get_ydata(), y, rtol=1e-12)


def _grid(rng):
    """Free-space runs of no load and 8 kg, with N = 1 and 2, whose logs are each their own draws."""
    t = np.arange(0.0, 0.3, 1e-3)
    return {(m, N): synthetic_run(Scenario().with_(**{"name": f"m{m}N{N}", "payload.mass": m, "controller.N": N}), t, rng)
            for m in (0.0, 8.0) for N in (1, 2)}


def test_each_figure_of_a_report_plots_the_logs_of_the_runs_it_is_named_for(drawn, rng, tmp_path):
    runs = _grid(rng)
    report.write_report(list(runs.values()), tmp_path, {})
    figure = {p.name: drawn[p.read_bytes()] for p in tmp_path.glob("*.png")}
    errors = {f"error_{name}_{slug}.png" for name in "xyz" for slug in ("noload", "8kg")}
    papers = {f"fig{axis + 2}_error_{name}_noload.png" for axis, name in enumerate("xyz")}
    assert set(figure) == errors | papers | {"error_norm_all.png", "force_convergence.png"}  # each checked below
    for m, slug in ((0.0, "noload"), (8.0, "8kg")):
        for axis, name in enumerate("xyz"):
            (ax,) = figure[f"error_{name}_{slug}.png"].axes
            lines = _lines(ax)
            for N in (1, 2):
                _assert_plots(lines[f"N = {N}"], runs[m, N].t, runs[m, N].p_error[axis] * 1e3)
            np.testing.assert_allclose(lines["end of motion"].get_xdata(), [runs[m, 1].motion_end] * 2, rtol=1e-12)
    for axis, name in enumerate("xyz"):  # the paper's figures 2-4: the no-load errors
        assert figure[f"fig{axis + 2}_error_{name}_noload.png"] is figure[f"error_{name}_noload.png"]
    (ax,) = figure["error_norm_all.png"].axes
    lines = _lines(ax)
    for (m, N), r in runs.items():
        norm_mm = np.sqrt(np.sum(r.p_error**2, axis=0)) * 1e3
        _assert_plots(lines[f"{'no load' if m == 0 else '8 kg'}, N = {N}"], r.t, np.maximum(norm_mm, 1e-5))
    # The force loop's convergence: the lightest and the heaviest load at the largest N.
    axes = np.reshape(figure["force_convergence.png"].axes, (2, 2))
    for (left, right), r in zip(axes, (runs[0.0, 2], runs[8.0, 2])):
        lines = _lines(left)
        for i, name in enumerate("XYZ"):
            _assert_plots(lines[f"F_mw {name}"], r.t, r.F_S_desired[3 + i])
            _assert_plots(lines[f"F_o {name}"], r.t, r.F_S_observed[3 + i])
            _assert_plots(right.get_lines()[i], r.F_S_desired[3 + i], r.F_S_observed[3 + i])


def test_a_sweeps_figures_plot_each_runs_peak_and_final_error_against_load_and_n(drawn, rng, tmp_path):
    runs = _grid(rng)
    records = [{**metrics(r), "overrides": {"name": r.scenario.name}} for r in runs.values()]
    report_sweep.write_sweep_report(records, tmp_path)
    norm_mm = {key: np.linalg.norm(r.p_error, axis=0) * 1e3 for key, r in runs.items()}
    peak, final = ({key: f(x) for key, x in norm_mm.items()} for f in (np.max, lambda x: x[-1]))
    by_load = drawn[(tmp_path / "error_vs_load.png").read_bytes()].axes
    for N in (1, 2):  # one line per controller and N, in both panels, sorted by that name
        peak_line, final_line = (ax.get_lines()[N - 1] for ax in by_load)
        assert peak_line.get_label() == f"rmfc, N = {N}"
        _assert_plots(peak_line, [0.0, 8.0], [peak[m, N] for m in (0.0, 8.0)])
        _assert_plots(final_line, [0.0, 8.0], [final[m, N] for m in (0.0, 8.0)])
    (by_N,) = drawn[(tmp_path / "error_vs_N.png").read_bytes()].axes
    lines = _lines(by_N)
    for m, label in ((0.0, "no load"), (8.0, "8 kg")):
        _assert_plots(lines[f"{label} peak"], [1, 2], [peak[m, N] for N in (1, 2)])
        _assert_plots(lines[f"{label} final"], [1, 2], [final[m, N] for N in (1, 2)])


def _contact_run(rng, name):
    """A contact task made from its plan, whose face pushes with the plan's force plus
    noise: its force, the force command and the sensor's view of it all differ."""
    planned = planned_contact_run(load_scenario("contact").with_(**{**SHORT, "name": name}), rng)
    c = planned.contact
    f_W_contact = c.f_W_contact + rng.normal(scale=0.5, size=c.f_W_contact.shape)
    return dataclasses.replace(planned, contact=dataclasses.replace(c, f_W_contact=f_W_contact))


def _tangential_mm(r):
    """|C's position error| across the true face's normal (mm)."""
    return np.linalg.norm(np.cross(face_normal(r.scenario.contact, true=True), r.p_error.T), axis=1) * 1e3


def test_a_contact_runs_figure_plots_its_forces_and_its_tangential_error(drawn, rng, tmp_path):
    r = _contact_run(rng, "wipe")
    report.write_report([r], tmp_path, {})
    top, bottom = drawn[(tmp_path / "contact_force_wipe.png").read_bytes()].axes
    c, n = r.contact, face_normal(r.scenario.contact, true=True)
    lines = _lines(top)
    _assert_plots(lines["commanded"], r.t, np.where(c.force_command[0] > 0, c.force_command[1], np.nan))
    _assert_plots(lines["face on the probe (simulated)"], r.t, n @ c.f_W_contact)
    R_WS = set_point_pose(r.scenario, 0).rotation().matrix()
    _assert_plots(lines["wrist sensor (F_o along n)"], r.t, -face_normal(r.scenario.contact) @ R_WS @ r.F_S_observed[3:])
    _assert_plots(bottom.get_lines()[0], r.t, _tangential_mm(r))


def test_a_sweeps_contact_figure_plots_each_run_against_the_time_since_its_contact(drawn, rng, tmp_path):
    results = [_contact_run(rng, "one"), _contact_run(rng, "two")]
    records = [{**metrics(r), "overrides": {"name": r.scenario.name}} for r in results]  # as a sweep records them
    report_sweep.write_sweep_report(records, tmp_path, results)
    axes = np.reshape(drawn[(tmp_path / "contact_comparison.png").read_bytes()].axes, (2, 2))
    for (left, right), r in zip(axes, results):
        c = r.contact
        tau = r.t - c.found[0]
        commanded, force = left.get_lines()[:2]
        _assert_plots(commanded, tau, np.where(c.force_command[0] > 0, c.force_command[1], np.nan))
        _assert_plots(force, tau, face_normal(r.scenario.contact, true=True) @ c.f_W_contact)
        _assert_plots(right.get_lines()[0], tau, np.maximum(_tangential_mm(r), 1e-3))
