"""The sweep report: table.md of a sweep, one row per run, and its plots (error against
load and N; the comparison and contact reports where its runs call for them)."""

from __future__ import annotations

from pathlib import Path
from typing import Dict, List, Sequence

from rmfc.app import report_parts
from rmfc.app.contact import touched_face
from rmfc.app.files import write_atomically
from rmfc.app.report_comparison import comparison_figure, comparison_table, is_comparison
from rmfc.app.report_contact import contact_comparison_figure, contact_table
from rmfc.app.report_parts import load_label, log_axes_png, or_dash, plt, succeeded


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
            f"{load_label(r['load_kg'])} | {r['N'] if r['controller'].startswith('rmfc') else '-'} | "
            f"{r['peak_error_mm']['norm']:.3f} | "
            f"{r['rms_error_mm']:.3f} | {r['final_error_mm']:.4f} | "
            f"{or_dash(r['force_tracking_rms_ratio'])} | {'yes' if r['diverged'] else 'no'} |"
        )
    return head + "\n".join(rows) + "\n"


def error_vs_load_figure(records: Sequence[dict]) -> bytes:
    """Peak and final error against load, one line per controller (and N for RMFC)."""
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.8))
    lines: Dict[str, List[dict]] = {}
    for r in succeeded(records):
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
    return report_parts.png(fig)


def error_vs_N_figure(records: Sequence[dict]) -> bytes:
    """RMFC's peak and final error against N, one line per load."""
    fig, ax = plt.subplots(figsize=(6, 3.8))
    loads: Dict[float, List[dict]] = {}
    for r in succeeded(records):
        if r["controller"].startswith("rmfc"):  # the paper's RMFC or a variant of it
            loads.setdefault(r["load_kg"], []).append(r)
    for load, runs in sorted(loads.items()):
        runs = sorted(runs, key=lambda r: r["N"])
        Ns = [r["N"] for r in runs]
        line, = ax.semilogy(Ns, [r["peak_error_mm"]["norm"] for r in runs], "o-", label=f"{load_label(load)} peak")
        ax.semilogy(Ns, [max(r["final_error_mm"], 1e-5) for r in runs], "s--", color=line.get_color(), label=f"{load_label(load)} final")
    return log_axes_png(fig, ax, "N (compare-add steps per servo period)", "control-point error (mm)")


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
