"""Sweeps run in parallel, resumable: the runs of a sweep file (``rmfc.app.sweep_file``,
re-exported here) in this process, a process pool or Dask.

Each finished run is written at once to ``runs/<id>.json`` (metrics and overrides) and
``runs/<id>.npz`` (its logs), by atomic rename; a sweep started again skips the runs
that are done. A run that fails is recorded with its error, does not stop the sweep,
and is tried again next time.
"""

from __future__ import annotations

import dataclasses
import hashlib
import io
import json
import multiprocessing
import sys
import traceback
from concurrent.futures import ProcessPoolExecutor, as_completed
from concurrent.futures.process import BrokenProcessPool
from pathlib import Path
from typing import Callable, Dict, List, Optional

import numpy as np
from tqdm import tqdm

from rmfc.app.contact import contact_summary, missed
from rmfc.app.files import write_atomically
from rmfc.app.simulate import ContactLogs, RunResult, metrics, simulate
from rmfc.app.sweep_file import Sweep, expand, load_sweep, make_sweep  # noqa: F401 (the sweeps' public path)
from rmfc.scenario import Scenario, ScenarioError, scenario_record


def run_id(base: Scenario, overrides: Dict[str, object]) -> str:
    """A stable name for a run: the hash of the whole scenario it simulates.

    The base scenario is part of it, so another base never reuses these results.
    """
    text = json.dumps(scenario_record(base.with_(**overrides)), sort_keys=True)
    return hashlib.sha1(text.encode()).hexdigest()[:12]


def _contact_arrays(contact: Optional[ContactLogs]) -> dict:
    """A contact task's logs as ``contact_*`` arrays (none without one)."""
    if contact is None:
        return {}
    arrays = {f"contact_{f.name}": getattr(contact, f.name) for f in dataclasses.fields(contact) if f.name != "found"}
    if contact.found is not None:
        arrays["contact_found"] = np.concatenate([[contact.found[0]], contact.found[1]])
    return arrays


def _contact_logs(fields: dict) -> Optional[ContactLogs]:
    """The inverse of ``_contact_arrays``."""
    if "contact_phase" not in fields:
        return None
    found = fields.get("contact_found")
    return ContactLogs(fields["contact_f_W_contact"], fields["contact_force_command"], fields["contact_phase"],
                       None if found is None else (float(found[0]), found[1:]))


def _save_result(result: RunResult, path: Path) -> None:
    arrays = {
        k: v for k, v in dataclasses.asdict(result).items()
        if isinstance(v, np.ndarray)
    } | _contact_arrays(result.contact)
    scalars = {"motion_end": result.motion_end, "dropouts": result.dropouts, "wall_s": result.wall_s}
    buffer = io.BytesIO()
    np.savez_compressed(buffer, **arrays, **scalars, diverged=result.diverged or "")
    write_atomically(path, buffer.getvalue())


def load_result(base: Scenario, overrides: dict, path: Path) -> RunResult:
    """A saved run's logs, with its scenario rebuilt from the base and overrides."""
    with np.load(path) as data:
        fields = {k: data[k] for k in data.files}
    optional = ("F_S_desired", "F_S_observed", "F_S_applied")
    return RunResult(
        scenario=base.with_(**overrides),
        **{k: fields[k] for k in ("t", "p_error", "angle_error", "actuation", "applied_actuation")},
        **{k: fields.get(k) for k in optional},
        dropouts=int(fields["dropouts"]),
        motion_end=float(fields["motion_end"]),
        diverged=str(fields["diverged"]) or None,
        wall_s=float(fields["wall_s"]),
        contact=_contact_logs(fields),
    )


def run_one(base: Scenario, overrides: dict, runs_dir: str, simulate_fn: Callable = simulate) -> dict:
    """Simulates one run and writes its record and logs; a failure is recorded too.

    ``simulate_fn(scenario) -> RunResult`` (picklable) is ``simulate`` unless the caller
    also wants, say, a replay of some runs.
    """
    path = Path(runs_dir) / run_id(base, overrides)
    try:
        result = simulate_fn(base.with_(**overrides))
        _save_result(result, path.with_suffix(".npz"))
        record = {**metrics(result), "overrides": overrides}
    except Exception as e:  # one run's failure must not stop the sweep
        record = {"overrides": overrides, "error": f"{type(e).__name__}: {e}",
                  "traceback": traceback.format_exc()}
    write_atomically(path.with_suffix(".json"), (json.dumps(record, indent=1) + "\n").encode())
    return record


def _done(runs_dir: Path, base: Scenario, overrides: dict) -> Optional[dict]:
    path = runs_dir / f"{run_id(base, overrides)}.json"
    if not path.is_file():
        return None
    record = json.loads(path.read_text())
    return None if "error" in record else record


