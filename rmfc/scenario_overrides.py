"""Overrides of a scenario by dotted path (``Scenario.with_``), loaded as a file is.

The overrides become one YAML document (a new one wherever a path overlaps one before
it, or ``controller.kind`` switches the controller), which the thin checks of
``rmfc.schema`` check as a file's and Drake's ``yaml_load_typed(defaults=...)`` loads
over the scenario. A path through a section chosen by tag keeps its current tag, as does
an untagged value of such a section: untagged, Drake's loader would take the Union's
first member, and an override means the current config's keys. A tag means that config
afresh with the keys given, as in a file.
"""

import copy
import dataclasses
from typing import get_args

from pydrake.common.yaml import yaml_dump, yaml_load_typed

from rmfc.controller_config import CONTROLLER_KINDS, OLD_KEYS, ControllerCommon
from rmfc.schema import TAG, ScenarioError, check_keys, is_union_of_sections, read_yaml, record


def overridden(config, overrides: dict):
    """A copy of ``config`` (a scenario) with ``overrides`` ({dotted path: value}) applied
    in order; ``config`` is never changed."""
    result, document, paths = copy.deepcopy(config), {}, []
    for path, value in overrides.items():
        if path == "controller.kind" or any(_overlap(path, p) for p in paths):
            result, document, paths = _loaded(result, document), {}, []
        if path == "controller.kind":
            result.controller = _switch_kind(result.controller, value)
            continue
        _place(document, result, path, value)
        paths.append(path)
    return _loaded(result, document)


def _overlap(a: str, b: str) -> bool:
    return a == b or a.startswith(b + ".") or b.startswith(a + ".")


def _place(document: dict, result, path: str, value) -> None:
    """Writes ``value`` at ``path`` in ``document``, the data of the YAML to load over
    ``result``; ScenarioError for a path the schema lacks."""
    *parents, leaf = path.split(".")
    node = result
    for key in parents:
        node = getattr(node, key, None) if dataclasses.is_dataclass(node) else None
    fields = {f.name: f.type for f in dataclasses.fields(node)} if dataclasses.is_dataclass(node) else {}
    old = OLD_KEYS.get(type(node).__name__, {})
    if leaf not in fields:
        if leaf in old:
            raise ScenarioError(f"override {path}: an old key; now {old[leaf]}")
        raise ScenarioError(f"override {path}: no such key{_kind_note(node, parents)}")
    kind = fields[leaf]
    if dataclasses.is_dataclass(kind):
        raise ScenarioError(f"override {path}: a section; override its keys ({path}.<key>)")
    if is_union_of_sections(kind):
        value = _tagged(value, kind, path)
        _fresh_where_tagged(node, {leaf: value})
        if isinstance(value, dict) and TAG not in value:  # untagged: the current config's keys
            value = {TAG: f"!{type(getattr(node, leaf)).__name__}", **value}
    node = result
    for key in parents:  # the path's mappings; each section chosen by tag keeps its tag
        tagged = is_union_of_sections(next(f.type for f in dataclasses.fields(node) if f.name == key))
        node, document = getattr(node, key), document.setdefault(key, {})
        if tagged:
            document.setdefault(TAG, f"!{type(node).__name__}")
    document[leaf] = _plain(value)


def _tagged(value, kind, path: str):
    """The data of a section chosen by tag, given as YAML text (``"!Pid {}"``), a config,
    or data. A config's data is its ``record``, every section tagged: Drake's
    ``yaml_dump_typed`` writes no tag for a Union's first member, nor for a kind that
    subclasses it (``DelayTolerant``), and would load it as another kind."""
    if isinstance(value, str):
        try:
            return read_yaml(value)
        except ScenarioError as e:
            raise ScenarioError(f"override {path}: {e}") from None
    if dataclasses.is_dataclass(value):
        if type(value) not in get_args(kind):  # a subclass is a kind of its own
            raise ScenarioError(f"override {path}: {type(value).__name__} is not one of "
                                f"{', '.join(m.__name__ for m in get_args(kind))}")
        return {TAG: f"!{type(value).__name__}", **record(value, TAG)}
    return value


def _plain(value):
    """``value`` as the plain data that YAML writes (a NumPy float as a float)."""
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_plain(v) for v in value]
    for kind in (bool, int, float, str):
        if isinstance(value, kind):
            return kind(value)
    return value


def _loaded(result, document: dict):
    """``result`` with ``document`` loaded over it, after the checks a file gets."""
    if not document:
        return result
    try:
        check_keys(document, type(result), "", OLD_KEYS)
    except ScenarioError as e:
        raise ScenarioError(f"override {e}") from None
    try:
        return yaml_load_typed(schema=type(result), data=yaml_dump(document), defaults=result)
    except Exception as e:  # what the checks let through
        raise ScenarioError(f"override {', '.join(document)}: {' '.join(str(e).split())}") from None


def _fresh_where_tagged(node, data: dict) -> None:
    """Replaces each section of ``node`` that ``data`` gives a tag by a fresh config of
    that tag, which Drake's loader then loads the keys given onto: a tag means that
    config afresh, as in a file (Drake's loader would merge onto a config of the same
    tag, or of a subclass: ``!ForceConvergent`` over a ``DelayTolerant``)."""
    for f in dataclasses.fields(node):
        sub = data.get(f.name)
        if not isinstance(sub, dict):
            continue
        if is_union_of_sections(f.type) and TAG in sub:
            member = {f"!{m.__name__}": m for m in get_args(f.type)}.get(sub[TAG])
            if member is None:
                continue  # the checks name it
            setattr(node, f.name, member())
        if dataclasses.is_dataclass(getattr(node, f.name)):
            _fresh_where_tagged(getattr(node, f.name), sub)


def _kind_note(node, parents) -> str:
    if parents == ["controller"]:
        return f" for controller kind {node.kind}"
    return f" for {type(node).__name__}" if parents[:1] == ["controller"] and dataclasses.is_dataclass(node) else ""


def _switch_kind(controller, kind):
    """``controller`` as a config of ``kind``, with the fields every kind shares."""
    if kind not in CONTROLLER_KINDS:
        raise ScenarioError(f"override controller.kind: {kind!r} is not one of {', '.join(CONTROLLER_KINDS)}")
    target = CONTROLLER_KINDS[kind]
    if isinstance(controller, target):
        return controller
    default, kept = type(controller)(), {f.name for f in dataclasses.fields(target)}
    dropped = [
        f.name for f in dataclasses.fields(controller)
        if f.name not in kept and getattr(controller, f.name) != getattr(default, f.name)
    ]
    if dropped:
        raise ScenarioError(
            f"override controller.kind: {kind} has no {', '.join(dropped)} (set for {controller.kind})"
        )
    common = {f.name: getattr(controller, f.name) for f in dataclasses.fields(ControllerCommon)}
    return target(**common)
