"""Figures, table and metrics of a set of runs, written atomically."""

from __future__ import annotations

import io
import json
from pathlib import Path
from typing import Dict, List, Sequence

import matplotlib

matplotlib.use("Agg")  # headless: figures go to files
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from rmfc.app.files import write_atomically  # noqa: E402
from rmfc.app.contact import (  # noqa: E402
    contact_metrics,
    normal_force,
    plan_of,
    sensed_normal_force,
    tangential_error,
    touched_face,
    verdict,
)
from rmfc.app.simulate import RunResult, metrics  # noqa: E402

AXES = "XYZ"
# The paper's figures 2-4 are the no-load X, Y, Z errors.
PAPER_FIGURE = {"X": "fig2", "Y": "fig3", "Z": "fig4"}


def _figure_bytes(fig) -> bytes:
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=110)
    plt.close(fig)
    return buffer.getvalue()


def _log_axes_figure(fig, ax, xlabel: str, ylabel: str) -> bytes:
    """Labels, a log grid and a small two-column legend: the PNG of a many-line figure."""
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=7, ncol=2)
    fig.tight_layout()
    return _figure_bytes(fig)


def _load_label(load_kg: float) -> str:
    return "no load" if load_kg == 0 else f"{load_kg:g} kg"


def _load_slug(load_kg: float) -> str:
    return "noload" if load_kg == 0 else f"{load_kg:g}kg"


def _N(r: RunResult) -> int:
    """RMFC's N, or 0 for a baseline (which has none)."""
    return getattr(r.scenario.controller, "N", 0)


def _run_label(r: RunResult) -> str:
    return f"N = {_N(r)}" if _N(r) else r.scenario.controller.kind


def error_figure(results: Sequence[RunResult], axis: int) -> bytes:
    """Control-point position error along one axis of W vs time, one line per run."""
    fig, ax = plt.subplots(figsize=(7, 3.6))
    for r in results:
        ax.plot(r.t, r.p_error[axis] * 1e3, label=_run_label(r))
    ax.axvline(results[0].motion_end, color="0.6", ls=":", lw=1, label="end of motion")
    ax.set_xlabel("time (s)")
    ax.set_ylabel(f"{AXES[axis]} error (mm)")
    load = _load_label(results[0].scenario.payload.mass)
    ax.set_title(f"Control-point error along {AXES[axis]}, {load}")
    ax.grid(alpha=0.3)
    ax.legend()
    fig.tight_layout()
    return _figure_bytes(fig)


def overview_figure(groups: Dict[float, List[RunResult]]) -> bytes:
    """Error norm vs time (log scale) for every load and N: the whole grid at a glance."""
    fig, ax = plt.subplots(figsize=(8, 4.2))
    for load, results in groups.items():
        for r in results:
            style = "--" if _N(r) == 1 else "-"
            norm = np.linalg.norm(r.p_error, axis=0) * 1e3
            ax.semilogy(
                r.t, np.maximum(norm, 1e-5), style, lw=1,
                label=f"{_load_label(load)}, {_run_label(r)}",
            )
    ax.set_title("Control-point position error, all loads")
    return _log_axes_figure(fig, ax, "time (s)", "|position error| (mm)")


