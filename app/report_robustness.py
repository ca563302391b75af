"""The robustness report: table.md of ``rmfc robustness``, one row per fault and level."""

from __future__ import annotations

from typing import Dict, Sequence

from rmfc.app.report_parts import or_dash, succeeded


def robustness_table(records: Sequence[dict]) -> str:
    """Fault, level, and per controller: peak and final error, force ratio, diverged."""
    rows: Dict[tuple, Dict[str, dict]] = {}
    for r in succeeded(records):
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
                or_dash(r["force_tracking_rms_ratio"]), "yes" if r["diverged"] else "no",
            ]
        lines.append(f"| {fault} | {level} {unit} | " + " | ".join(cols) + " |")
    return "\n".join(lines) + "\n"
