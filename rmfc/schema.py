"""Typed configuration: fields that carry their bounds, one walker that checks them, and
the thin checks beside Drake's YAML loader.

Drake's ``yaml_load_typed`` loads every YAML input: it reads a dataclass schema, picks a
``Union``'s member by its ``!Tag`` (untagged: the first member) and refuses unknown keys,
but it names neither the key's path nor a key given twice, and it turns ``N: 2.0`` into
an int. The checks here, over the data of Drake's ``yaml_load_data``, do those; Drake's
loader then builds the config.
"""

from __future__ import annotations

import dataclasses
import json
import math
import re
from typing import Optional, Union, get_args, get_origin

import yaml
from pydrake.common.yaml import yaml_load_data


class ScenarioError(ValueError):
    """Bad input, with the place it was found (file, key or set point) in the message."""


def param(default=dataclasses.MISSING, doc: str = "", unit: str = "", low: Optional[float] = None,
          high: Optional[float] = None, low_open: bool = False, high_open: bool = False,
          size: Optional[int] = None, optional: bool = False, choices: tuple = ()):
    """A dataclass field with its description, unit and bounds, which ``check_fields``
    enforces: ``low``/``high`` on the value (each number of a list), open or closed;
    ``size`` numbers in a list (or none, if ``optional``); ``choices`` for a string."""
    metadata = dict(doc=doc, unit=unit, low=low, high=high, low_open=low_open, high_open=high_open,
                    size=size, optional=optional, choices=tuple(choices))
    if isinstance(default, list):
        return dataclasses.field(default_factory=lambda: list(default), metadata=metadata)
    return dataclasses.field(default=default, metadata=metadata)


def section(factory, doc: str = ""):
    """A field holding a section (a dataclass, or a Union of them chosen by tag)."""
    return dataclasses.field(default_factory=factory, metadata=dict(doc=doc))


class ByTag:
    """A config chosen by its YAML tag, which ``tag`` gives (a sweep's run_name can use it:
    ``{s.controller.estimator.tag}``)."""

    @property
    def tag(self) -> str:
        return type(self).__name__

    def __format__(self, spec: str) -> str:  # "{s.controller.estimator}" names the tag
        return format(self.tag, spec)


def interval(m: dict) -> str:
    """A param's bounds as an interval, e.g. ``(0, 1]``."""
    low = "(" if m["low_open"] else "["
    high = ")" if m["high_open"] or m["high"] is None else "]"
    lo = "-inf" if m["low"] is None else f"{m['low']:g}"
    hi = "inf" if m["high"] is None else f"{m['high']:g}"
    return f"{low}{lo}, {hi}{high}"


def _in_bounds(x: float, m: dict) -> bool:
    lo, hi = m["low"], m["high"]
    return (lo is None or (x > lo if m["low_open"] else x >= lo)) and (
        hi is None or (x < hi if m["high_open"] else x <= hi))


def _check_field(value, m: dict, where: str) -> None:
    unit = f" {m['unit']}" if m["unit"] else ""
    if m["choices"] and value not in m["choices"]:
        raise ScenarioError(f"{where}: {value!r} is not one of {', '.join(m['choices'])}")
    if isinstance(value, list) and m["size"] is not None:
        if not (len(value) == m["size"] or (m["optional"] and not value)):
            either = " or none" if m["optional"] else ""
            raise ScenarioError(f"{where}: needs {m['size']} numbers{either}, got {len(value)}")
    if m["low"] is None and m["high"] is None:
        return
    for x in value if isinstance(value, list) else [value]:
        if not _in_bounds(x, m):
            raise ScenarioError(f"{where}: must be in {interval(m)}{unit}, got {x:g}")


def check_fields(node, path: str = "") -> None:
    """Checks every field of ``node`` (a dataclass) and of its sections against the
    bounds its ``param`` declares: ScenarioError("<key path>: <what>") on the first."""
    for f in dataclasses.fields(node):
        value, where = getattr(node, f.name), f"{path}.{f.name}" if path else f.name
        if dataclasses.is_dataclass(value):
            check_fields(value, where)
        elif isinstance(value, list) and value and dataclasses.is_dataclass(value[0]):
            for i, item in enumerate(value):
                check_fields(item, f"{where}[{i}]")
        elif "low" in f.metadata:
            _check_field(value, f.metadata, where)