def force_figure(results: Sequence[RunResult]) -> bytes:
    """F_o against F_mw: time series of the force parts, and F_o vs F_mw per sample."""
    fig, axes = plt.subplots(len(results), 2, figsize=(10, 3.0 * len(results)), squeeze=False)
    for (left, right), r in zip(axes, results):
        label = f"{_load_label(r.scenario.payload.mass)}, {_run_label(r)}"
        for i, colour in zip(range(3, 6), ("C0", "C1", "C2")):
            left.plot(r.t, r.F_S_desired[i], color=colour, lw=1.2, label=f"F_mw {AXES[i - 3]}")
            left.plot(r.t, r.F_S_observed[i], color=colour, lw=0.6, ls="--", label=f"F_o {AXES[i - 3]}")
            right.plot(r.F_S_desired[i], r.F_S_observed[i], ".", ms=1, color=colour)
        lim = np.max(np.abs(r.F_S_desired[3:])) * 1.1 or 1.0
        right.plot([-lim, lim], [-lim, lim], "k-", lw=0.5, label="F_o = F_mw")
        right.set_xlim(-lim, lim)
        right.set_ylim(-lim, lim)
        left.set_title(f"desired F_mw and observed F_o at the sensor (in S), {label}", fontsize=9)
        left.set_xlabel("time (s)")
        left.set_ylabel("force (N)")
        left.legend(fontsize=6, ncol=3)
        right.set_title("F_o vs F_mw, every sample", fontsize=9)
        right.set_xlabel("F_mw (N)")
        right.set_ylabel("F_o (N)")
        right.legend(fontsize=7)
        for a in (left, right):
            a.grid(alpha=0.3)
    fig.tight_layout()
    return _figure_bytes(fig)


def _phase_lines(axes, starts: dict, named=None) -> None:
    """A line at each phase's start (name -> time) across ``axes``, named on ``named``."""
    for name, start in starts.items():
        for ax in axes:
            ax.axvline(start, color="0.7", lw=0.7)
        if named is not None:
            named.text(start, 1.0, f" {name}", rotation=90, va="top", ha="left", fontsize=7,
                       transform=named.get_xaxis_transform(), color="0.35")


def contact_figure(result) -> bytes:
    """Normal force against time (commanded, the face's, the force loop's view) with the
    phases, over the tangential error."""
    c, t = result.contact, result.t
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(8, 5.2), sharex=True, height_ratios=[2, 1])
    pressing = c.force_command[0] > 0
    top.plot(t, np.where(pressing, c.force_command[1], np.nan), "k--", lw=1.2, label="commanded")
    top.plot(t, sensed_normal_force(result), lw=0.8, color="tab:orange", alpha=0.8, label="wrist sensor (F_o along n)")
    top.plot(t, normal_force(result), lw=1.0, color="tab:blue", label="face on the probe (simulated)")
    bottom.plot(t, tangential_error(result) * 1e3, lw=1.0, color="tab:red")
    if c.found is not None:
        _phase_lines((top, bottom), plan_of(result).phase_starts(c.found[0]), named=top)
    top.set_ylabel("normal force (N)")
    top.legend(fontsize=8, loc="upper right")
    top.grid(alpha=0.3)
    bottom.set_ylabel("tangential error (mm)")
    bottom.set_xlabel("t (s)")
    bottom.grid(alpha=0.3)
    top.set_title(f"{result.scenario.name}: contact force and phases")
    fig.tight_layout()
    return _figure_bytes(fig)


