"""``benchmarks/results.md``: one section per benchmark script, replaced when it runs again."""

from __future__ import annotations

import datetime
import importlib.metadata
import platform
import shlex
import sys
from pathlib import Path

from rmfc.app.files import write_atomically

RESULTS = Path(__file__).resolve().parent / "results.md"
_TITLE = (
    "# Benchmark results\n\nWritten by the scripts in `benchmarks/`; each section is "
    "replaced when its script runs again. Figures, not timed tests.\n"
)


def _markers(name: str) -> tuple[str, str]:
    return f"<!-- begin {name} -->", f"<!-- end {name} -->"


def write_section(path: Path, name: str, body: str) -> None:
    """Puts ``body`` into section ``name`` of ``path`` (appended the first time), headed by
    the command line that made it, the date and the versions, atomically."""
    begin, end = _markers(name)
    stamp = (
        f"`python {shlex.join(sys.argv)}` on {datetime.date.today()}, drake "
        f"{importlib.metadata.version('drake')}, Python {platform.python_version()}, {platform.machine()}"
    )
    section = f"{begin}\n## {name}\n\n{stamp}\n\n{body.rstrip()}\n{end}"
    text = path.read_text() if path.exists() else _TITLE
    if begin in text:
        head, rest = text.split(begin, 1)
        text = head + section + rest.split(end, 1)[1]
    else:
        text = f"{text.rstrip()}\n\n{section}\n"
    write_atomically(path, text.encode())
