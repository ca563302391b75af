"""The exit codes a run's outcome gives a command, each with its line on stderr."""

from __future__ import annotations

import sys

from rmfc.app.contact import missed

#: The exit code of a run that diverged.
DIVERGED = 3
#: The exit code of a command whose force task missed (docs/contact.md, "The verdict").
MISSED = 6


def diverged(results) -> int:
    """Exit code 3, with one line per diverged run, when any run diverged."""
    reasons = [f"rmfc: {r.scenario.name}: {r.diverged}" for r in results if r.diverged]
    for line in reasons:
        print(line, file=sys.stderr)
    return DIVERGED if reasons else 0


def missed_task(records) -> int:
    """Exit code 6 when a run's force task missed, with one line per run that missed."""
    lines = [f"rmfc: {r['name']}: missed: {missed(r)}" for r in records if missed(r)]
    for line in lines:
        print(line, file=sys.stderr)
    return MISSED if lines else 0
