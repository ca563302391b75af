"""The comparison report of a sweep of controllers against conditions, its runs named
``controller|condition``: comparison.md and comparison.png."""

from __future__ import annotations

from typing import Sequence

import numpy as np

from rmfc.app import report_parts
from rmfc.app.report_parts import plt


def _name(r: dict) -> str:
    return r.get("name", r["overrides"].get("name", ""))


def _comparison_cells(records: Sequence[dict]) -> tuple:
    """(columns, rows, {(row, column): record}) of runs named ``column|row``, in sweep order."""
    columns, rows, cells = [], [], {}
    for r in records:
        column, row = _name(r).split("|")
        columns += [column] if column not in columns else []
        rows += [row] if row not in rows else []
        cells[row, column] = r
    return columns, rows, cells


def is_comparison(records: Sequence[dict]) -> bool:
    """Whether every run is named ``column|row`` (one bar): a sweep of controllers against
    conditions, which ``comparison_table`` and ``comparison_figure`` lay out."""
    names = [_name(r) for r in records]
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
    return report_parts.png(fig)