def contact_comparison_figure(results) -> bytes:
    """The contact runs that found the face (``touched``) side by side, one row each,
    against the time since each found it: the face's normal force with the commanded one
    (left; the row's title gives its metrics) and the tangential error (right, log), on
    shared axes, with the phases' starts (named on the first row)."""
    touched = [r for r in results if touched_face(r)]
    fig, axes = plt.subplots(len(touched), 2, figsize=(11, 1.7 * len(touched) + 0.8), sharex=True,
                             sharey="col", squeeze=False, width_ratios=[3, 2])
    for (left, right), r in zip(axes, touched):
        c, tau, force = r.contact, r.t - r.contact.found[0], normal_force(r)
        left.plot(tau, np.where(c.force_command[0] > 0, c.force_command[1], np.nan), "k--", lw=1.0)
        left.plot(tau, force, lw=0.9, color="tab:blue")
        right.semilogy(tau, np.maximum(tangential_error(r) * 1e3, 1e-3), lw=0.9, color="tab:red")
        m = contact_metrics(r)
        left.set_title(f"{r.scenario.name}: force RMS error {_or_dash(m['force_rms_error_N'])} N, tangential peak "
                       f"{_or_dash(m['tangential_peak_mm'])} mm{', diverged' if r.diverged else ''}", fontsize=8, loc="left")
        t_c = c.found[0]
        starts = {name: start - t_c for name, start in plan_of(r).phase_starts(t_c).items()}
        _phase_lines((left, right), starts, named=left if r is touched[0] else None)
        for ax in (left, right):
            ax.grid(alpha=0.3)
    force = touched[0].scenario.contact.force
    axes[0, 0].set_ylim(-0.1 * force, 2.5 * force)  # a stiff push's tens of newtons run off the top
    axes[-1, 0].set_xlabel("t since contact (s); grey: the phases' starts")
    axes[-1, 1].set_xlabel("t since contact (s)")
    axes[len(touched) // 2, 0].set_ylabel("face's normal force (N); dashed: commanded")
    axes[len(touched) // 2, 1].set_ylabel("tangential error (mm)")
    fig.tight_layout()
    return _figure_bytes(fig)


def _or_dash(value) -> str:
    """A figure to 3 places, or - where there is none (a baseline's force ratio, a force
    that never settled, a run stopped before its slide)."""
    return "-" if value is None else f"{value:.3f}"


def table_markdown(records: Sequence[dict]) -> str:
    head = (
        "| load | N | sensor | peak X | peak Y | peak Z | peak norm | RMS | final "
        "| peak orient. | force ratio |\n"
        "|---|---|---|---|---|---|---|---|---|---|---|\n"
    )
    rows = []
    for m in records:
        p = m["peak_error_mm"]
        rows.append(
            f"| {_load_label(m['load_kg'])} | {m['N'] or m['controller']} | {m['sensor']} | {p['x']:.3f} | "
            f"{p['y']:.3f} | {p['z']:.3f} | {p['norm']:.3f} | {m['rms_error_mm']:.3f} | "
            f"{m['final_error_mm']:.4f} | {m['peak_orientation_error_deg']:.3f} | "
            f"{_or_dash(m['force_tracking_rms_ratio'])} |"
        )
    note = (
        "\nErrors of the control point against its desired trajectory, in mm "
        "(orientation in degrees), over the motion and the settle; *final* at the end "
        "of the settle. *force ratio* = RMS|F_mw - F_o| / RMS|F_mw| of the force parts "
        "over the motion.\n"
    )
    return head + "\n".join(rows) + "\n" + note


def write_report(results: Sequence[RunResult], out: Path, extra: dict) -> List[dict]:
    """Writes figures per load, the force figure, table.md and metrics.json into ``out``."""
    groups: Dict[float, List[RunResult]] = {}
    for r in sorted(results, key=lambda r: (r.scenario.payload.mass, _N(r))):
        groups.setdefault(r.scenario.payload.mass, []).append(r)
    files: Dict[str, bytes] = {}
    for load, runs in groups.items():
        for axis, name in enumerate(AXES):
            figure = error_figure(runs, axis)
            files[f"error_{name.lower()}_{_load_slug(load)}.png"] = figure
            if load == 0 and all(r.contact is None for r in runs):  # the paper's figures: free space
                files[f"{PAPER_FIGURE[name]}_error_{name.lower()}_noload.png"] = figure
    files["error_norm_all.png"] = overview_figure(groups)
    # The loop's convergence, for the lightest and heaviest load at the largest N (a
    # baseline has no force loop: no figure).
    ends = [groups[min(groups)][-1]] + ([groups[max(groups)][-1]] if len(groups) > 1 else [])
    ends = [r for r in ends if r.F_S_desired is not None]
    if ends:
        files["force_convergence.png"] = force_figure(ends)
    for r in results:  # a contact task's force and phases
        if r.contact is not None:
            files[f"contact_force_{r.scenario.name}.png"] = contact_figure(r)
    records = [metrics(r) for runs in groups.values() for r in runs]
    if any("contact" in record for record in records):
        files["contact.md"] = contact_table(records).encode()
    files["table.md"] = table_markdown(records).encode()
    files["metrics.json"] = (json.dumps({**extra, "runs": records}, indent=2) + "\n").encode()
    for name, data in files.items():
        write_atomically(out / name, data)
    return records


def _ok(records):
    return [r for r in records if "error" not in r]


def sweep_table(records: Sequence[dict]) -> str:
    """One row per run: what was overridden, and what it achieved."""
    head = (
        "| run | controller | model knowledge | load | N | peak (mm) | RMS (mm) | final (mm) "
        "| force ratio | diverged |\n|---|---|---|---|---|---|---|---|---|---|\n"
    )
    rows = []
    for r in records:
        label = ", ".join(f"{k}={v}" for k, v in r["overrides"].items() if k != "name")
        if "error" in r:
            rows.append(f"| {label} | failed: {r['error'].splitlines()[0]} |||||||||")
            continue
        rows.append(
            f"| {label} | {r['controller']} | {r.get('model_knowledge', '')} | "
            f"{_load_label(r['load_kg'])} | {r['N'] if r['controller'].startswith('rmfc') else '-'} | "
            f"{r['peak_error_mm']['norm']:.3f} | "
            f"{r['rms_error_mm']:.3f} | {r['final_error_mm']:.4f} | "
            f"{_or_dash(r['force_tracking_rms_ratio'])} | {'yes' if r['diverged'] else 'no'} |"
        )
    return head + "\n".join(rows) + "\n"


def contact_table(records: Sequence[dict]) -> str:
    """One row per contact run: the contact section's metrics (docs/contact.md)."""
    head = ("| run | controller | force RMS error (N) | impact peak (N) | settle (s) | contact lost (ms) "
            "| tangential peak / RMS (mm) | verdict |\n|---|---|---|---|---|---|---|---|\n")
    rows = []
    for r in records:
        label = r.get("overrides", {}).get("name") or r["name"]
        c = r.get("contact")
        if c is None or not c.get("touched"):
            why = r.get("error", "").splitlines()[0] if "error" in r else "never touched the face"
            rows.append(f"| {label} | {why} |||||||")
            continue
        rows.append(
            f"| {label} | {r['controller']} | {_or_dash(c['force_rms_error_N'])} | {c['impact_peak_N']:.2f} | "
            f"{_or_dash(c['settle_time_s'])} | {c['contact_lost_ms']:.0f} | {_or_dash(c['tangential_peak_mm'])} / "
            f"{_or_dash(c['tangential_rms_mm'])} | {verdict(r)} |"
        )
    return head + "\n".join(rows) + "\n"


def error_vs_load_figure(records: Sequence[dict]) -> bytes:
    """Peak and final error against load, one line per controller (and N for RMFC)."""
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.8))
    lines: Dict[str, List[dict]] = {}
    for r in _ok(records):
        key = r["controller"] + (f", N = {r['N']}" if r["controller"].startswith("rmfc") else "")
        lines.setdefault(key, []).append(r)
    for key, runs in sorted(lines.items()):
        runs = sorted(runs, key=lambda r: r["load_kg"])
        loads = [r["load_kg"] for r in runs]
        axes[0].semilogy(loads, [r["peak_error_mm"]["norm"] for r in runs], "o-", label=key)
        axes[1].semilogy(loads, [max(r["final_error_mm"], 1e-5) for r in runs], "o-", label=key)
    for ax, what in zip(axes, ("peak", "final")):
        ax.set_xlabel("payload mass (kg)")
        ax.set_ylabel(f"{what} control-point error (mm)")
        ax.grid(alpha=0.3, which="both")
    axes[0].legend(fontsize=7)
    fig.tight_layout()
    return _figure_bytes(fig)


