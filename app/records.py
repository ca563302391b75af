"""A command's records: the JSON files it leaves (metrics.json, control.json,
identification.json, provenance.json), each written atomically."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Sequence

from rmfc.app.files import write_atomically

METRICS_FILE = "metrics.json"


def write_json(path: Path, record: dict) -> None:
    """``record`` as indented JSON with a final newline."""
    write_atomically(path, (json.dumps(record, indent=2) + "\n").encode())


def write_metrics(out: Path, extra: dict, runs: Sequence[dict]) -> None:
    """metrics.json: what the command says of itself (``extra``) and each run's metrics."""
    write_json(out / METRICS_FILE, {**extra, "runs": list(runs)})
