"""Sweep files: the cross product of scenario overrides, checked before anything runs.

A sweep file (YAML, the ``SweepConfig`` schema) names a base scenario and the overrides
to combine::

    name: loads_vs_controllers
    base: paper               # optional: a file relative to this one, or a shipped name
    grid:                     # cross product of these lists of values
      payload.mass: [0.0, 1.0, 3.0, 8.0]
    variants:                 # optional: each is crossed with the grid
      - {controller.kind: rmfc, controller.N: 2}
      - {controller.kind: osc}
    run_name: "{s.name}_{s.payload.mass:g}kg"   # optional: each run's name, from its scenario s

Every override is checked against the scenario schema before anything runs: an unknown
key, a key the controller's kind lacks, or a value of the wrong type is refused, naming
the file and the run. Shipped sweeps (``scenarios/sweeps/``) are found by name.
"""

from __future__ import annotations

import dataclasses
import itertools
from pathlib import Path
from typing import Dict, List, Optional

from rmfc.schema import TAG, yaml_text
from rmfc.scenario import Scenario, ScenarioError, load_scenario, read_yaml, resolve_file, validate


@dataclasses.dataclass
class SweepConfig:
    """The schema of a sweep file (see the module's docstring)."""

    name: str = ""  # default: the file's stem
    base: str = ""  # scenario file relative to the sweep file, or a shipped name
    grid: Dict[str, list] = dataclasses.field(default_factory=dict)
    variants: List[dict] = dataclasses.field(default_factory=list)
    run_name: str = ""  # str.format of each run's name with its scenario as ``s``


@dataclasses.dataclass
class Sweep:
    name: str
    base: Scenario
    runs: List[Dict[str, object]]  # one override dict per run, in order


def expand(grid: Dict[str, list], variants: Optional[List[dict]] = None) -> List[dict]:
    """The cross product of ``grid``'s value lists, crossed with ``variants``."""
    keys = list(grid)
    points = [dict(zip(keys, values)) for values in itertools.product(*grid.values())]
    return [{**point, **variant} for variant in (variants or [{}]) for point in points]


def make_sweep(name: str, base: Scenario, runs: List[dict], where: str = "sweep") -> Sweep:
    """Checks every run's overrides before anything runs (nothing half-done)."""
    for overrides in runs:
        try:
            scenario = base.with_(**overrides)
        except ScenarioError as e:
            raise ScenarioError(f"{where}: run {overrides}: {e}") from None
        validate(scenario, where=f"{where}: run {overrides}")
    return Sweep(name, base, runs)


def _sweep_config(data) -> SweepConfig:
    """The sweep file's mapping as a SweepConfig; ScenarioError names a bad key."""
    if not isinstance(data, dict):
        raise ScenarioError(f"top level: expected a mapping, got {data!r}")
    fields = {f.name for f in dataclasses.fields(SweepConfig)}
    for key in data:
        if key not in fields:
            raise ScenarioError(f"{key}: unknown key (known: {', '.join(fields)})")
    for key in ("name", "base", "run_name"):
        if not isinstance(data.get(key, ""), str):
            raise ScenarioError(f"{key}: expected str, got {data[key]!r}")
    grid = data.get("grid") or {}
    if not isinstance(grid, dict) or not all(isinstance(v, list) and v for v in grid.values()):
        raise ScenarioError("grid: each key needs a non-empty list of values")
    variants = data.get("variants") or []
    if not isinstance(variants, list) or not all(isinstance(v, dict) for v in variants):
        raise ScenarioError("variants: expected a list of mappings of overrides")
    return SweepConfig(**{**data, "grid": grid, "variants": variants})


def _tags_as_text(data):
    """A sweep file's data with each tagged value (``!LoadMatched {...}``) as its YAML
    text, which ``Scenario.with_`` reads and a run's JSON record keeps."""
    if isinstance(data, dict) and TAG in data:
        return yaml_text(data)
    if isinstance(data, dict):
        return {k: _tags_as_text(v) for k, v in data.items()}
    if isinstance(data, list):
        return [_tags_as_text(v) for v in data]
    return data


def _named(base: Scenario, runs: List[dict], run_name: str) -> List[dict]:
    if not run_name:
        return runs
    scenarios = [base.with_(**o) for o in runs]
    try:
        return [{**o, "name": run_name.format(s=s)} for o, s in zip(runs, scenarios)]
    except (AttributeError, KeyError, IndexError, ValueError) as e:
        raise ScenarioError(f"run_name: {run_name!r}: {e}") from None


def load_sweep(filename, base=None) -> Sweep:
    """A sweep file, or a shipped sweep by name; ``base`` (a scenario file or name)
    replaces the one the file names."""
    filename = resolve_file(filename, sweep=True)
    try:
        config = _sweep_config(_tags_as_text(read_yaml(filename.read_text()) or {}))
    except ScenarioError as e:
        raise ScenarioError(f"{filename}: {e}") from None
    if base is None and config.base:
        beside = filename.parent / config.base
        try:
            base = load_scenario(beside if beside.is_file() else config.base)
        except ScenarioError as e:
            raise ScenarioError(f"{filename}: base: {e}") from None
    base = load_scenario(base) if isinstance(base, (str, Path)) else base or Scenario()
    sweep = make_sweep(config.name or filename.stem, base, expand(config.grid, config.variants), str(filename))
    try:
        sweep.runs = _named(base, sweep.runs, config.run_name)
    except ScenarioError as e:
        raise ScenarioError(f"{filename}: {e}") from None
    return sweep