def error_vs_N_figure(records: Sequence[dict]) -> bytes:
    """RMFC's peak and final error against N, one line per load."""
    fig, ax = plt.subplots(figsize=(6, 3.8))
    loads: Dict[float, List[dict]] = {}
    for r in _ok(records):
        if r["controller"].startswith("rmfc"):  # the paper's RMFC or a variant of it
            loads.setdefault(r["load_kg"], []).append(r)
    for load, runs in sorted(loads.items()):
        runs = sorted(runs, key=lambda r: r["N"])
        Ns = [r["N"] for r in runs]
        line, = ax.semilogy(Ns, [r["peak_error_mm"]["norm"] for r in runs], "o-", label=f"{_load_label(load)} peak")
        ax.semilogy(Ns, [max(r["final_error_mm"], 1e-5) for r in runs], "s--", color=line.get_color(), label=f"{_load_label(load)} final")
    return _log_axes_figure(fig, ax, "N (compare-add steps per servo period)", "control-point error (mm)")


def _comparison_cells(records: Sequence[dict]) -> tuple:
    """(columns, rows, {(row, column): record}) of runs named ``column|row``, in sweep order."""
    columns, rows, cells = [], [], {}
    for r in records:
        column, row = r.get("name", r["overrides"].get("name", "")).split("|")
        columns += [column] if column not in columns else []
        rows += [row] if row not in rows else []
        cells[row, column] = r
    return columns, rows, cells


