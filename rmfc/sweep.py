"""Sweeps: the cross product of scenario overrides, run in parallel, resumable.

A sweep file (YAML) names a base scenario and the overrides to combine::

    name: loads_vs_controllers
    base: paper.yaml          # optional, relative to this file; default: built-in paper
    grid:                     # cross product of these lists of values
      payload.mass: [0.0, 1.0, 3.0, 8.0]
    variants:                 # optional: each is crossed with the grid
      - {controller.kind: rmfc, controller.N: 2}
      - {controller.kind: osc}

Each finished run is written at once to ``runs/<id>.json`` (metrics and overrides) and
``runs/<id>.npz`` (its logs), by atomic rename; a sweep started again skips the runs
that are done. A run that fails is recorded with its error, does not stop the sweep,
and is tried again next time.
"""

from __future__ import annotations

import dataclasses
import hashlib
import io
import itertools
import json
import multiprocessing
import traceback
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path
from typing import Callable, Dict, List, Optional

import numpy as np
import yaml
from tqdm import tqdm

from rmfc.report import write_atomically
from rmfc.scenario import Scenario, ScenarioError, load_scenario, validate
from rmfc.simulate import RunResult, metrics, simulate

SWEEP_KEYS = ("name", "base", "grid", "variants")


@dataclasses.dataclass
class Sweep:
    name: str
    base: Scenario
    runs: List[Dict[str, object]]  # one override dict per run, in order


def run_id(base: Scenario, overrides: Dict[str, object]) -> str:
    """A stable name for a run: the hash of the whole scenario it simulates.

    The base scenario is part of it, so another base never reuses these results.
    """
    text = json.dumps(dataclasses.asdict(base.with_(**overrides)), sort_keys=True)
    return hashlib.sha1(text.encode()).hexdigest()[:12]


def expand(grid: Dict[str, list], variants: Optional[List[dict]] = None) -> List[dict]:
    """The cross product of ``grid``'s value lists, crossed with ``variants``."""
    keys = list(grid)
    points = [dict(zip(keys, values)) for values in itertools.product(*grid.values())]
    return [{**point, **variant} for variant in (variants or [{}]) for point in points]


def make_sweep(name: str, base: Scenario, runs: List[dict], where: str = "sweep") -> Sweep:
    """Checks every run's overrides before anything runs (nothing half-done)."""
    for overrides in runs:
        try:
            validate(base.with_(**overrides), where=f"{where}: run {overrides}")
        except ScenarioError as e:
            raise ScenarioError(str(e)) from None
    return Sweep(name, base, runs)


def load_sweep(filename, base=None) -> Sweep:
    """A sweep file; ``base`` (a scenario file) replaces the one the file names."""
    filename = Path(filename)
    if not filename.is_file():
        raise ScenarioError(f"{filename}: no such file")
    data = yaml.safe_load(filename.read_text()) or {}
    unknown = set(data) - set(SWEEP_KEYS)
    if unknown:
        raise ScenarioError(f"{filename}: {sorted(unknown)[0]}: unknown key (known: {', '.join(SWEEP_KEYS)})")
    grid = data.get("grid") or {}
    if not all(isinstance(v, list) and v for v in grid.values()):
        raise ScenarioError(f"{filename}: grid: each key needs a non-empty list of values")
    if base is None and data.get("base"):
        base = filename.parent / data["base"]
    base = load_scenario(base) if base else Scenario()
    runs = expand(grid, data.get("variants"))
    return make_sweep(data.get("name", filename.stem), base, runs, where=str(filename))


def _save_result(result: RunResult, path: Path) -> None:
    arrays = {
        k: v for k, v in dataclasses.asdict(result).items()
        if isinstance(v, np.ndarray)
    }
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


def _local_pool(workers: int):
    return ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("spawn"))


