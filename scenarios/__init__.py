"""The scenarios and sweeps shipped with rmfc, found by name: ``rmfc run paper``,
``rmfc sweep baselines``."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

#: Folder of the shipped scenarios (``*.yaml``); the sweeps are in ``sweeps/``.
SCENARIOS_DIR = Path(__file__).resolve().parent
SWEEPS_DIR = SCENARIOS_DIR / "sweeps"


def _folder(sweep: bool) -> Path:
    return SWEEPS_DIR if sweep else SCENARIOS_DIR


def shipped(name: str, sweep: bool = False) -> Optional[Path]:
    """The shipped scenario (or sweep) ``name``, e.g. ``paper`` or ``paper.yaml``, or None."""
    if "/" in name:
        return None
    path = _folder(sweep) / (name if name.endswith(".yaml") else f"{name}.yaml")
    return path if path.is_file() else None


def shipped_names(sweep: bool = False) -> list:
    return sorted(path.stem for path in _folder(sweep).glob("*.yaml"))