def is_comparison(records: Sequence[dict]) -> bool:
    """Whether every run is named ``column|row`` (one bar): a sweep of controllers against
    conditions, which ``comparison_table`` and ``comparison_figure`` lay out."""
    names = [r.get("name", r["overrides"].get("name", "")) for r in records]
    return bool(names) and all(isinstance(n, str) and n.count("|") == 1 for n in names)


def _cell(r) -> str:
    if r is None:
        return "-"
    if "error" in r:
        return "failed"
    text = f"{r['peak_error_mm']['norm']:.3g} / {r['final_error_mm']:.3g}"
    return f"diverged ({text})" if r["diverged"] else text


def comparison_table(records: Sequence[dict]) -> str:
    """Peak / final control-point error (mm), one row per condition, one column per
    controller, from runs named ``controller|condition``."""
    columns, rows, cells = _comparison_cells(records)
    lines = ["| condition | " + " | ".join(columns) + " |", "|" + "---|" * (1 + len(columns))]
    lines += [f"| {row} | " + " | ".join(_cell(cells.get((row, c))) for c in columns) + " |" for row in rows]
    return "\n".join(lines) + "\n\nPeak / final control-point position error in mm; *final* at the end of the settle.\n"


def comparison_figure(records: Sequence[dict]) -> bytes:
    """Final error (log scale) per condition, one bar per controller; a diverged run is
    drawn hatched at its last error."""
    columns, rows, cells = _comparison_cells(records)
    fig, ax = plt.subplots(figsize=(max(7.0, 0.9 * len(rows) + 2), 4.2))
    width = 0.8 / len(columns)
    for k, column in enumerate(columns):
        runs = [cells.get((row, column)) for row in rows]
        x = np.arange(len(rows)) + (k - (len(columns) - 1) / 2) * width
        final = [max(r["final_error_mm"], 1e-4) if r and "error" not in r else np.nan for r in runs]
        bars = ax.bar(x, final, width, label=column, color=f"C{k}")
        for bar, r in zip(bars, runs):
            if r and r.get("diverged"):
                bar.set_hatch("//")
                bar.set_edgecolor("k")
    ax.set_yscale("log")
    ax.axhline(1.0, color="0.3", ls=":", lw=1)
    ax.set_xticks(np.arange(len(rows)), rows, rotation=30, ha="right", fontsize=7)
    ax.set_title("Final control-point error (hatched: diverged)", fontsize=9)
    ax.set_ylabel("final error (mm)")
    ax.grid(alpha=0.3, which="both", axis="y")
    ax.legend(fontsize=7, ncol=2)
    fig.tight_layout()
    return _figure_bytes(fig)


