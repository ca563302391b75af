"""What a command makes of its arguments: its scenario or sweep with ``--set``, checked
before anything runs, its default folder, and what its record says was set."""

from __future__ import annotations

import os
from pathlib import Path

from rmfc.app.sweep_file import load_sweep
from rmfc.diagrams.rmfc_diagram import CheckScenario
from rmfc.scenario import Scenario, ScenarioError, load_scenario, read_yaml, validate


def default_out(command: str, where, name: str) -> Path:
    """out/<command>/<name>: each command's default folder is its own."""
    if not name or "/" in name or name in (".", ".."):
        raise ScenarioError(f"{where}: name: {name!r} cannot name the output folder; give --out")
    return Path("out") / command / name


def set_overrides(args) -> dict:
    """``--set KEY=VALUE`` in order, each value read as YAML (a tag picks a section's config).
    A key given twice is refused, as a duplicate key in a file is: which one was meant?"""
    overrides, given = {}, {}
    for text in getattr(args, "set", None) or []:
        key, sep, value = text.partition("=")
        key = key.strip()
        if not sep or not key:
            raise ScenarioError(f"--set {text}: needs KEY=VALUE, e.g. --set payload.mass=3")
        if key in given:
            raise ScenarioError(f"--set {key}: duplicate key (--set {given[key]} and --set {text})")
        given[key] = text
        try:
            overrides[key] = read_yaml(value)
        except ScenarioError as e:
            raise ScenarioError(f"--set {text}: {e}") from None
    return overrides


def with_set(scenario: Scenario, args, where) -> Scenario:
    """``scenario`` with the command's ``--set`` overrides, validated as a file is."""
    overrides = set_overrides(args)
    if not overrides:
        return scenario
    try:
        scenario = scenario.with_(**overrides)
    except ScenarioError as e:
        raise ScenarioError(f"{where}: --set {str(e).removeprefix('override ')}") from None
    validate(scenario, where=f"{where} with --set")
    return scenario


def record_of_set(args) -> dict:
    """What the run's record says was overridden: {"set": {key: YAML value as given}}."""
    given = dict(text.partition("=")[::2] for text in getattr(args, "set", None) or [])
    return {"set": {k.strip(): v for k, v in given.items()}} if given else {}


def scenario_of(args, **defaults) -> Scenario:
    """The command's scenario with the command's ``defaults`` (dotted keys) and its --set
    overrides, checked before anything runs."""
    return checked(with_set(load_scenario(args.scenario).with_(**defaults), args, args.scenario), args.scenario)


def swept(filename, args, base=None):
    """The sweep, its base changed by ``--set``; a key the sweep varies is refused."""
    sweep = load_sweep(filename, base=base)
    overrides = set_overrides(args)
    varied = sorted({key for run in sweep.runs for key in run} & set(overrides))
    if varied:
        raise ScenarioError(f"{filename}: --set {varied[0]}: the sweep varies it; change the sweep instead")
    return load_sweep(filename, base=with_set(sweep.base, args, filename)) if overrides else sweep


def naming(where, build, *args):
    """``build(*args)``, its ScenarioError prefixed with ``where`` (the file)."""
    try:
        return build(*args)
    except ScenarioError as e:
        message = str(e)
        raise ScenarioError(message if message.startswith(str(where)) else f"{where}: {message}") from None


def checked(scenario, where):
    """The scenario, once everything that can be refused before simulating is checked."""
    naming(where, CheckScenario, scenario)
    return scenario


def workers(requested: int) -> int:
    """The processes a sweep runs in: those asked for, else the cores (8 at most)."""
    return requested or min(os.cpu_count() or 1, 8)