def _summary(record: dict) -> str:
    """A finished run in a few words: its name and peak error, or why it failed."""
    name = record.get("name") or record["overrides"]
    if "error" in record:
        return f"{name}: failed ({record['error'].splitlines()[0]})"
    contact = f", {contact_summary(record['contact'])}" if "contact" in record else ""
    outcome = ", diverged" if record["diverged"] else (f", missed: {missed(record)}" if missed(record) else "")
    return f"{name}: peak {record['peak_error_mm']['norm']:.3f} mm{contact}{outcome}"


def _local_pool(workers: int):
    return ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("spawn"))


class SweepBroken(RuntimeError):
    """A sweep that stopped because a worker process died; what finished is saved."""


#: The sweep's records, one JSON line per finished run: valid at every instant.
RESULTS = "results.jsonl"


def _write_results(out: Path, records: dict, ids: list) -> None:
    """results.jsonl: one line per finished run, in the sweep's order, atomically."""
    lines = [
        json.dumps({k: v for k, v in records[i].items() if k != "traceback"}) + "\n"
        for i in ids if records[i] is not None
    ]
    write_atomically(out / RESULTS, "".join(lines).encode())


def execute(
    sweep: Sweep, out: Path, workers: int = 1, scheduler: Optional[str] = None,
    simulate_fn: Callable = simulate,
) -> List[dict]:
    """Runs what is not done yet; returns every run's record in the sweep's order.

    ``results.jsonl`` is rewritten (atomically) as each run finishes. If a worker process
    dies, SweepBroken says how much is saved: the same call again finishes the rest.
    """
    runs_dir = out / "runs"
    runs_dir.mkdir(parents=True, exist_ok=True)
    ids = [run_id(sweep.base, o) for o in sweep.runs]
    records = {i: _done(runs_dir, sweep.base, o) for i, o in zip(ids, sweep.runs)}
    pending = [o for i, o in zip(ids, sweep.runs) if records[i] is None]
    if len(pending) < len(sweep.runs):
        print(f"rmfc: {len(sweep.runs) - len(pending)} of {len(sweep.runs)} runs already done, skipped")
    _write_results(out, records, ids)
    bar = tqdm(total=len(pending), unit="run", desc=sweep.name, dynamic_ncols=True, disable=None)
    finished = 0
    try:
        for record in _submit_all(sweep.base, pending, (str(runs_dir), simulate_fn), workers, scheduler):
            records[run_id(sweep.base, record["overrides"])] = record
            _write_results(out, records, ids)
            bar.set_postfix_str(record.get("controller", "failed"))
            bar.update()
            finished += 1
            if bar.disable:  # stderr is no terminal (a log, CI): a line per run instead
                print(f"rmfc: {sweep.name}: {finished}/{len(pending)} {_summary(record)}", file=sys.stderr, flush=True)
    except BrokenProcessPool as e:
        done = sum(r is not None for r in records.values())
        raise SweepBroken(
            f"sweep {sweep.name}: a worker process died ({e}); {done} of {len(ids)} runs are "
            "done and saved: run the same command again to finish the rest"
        ) from None
    finally:
        bar.close()
    return [records[i] for i in ids]


SCHEDULER_TIMEOUT = 10  # s to reach a Dask scheduler


def _client(address: str):
    """A Dask client of the scheduler at ``address``; ScenarioError when none answers."""
    from distributed import Client  # optional: pip install rmfc[dask]

    try:
        return Client(address, timeout=SCHEDULER_TIMEOUT)
    except (OSError, ValueError, TypeError) as e:
        raise ScenarioError(f"--scheduler {address}: no Dask scheduler answers there ({' '.join(str(e).split())})") from None


def check_scheduler(address: str) -> None:
    """Raises ScenarioError unless a Dask scheduler answers at ``address``."""
    _client(address).close()


def _submit_all(base, pending, args, workers, scheduler):
    """Yields records as runs finish: in this process, a process pool, or Dask.

    ``args`` are run_one's arguments after the overrides.
    """
    if scheduler:
        from distributed import as_completed as dask_completed

        with _client(scheduler) as client:
            futures = [client.submit(run_one, base, o, *args, pure=False) for o in pending]
            for future in dask_completed(futures):
                yield future.result()
    elif workers <= 1 or len(pending) <= 1:
        for overrides in pending:
            yield run_one(base, overrides, *args)
    else:
        with _local_pool(min(workers, len(pending))) as pool:
            futures = [pool.submit(run_one, base, o, *args) for o in pending]
            for future in as_completed(futures):
                yield future.result()


def result_path(out: Path, base: Scenario, overrides: dict) -> Path:
    """Where execute() saved the logs of a finished run."""
    return out / "runs" / f"{run_id(base, overrides)}.npz"


def resumed_files(sweep: Sweep) -> frozenset:
    """The files in a sweep's folder that running it there again reuses: each run's
    record and logs, by the run's id (a run of another base has another id), and
    results.jsonl, which ``execute`` rewrites from those first (removed, it would not be
    valid at every instant)."""
    return frozenset(
        result_path(Path(), sweep.base, o).with_suffix(suffix).as_posix()
        for o in sweep.runs for suffix in (".json", ".npz")
    ) | {RESULTS}