def execute(
    sweep: Sweep, out: Path, workers: int = 1, scheduler: Optional[str] = None,
    simulate_fn: Callable = simulate,
) -> List[dict]:
    """Runs what is not done yet; returns every run's record in the sweep's order."""
    runs_dir = out / "runs"
    runs_dir.mkdir(parents=True, exist_ok=True)
    ids = [run_id(sweep.base, o) for o in sweep.runs]
    records = {i: _done(runs_dir, sweep.base, o) for i, o in zip(ids, sweep.runs)}
    pending = [o for i, o in zip(ids, sweep.runs) if records[i] is None]
    if len(pending) < len(sweep.runs):
        print(f"rmfc: {len(sweep.runs) - len(pending)} of {len(sweep.runs)} runs already done, skipped")
    bar = tqdm(total=len(pending), unit="run", desc=sweep.name, dynamic_ncols=True, disable=None)
    for record in _submit_all(sweep.base, pending, (str(runs_dir), simulate_fn), workers, scheduler):
        records[run_id(sweep.base, record["overrides"])] = record
        bar.set_postfix_str(record.get("controller", "failed"))
        bar.update()
    bar.close()
    return [records[i] for i in ids]


def _submit_all(base, pending, args, workers, scheduler):
    """Yields records as runs finish: in this process, a process pool, or Dask.

    ``args`` are run_one's arguments after the overrides.
    """
    if scheduler:
        from distributed import Client, as_completed as dask_completed

        with Client(scheduler) as client:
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


def paper_runs(base: Scenario) -> List[dict]:
    """The paper's grid on ``base``: loads {none, 1, 3, 8 kg} x N {1, 2}, named."""
    return [
        {**point, "name": f"{base.name}_{point['payload.mass']:g}kg_N{point['controller.N']}"}
        for point in expand({"payload.mass": [0.0, 1.0, 3.0, 8.0], "controller.N": [1, 2]})
    ]


def result_path(out: Path, base: Scenario, overrides: dict) -> Path:
    """Where execute() saved the logs of a finished run."""
    return out / "runs" / f"{run_id(base, overrides)}.npz"


# The paper's scenario with its 3 kg aluminium cube: RMFC ends within 0.2 mm without faults.
ROBUSTNESS_BASE = {"payload.mass": 3.0}
ROBUSTNESS_CONTROLLERS = ("rmfc", "osc")


def _six(moment: float, force: float) -> list:
    return [moment] * 3 + [force] * 3


# fault -> (unit of its level, levels, the overrides of one level)
ROBUSTNESS_FAULTS = {
    "sensor noise sigma": ("N (N m: /10)", (0.1, 0.5, 2.0, 10.0), lambda x: {"sensor.noise_sigma": _six(x / 10, x)}),
    "sensor bias": ("N (N m: /10)", (0.5, 2.0, 5.0, 20.0), lambda x: {"sensor.bias": _six(x / 10, x)}),
    "sensor dropout": ("probability", (0.1, 0.3, 0.6, 0.9), lambda x: {"sensor.dropout_probability": x}),
    "sensor saturation": ("N (N m: /10)", (100.0, 40.0, 20.0, 10.0), lambda x: {"sensor.saturation": _six(x / 10, x)}),
    "payload mass known as": ("x true", (0.5, 0.8, 1.25, 1.5), lambda x: {"controller.load_error.mass_factor": x}),
    "payload COM known off by": ("m along S x", (0.01, 0.03, 0.1), lambda x: {"controller.load_error.com_offset": [x, 0.0, 0.0]}),
    "joint torque limit": ("N m or N", (200.0, 100.0, 50.0, 25.0), lambda x: {"plant.torque_limits": [x] * 6}),
}


def robustness_runs() -> List[dict]:
    """Every fault level, and no fault, for RMFC (N = 2) and OSC; ``name`` says which."""
    points = [("none", "", 0.0, {})] + [
        (fault, unit, level, make(level))
        for fault, (unit, levels, make) in ROBUSTNESS_FAULTS.items()
        for level in levels
    ]
    return [
        {**ROBUSTNESS_BASE, **overrides, "controller.kind": kind, "name": f"{fault}|{level:g}|{unit}"}
        for kind in ROBUSTNESS_CONTROLLERS
        for fault, unit, level, overrides in points
    ]
