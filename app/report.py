"""The runs' report: the error figures per load (the paper's figures 2-4 among them), the
grid's overview, the force loop's convergence, table.md and metrics.json of a set of runs."""

from __future__ import annotations

from pathlib import Path
from typing import Dict, List, Sequence

import numpy as np

from rmfc.app import report_parts
from rmfc.app.files import write_atomically
from rmfc.app.records import write_metrics
from rmfc.app.report_contact import contact_figure, contact_table
from rmfc.app.report_parts import AXES, load_label, load_slug, log_axes_png, or_dash, plt
from rmfc.app.simulate import RunResult, metrics

# The paper's figures 2-4 are the no-load X, Y, Z errors.
PAPER_FIGURE = {"X": "fig2", "Y": "fig3", "Z": "fig4"}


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
    load = load_label(results[0].scenario.payload.mass)
    ax.set_title(f"Control-point error along {AXES[axis]}, {load}")
    ax.grid(alpha=0.3)
    ax.legend()
    fig.tight_layout()
    return report_parts.png(fig)


def overview_figure(groups: Dict[float, List[RunResult]]) -> bytes:
    """Error norm vs time (log scale) for every load and N: the whole grid at a glance."""
    fig, ax = plt.subplots(figsize=(8, 4.2))
    for load, results in groups.items():
        for r in results:
            style = "--" if _N(r) == 1 else "-"
            norm = np.linalg.norm(r.p_error, axis=0) * 1e3
            ax.semilogy(
                r.t, np.maximum(norm, 1e-5), style, lw=1,
                label=f"{load_label(load)}, {_run_label(r)}",
            )
    ax.set_title("Control-point position error, all loads")
    return log_axes_png(fig, ax, "time (s)", "|position error| (mm)")


def force_figure(results: Sequence[RunResult]) -> bytes:
    """F_o against F_mw: time series of the force parts, and F_o vs F_mw per sample."""
    fig, axes = plt.subplots(len(results), 2, figsize=(10, 3.0 * len(results)), squeeze=False)
    for (left, right), r in zip(axes, results):
        label = f"{load_label(r.scenario.payload.mass)}, {_run_label(r)}"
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
    return report_parts.png(fig)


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
            f"| {load_label(m['load_kg'])} | {m['N'] or m['controller']} | {m['sensor']} | {p['x']:.3f} | "
            f"{p['y']:.3f} | {p['z']:.3f} | {p['norm']:.3f} | {m['rms_error_mm']:.3f} | "
            f"{m['final_error_mm']:.4f} | {m['peak_orientation_error_deg']:.3f} | "
            f"{or_dash(m['force_tracking_rms_ratio'])} |"
        )
    note = (
        "\nErrors of the control point against its desired trajectory, in mm "
        "(orientation in degrees), over the motion and the settle; *final* at the end "
        "of the settle. *force ratio* = RMS|F_mw - F_o| / RMS|F_mw| of the force parts "
        "over the motion.\n"
    )
    return head + "\n".join(rows) + "\n" + note


def _figures(groups: Dict[float, List[RunResult]], results: Sequence[RunResult]) -> Dict[str, bytes]:
    """File name -> PNG of each figure of the runs, grouped by load."""
    files: Dict[str, bytes] = {}
    for load, runs in groups.items():
        for axis, name in enumerate(AXES):
            figure = error_figure(runs, axis)
            files[f"error_{name.lower()}_{load_slug(load)}.png"] = figure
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
    return files


def write_report(results: Sequence[RunResult], out: Path, extra: dict) -> List[dict]:
    """Writes figures per load, the force figure, table.md and metrics.json into ``out``."""
    groups: Dict[float, List[RunResult]] = {}
    for r in sorted(results, key=lambda r: (r.scenario.payload.mass, _N(r))):
        groups.setdefault(r.scenario.payload.mass, []).append(r)
    files = _figures(groups, results)
    records = [metrics(r) for runs in groups.values() for r in runs]
    if any("contact" in record for record in records):
        files["contact.md"] = contact_table(records).encode()
    files["table.md"] = table_markdown(records).encode()
    for name, data in files.items():
        write_atomically(out / name, data)
    write_metrics(out, extra, records)
    return records
