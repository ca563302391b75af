"""What the report families share: headless matplotlib, a figure's PNG, and the labels of
loads and missing values."""

from __future__ import annotations

import io
from typing import Sequence

import matplotlib

matplotlib.use("Agg")  # headless: figures go to files
import matplotlib.pyplot as plt  # noqa: E402

AXES = "XYZ"


def png(fig) -> bytes:
    """The figure as PNG bytes; closes it."""
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=110)
    plt.close(fig)
    return buffer.getvalue()


def log_axes_png(fig, ax, xlabel: str, ylabel: str) -> bytes:
    """Labels, a log grid and a small two-column legend: the PNG of a many-line figure."""
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=7, ncol=2)
    fig.tight_layout()
    return png(fig)


def load_label(load_kg: float) -> str:
    return "no load" if load_kg == 0 else f"{load_kg:g} kg"


def load_slug(load_kg: float) -> str:
    return "noload" if load_kg == 0 else f"{load_kg:g}kg"


def or_dash(value) -> str:
    """A figure to 3 places, or - where there is none (a baseline's force ratio, a force
    that never settled, a run stopped before its slide)."""
    return "-" if value is None else f"{value:.3f}"


def succeeded(records: Sequence[dict]) -> list:
    """The records of the runs that did not fail."""
    return [r for r in records if "error" not in r]
