"""``rmfc sweep`` and ``rmfc robustness``: run a sweep, then report and record it."""

from __future__ import annotations

from pathlib import Path

from rmfc.app.arguments import default_out, swept, workers
from rmfc.app.contact import missed
from rmfc.app.exit_codes import DIVERGED, MISSED
from rmfc.app.files import claimed_folder, write_atomically
from rmfc.app.provenance import write_sweep_provenance
from rmfc.app.report_robustness import robustness_table
from rmfc.app.report_sweep import sweep_table, write_sweep_report
from rmfc.app.sweep import check_scheduler, execute, load_result, result_path, resumed_files
from rmfc.app.sweep_file import load_sweep


def _execute(sweep, filename, out: Path, args, table=None) -> int:
    """Runs the sweep of file ``filename``, writes results.jsonl, table.md, plots and what
    reproduces each run; 3 if a run diverged, else 1 if one failed, else 6 if a force task
    missed."""
    scheduler = getattr(args, "scheduler", None)
    if scheduler:
        check_scheduler(scheduler)  # before anything is written
    with claimed_folder(out, f"rmfc sweep {sweep.name}", args.force, resumed_files(sweep)):
        records = execute(sweep, out, workers(args.workers), scheduler)
    contact = [load_result(sweep.base, o, result_path(out, sweep.base, o))
               for o, record in zip(sweep.runs, records) if "contact" in record]  # the logs to plot side by side
    write_sweep_report(records, out, contact)
    write_atomically(out / "table.md", (table or sweep_table)(records).encode())
    write_sweep_provenance(out, args.argv, sweep, filename)
    failed = [r for r in records if "error" in r]
    diverged = [r for r in records if r.get("diverged")]
    misses = [r for r in records if missed(r) and not r.get("diverged")]
    print(f"rmfc: wrote {out}/ ({len(records)} runs, {len(failed)} failed, {len(diverged)} diverged, "
          f"{len(misses)} missed)")
    return DIVERGED if diverged else (1 if failed else (MISSED if misses else 0))


def sweep(args) -> int:
    planned = swept(args.sweep, args, base=args.base)
    return _execute(planned, args.sweep, args.out or default_out("sweep", args.sweep, planned.name), args)


def robustness(args) -> int:
    faults = load_sweep("robustness")  # scenarios/sweeps/robustness.yaml
    code = _execute(faults, "robustness", args.out, args, table=robustness_table)
    return 0 if code == DIVERGED else code  # a fault that makes a run diverge is a finding here