def write_sweep_report(records: Sequence[dict], out: Path, results: Sequence = ()) -> None:
    """The sweep plots, each written atomically (``execute`` keeps results.jsonl).

    The caller writes table.md: the sweep table, the paper's or the robustness table.
    A sweep whose runs are all named ``column|row`` also gets comparison.md and
    comparison.png (``comparison_table``, ``comparison_figure``); one of contact tasks,
    contact.md (``contact_table``) and, from the runs' logs ``results``,
    contact_comparison.png (``contact_comparison_figure``).
    """
    write_atomically(out / "error_vs_load.png", error_vs_load_figure(records))
    write_atomically(out / "error_vs_N.png", error_vs_N_figure(records))
    if is_comparison(records):
        write_atomically(out / "comparison.md", comparison_table(records).encode())
        write_atomically(out / "comparison.png", comparison_figure(records))
    if any("contact" in r for r in records):
        write_atomically(out / "contact.md", contact_table(records).encode())
    if any(touched_face(r) for r in results):
        write_atomically(out / "contact_comparison.png", contact_comparison_figure(results))


def robustness_table(records: Sequence[dict]) -> str:
    """Fault, level, and per controller: peak and final error, force ratio, diverged."""
    rows: Dict[tuple, Dict[str, dict]] = {}
    for r in _ok(records):
        fault, level, unit = r["name"].split("|")
        rows.setdefault((fault, level, unit), {})[r["controller"]] = r
    controllers = sorted({c for cells in rows.values() for c in cells}, key=lambda c: c != "rmfc")
    head = "| fault | level | " + " | ".join(
        f"{c} peak (mm) | {c} final (mm) | {c} force ratio | {c} diverged" for c in controllers
    )
    lines = [head + " |", "|" + "---|" * (2 + 4 * len(controllers))]
    for (fault, level, unit), cells in rows.items():
        cols = []
        for c in controllers:
            r = cells.get(c)
            if r is None:
                cols += ["-"] * 4
                continue
            cols += [
                f"{r['peak_error_mm']['norm']:.3f}", f"{r['final_error_mm']:.4f}",
                _or_dash(r["force_tracking_rms_ratio"]), "yes" if r["diverged"] else "no",
            ]
        lines.append(f"| {fault} | {level} {unit} | " + " | ".join(cols) + " |")
    return "\n".join(lines) + "\n"


def identification_report(static, moving, truth, bias) -> tuple:
    """(record for identification.json, markdown) of payload estimates against the truth.

    ``truth`` is the simulated load (rmfc.load.LoadModel) beyond the sensor, ``bias``
    the sensor's true bias (6).
    """
    rows = [("mass (kg)", static.mass, static.mass_se, truth.mass)]
    rows += [(f"com {a} (m)", static.com[i], static.com_se[i], truth.X_SM.translation()[i]) for i, a in enumerate("xyz")]
    rows += [(f"bias {n}", static.bias[i], static.bias_se[i], bias[i]) for i, n in enumerate(("nx", "ny", "nz", "fx", "fy", "fz"))]
    record = {
        "static": {name: {"estimate": est, "standard_error": se, "truth": true} for name, est, se, true in rows},
        "static_condition_number": static.condition_number,
    }
    lines = ["| parameter | estimate | standard error | truth |", "|---|---|---|---|"]
    lines += [f"| {n} | {e:.6g} | {se:.2g} | {t:.6g} |" for n, e, se, t in rows]
    lines.append(f"\nStatic regressor condition number: {static.condition_number:.3g}\n")
    if moving is not None:
        true_I = truth.X_SM.rotation().matrix() @ np.diag(truth.I_M) @ truth.X_SM.rotation().matrix().T
        record["dynamic"] = {
            "mass": moving.mass, "com": list(moving.com), "inertia_about_com": moving.inertia_com.tolist(),
            "inertia_about_com_truth": true_I.tolist(), "condition_number": moving.condition_number,
        }
        lines.append(
            f"With motion: mass {moving.mass:.6g} kg, inertia about the centre of mass (kg m^2, in S)\n"
            f"estimated {np.round(moving.inertia_com, 6).tolist()}\ntrue      {np.round(true_I, 6).tolist()}\n"
            f"condition number {moving.condition_number:.3g}\n"
        )
    return record, "\n".join(lines) + "\n"