def non_finite(node, path: str = ""):
    """The dotted path of the first NaN or infinite number in ``node``, or None."""
    if isinstance(node, float):
        return None if math.isfinite(node) else path
    if isinstance(node, list):
        return next((p for i, x in enumerate(node) if (p := non_finite(x, f"{path}[{i}]"))), None)
    if dataclasses.is_dataclass(node):
        return next(
            (p for f in dataclasses.fields(node)
             if (p := non_finite(getattr(node, f.name), f"{path}.{f.name}" if path else f.name))),
            None,
        )
    return None


# --- The thin checks beside Drake's loader ------------------------------------------
# Drake's ``yaml_load_data`` gives a ``!Tag`` as a ``_tag`` key of its mapping; this is
# the key a config's data carries its tag in (``record(config, TAG)``).
TAG = "_tag"
# YAML 1.2's floats: Drake's loader reads ``1e-4`` as a float into a float field, but
# as the string '1e-4' without a schema (YAML 1.1 wants a dot and a signed exponent).
_FLOAT_12 = re.compile(r"[-+]?(\.[0-9]+|[0-9]+(\.[0-9]*)?)([eE][-+]?[0-9]+)?")


def _refuse_what_drake_keeps(node, path: str = "", seen=None) -> None:
    """ScenarioError naming the key path of a key given twice in one mapping (PyYAML and
    Drake keep the last), or of a tag without a mapping (Drake's loader needs one). A
    node an alias repeats is checked once."""
    seen = set() if seen is None else seen
    if id(node) in seen:
        return
    seen.add(id(node))
    if node.tag.startswith("!") and not isinstance(node, yaml.MappingNode):
        where = f"{path}: " if path else ""  # an override's value: its path is the override's
        raise ScenarioError(f"{where}{node.tag} needs a mapping after it: {node.tag} {{}}")
    if isinstance(node, yaml.MappingNode):
        lines = {}
        for key_node, value_node in node.value:
            where = f"{path}.{key_node.value}" if path else str(key_node.value)
            line = key_node.start_mark.line + 1
            if key_node.value in lines:
                raise ScenarioError(f"{where}: duplicate key (lines {lines[key_node.value]} and {line})")
            lines[key_node.value] = line
            _refuse_what_drake_keeps(value_node, where, seen)
    elif isinstance(node, yaml.SequenceNode):
        for i, item in enumerate(node.value):
            _refuse_what_drake_keeps(item, f"{path}[{i}]", seen)


def _yaml_message(e: yaml.YAMLError) -> str:
    """PyYAML's message in one line; a tag written against its value (``!Pid{...}``),
    which PyYAML reports as a scanner error, said plainly."""
    problem = getattr(e, "problem", None) or ""
    if getattr(e, "context", None) == "while scanning a tag" and problem.endswith("'{'"):
        mark = e.problem_mark
        tag = mark.buffer[e.context_mark.index:mark.index] if mark.buffer else "!Tag"
        return (f"a tag needs a space before '{{': `{tag} {{`, not `{tag}{{` "
                f"(line {mark.line + 1}, column {mark.column + 1})")
    return " ".join(str(e).split())


def read_yaml(text: str):
    """YAML text as Drake's ``yaml_load_data`` reads it (a ``!Tag`` as the mapping's
    ``_tag``, keys starting with ``_`` kept, so that they are refused as unknown);
    ScenarioError for a key given twice, a tag without a mapping, or bad YAML."""
    try:
        node = yaml.compose(text, Loader=yaml.SafeLoader)
        if node is not None:
            _refuse_what_drake_keeps(node)
        return yaml_load_data(text, private=True)
    except yaml.YAMLError as e:
        raise ScenarioError(_yaml_message(e)) from None


_SCALARS = (int, float, str, bool)


def is_union_of_sections(kind) -> bool:
    return get_origin(kind) is Union and all(dataclasses.is_dataclass(m) for m in get_args(kind))


def _is_a(value, kind) -> bool:
    if kind is float:  # YAML writes 1 for 1.0, and Drake's loader reads 1e-4 as a float here
        return (isinstance(value, (int, float)) and not isinstance(value, bool)) or (
            isinstance(value, str) and _FLOAT_12.fullmatch(value) is not None)
    return isinstance(value, kind) and (kind is bool or not isinstance(value, bool))


def union_member(value: dict, kind, where: str):
    """The member of Union ``kind`` that the data ``value`` selects: its tag's, else the first."""
    members = get_args(kind)
    if TAG not in value:
        return members[0]
    by_name = {f"!{member.__name__}": member for member in members}
    if value[TAG] not in by_name:
        raise ScenarioError(f"{where}: {value[TAG]} is not one of {', '.join(by_name)}")
    return by_name[value[TAG]]


