"""The contact report: a contact run's force and phases, the contact runs side by side,
and contact.md, one row per run (docs/contact.md)."""

from __future__ import annotations

from typing import Sequence

import numpy as np

from rmfc.app import report_parts
from rmfc.app.contact import (
    contact_metrics,
    normal_force,
    plan_of,
    sensed_normal_force,
    tangential_error,
    touched_face,
    verdict,
)
from rmfc.app.report_parts import or_dash, plt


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
    return report_parts.png(fig)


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
        left.set_title(f"{r.scenario.name}: force RMS error {or_dash(m['force_rms_error_N'])} N, tangential peak "
                       f"{or_dash(m['tangential_peak_mm'])} mm{', diverged' if r.diverged else ''}", fontsize=8, loc="left")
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
    return report_parts.png(fig)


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
            f"| {label} | {r['controller']} | {or_dash(c['force_rms_error_N'])} | {c['impact_peak_N']:.2f} | "
            f"{or_dash(c['settle_time_s'])} | {c['contact_lost_ms']:.0f} | {or_dash(c['tangential_peak_mm'])} / "
            f"{or_dash(c['tangential_rms_mm'])} | {verdict(r)} |"
        )
    return head + "\n".join(rows) + "\n"