def check_keys(data, schema, path: str, old_keys: dict) -> None:
    """Rejects keys that ``schema`` (a dataclass) lacks and values of the wrong type in
    the data of ``read_yaml``, naming the dotted path: what Drake's loader reports
    without the path, or takes. ``old_keys``: schema name -> {old key: what replaced
    it}; an old key, or an old-form value of a section chosen by tag, is named with it."""
    if isinstance(data, dict) and TAG in data:
        raise ScenarioError(f"{path or 'top level'}: a tag ({data[TAG]}) is not allowed here")
    if not isinstance(data, dict):
        raise ScenarioError(f"{path or 'top level'}: expected a mapping, got {data!r}")
    fields = {f.name: f.type for f in dataclasses.fields(schema)}
    old = old_keys.get(schema.__name__, {})
    at = (lambda key: f"{path}.{key}") if path else str
    for key in data:
        if key not in fields and key in old:
            raise ScenarioError(f"{at(key)}: an old key; now {old[key]}")
    unknown = [at(key) for key in data if key not in fields]  # all at once: a copied file's stale keys
    if unknown:
        keys = "unknown key" if len(unknown) == 1 else "unknown keys"
        raise ScenarioError(f"{', '.join(unknown)}: {keys} for {schema.__name__} (known: {', '.join(fields)})")
    for key, value in data.items():
        check_value(value, fields[key], at(key), old_keys, old.get(key))


def check_value(value, kind, where: str, old_keys: dict, old_form: Optional[str] = None) -> None:
    """Rejects data that is not of ``kind``; ``old_form`` names what replaced a plain
    value where a section chosen by tag now belongs."""
    if is_union_of_sections(kind):
        if isinstance(value, str) and old_form:
            raise ScenarioError(f"{where}: {value!r} is the old form; now {old_form}")
        if not isinstance(value, dict):
            tags = " | ".join(f"!{m.__name__}" for m in get_args(kind))
            raise ScenarioError(f"{where}: expected a tag and a mapping ({tags}), got {value!r}")
        kind, value = union_member(value, kind, where), {k: v for k, v in value.items() if k != TAG}
    elif isinstance(value, dict) and TAG in value:
        raise ScenarioError(f"{where}: a tag ({value[TAG]}) is not allowed here")
    if kind in _SCALARS:
        if not _is_a(value, kind):
            raise ScenarioError(f"{where}: expected {kind.__name__}, got {value!r}")
    elif dataclasses.is_dataclass(kind):
        check_keys(value, kind, where, old_keys)
    elif get_origin(kind) is list:
        if not isinstance(value, list):
            raise ScenarioError(f"{where}: expected a list, got {value!r}")
        for i, item in enumerate(value):
            check_value(item, get_args(kind)[0], f"{where}[{i}]", old_keys)


def record(node, tag: str = "tag"):
    """A config as plain data; a section chosen by tag carries its tag: as ``tag: Name``
    (JSON-ready), or with ``tag=TAG`` as ``_tag: !Name``, the data that Drake's
    ``yaml_load_data`` reads and its ``yaml_dump`` writes."""
    if isinstance(node, list):
        return [record(x, tag) for x in node]
    if not dataclasses.is_dataclass(node):
        return node
    data = {}
    for f in dataclasses.fields(node):
        value, name = record(getattr(node, f.name), tag), type(getattr(node, f.name)).__name__
        data[f.name] = {tag: f"!{name}" if tag == TAG else name, **value} if is_union_of_sections(f.type) else value
    return data


def yaml_text(value) -> str:
    """Data read by ``read_yaml`` written back as one line of YAML, tags kept: how an
    override of a section chosen by tag travels (sweep records are JSON)."""
    if isinstance(value, dict) and TAG in value:
        return f"{value[TAG]} {yaml_text({k: v for k, v in value.items() if k != TAG})}"
    if isinstance(value, dict):
        return "{" + ", ".join(f"{k}: {yaml_text(v)}" for k, v in value.items()) + "}"
    if isinstance(value, list):
        return "[" + ", ".join(yaml_text(v) for v in value) + "]"
    if isinstance(value, float):  # YAML's spelling, which a float field reads back to the bit
        return ".nan" if value != value else {math.inf: ".inf", -math.inf: "-.inf"}.get(value, repr(value))
    return json.dumps(value)
