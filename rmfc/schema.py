"""Typed configuration: fields that carry their bounds, one walker that checks them, and
the strict pre-check of YAML that Drake's loader lacks.

Drake's ``yaml_load_typed`` reads a dataclass schema, picks a ``Union``'s member by its
``!Tag`` (untagged: the first member) and refuses unknown keys, but it names neither
the key's path nor a key given twice, and it turns ``N: 2.7`` into an int. The
pre-check here does those three; the rest is Drake's.
"""

from __future__ import annotations

import dataclasses
import json
import math
import re
from typing import Optional, Union, get_args, get_origin

import yaml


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


# --- The strict pre-check of YAML data ---------------------------------------------

@dataclasses.dataclass
class Tagged:
    """A YAML value with a ``!Tag`` (Drake's loader picks a Union's member by it)."""

    tag: str
    value: object


class _StrictLoader(yaml.SafeLoader):
    """PyYAML's safe loader, keeping ``!Tag`` values."""


def _refuse_duplicate_keys(node, path: str = "", seen=None) -> None:
    """ScenarioError naming the key path of a key given twice in one mapping (PyYAML and
    Drake keep the last). A node an alias repeats is checked once."""
    seen = set() if seen is None else seen
    if id(node) in seen:
        return
    seen.add(id(node))
    if isinstance(node, yaml.MappingNode):
        lines = {}
        for key_node, value_node in node.value:
            where = f"{path}.{key_node.value}" if path else str(key_node.value)
            line = key_node.start_mark.line + 1
            if key_node.value in lines:
                raise ScenarioError(f"{where}: duplicate key (lines {lines[key_node.value]} and {line})")
            lines[key_node.value] = line
            _refuse_duplicate_keys(value_node, where, seen)
    elif isinstance(node, yaml.SequenceNode):
        for i, item in enumerate(node.value):
            _refuse_duplicate_keys(item, f"{path}[{i}]", seen)


def _construct_tagged(loader, suffix, node):
    if isinstance(node, yaml.MappingNode):
        return Tagged(suffix, loader.construct_mapping(node, deep=True))
    if isinstance(node, yaml.SequenceNode):
        return Tagged(suffix, loader.construct_sequence(node, deep=True))
    return Tagged(suffix, loader.construct_scalar(node))


_StrictLoader.add_multi_constructor("!", _construct_tagged)
# YAML 1.2's floats, as Drake's loader reads them: 1e-4 is a float (PyYAML's 1.1 rules
# need a dot, and would read it as a string).
_StrictLoader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"""^(?:[-+]?(?:[0-9][0-9_]*)(?:\.[0-9_]*)?(?:[eE][-+]?[0-9]+)?
                |\.[0-9_]+(?:[eE][-+]?[0-9]+)?
                |[-+]?\.(?:inf|Inf|INF)
                |\.(?:nan|NaN|NAN))$""", re.X),
    list("-+0123456789."),
)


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
    """YAML data, ``!Tag`` values kept; ScenarioError for a duplicate key or bad YAML."""
    try:
        loader = _StrictLoader(text)
    except yaml.YAMLError as e:  # a character YAML does not allow
        raise ScenarioError(_yaml_message(e)) from None
    try:
        node = loader.get_single_node()
        _refuse_duplicate_keys(node)
        return loader.construct_document(node) if node is not None else None
    except yaml.YAMLError as e:
        raise ScenarioError(_yaml_message(e)) from None
    finally:
        loader.dispose()


_SCALARS = (int, float, str, bool)


def is_union_of_sections(kind) -> bool:
    return get_origin(kind) is Union and all(dataclasses.is_dataclass(m) for m in get_args(kind))


def _is_a(value, kind) -> bool:
    if kind is float:  # YAML writes 1 for 1.0
        return isinstance(value, (int, float)) and not isinstance(value, bool)
    return isinstance(value, kind) and (kind is bool or not isinstance(value, bool))


def union_member(value, kind, where: str):
    """(the member of Union ``kind`` that ``value`` selects, the untagged value)."""
    members = get_args(kind)
    if not isinstance(value, Tagged):
        return members[0], value
    by_name = {member.__name__: member for member in members}
    if value.tag not in by_name:
        raise ScenarioError(f"{where}: !{value.tag} is not one of {', '.join(f'!{n}' for n in by_name)}")
    if value.value == "":  # Drake's loader needs a mapping after the tag, even an empty one
        raise ScenarioError(f"{where}: !{value.tag} needs a mapping after it: !{value.tag} {{}}")
    return by_name[value.tag], value.value


def check_keys(data, schema, path: str, old_keys: dict) -> None:
    """Rejects keys that ``schema`` (a dataclass) lacks and values of the wrong type,
    naming the dotted path. ``old_keys``: schema name -> {old key: what replaced it};
    an old key, or an old-form value of a section chosen by tag, is named with it."""
    if isinstance(data, Tagged):
        raise ScenarioError(f"{path or 'top level'}: a tag (!{data.tag}) is not allowed here")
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
    """Rejects a value that is not of ``kind``; ``old_form`` names what replaced a
    plain value where a section chosen by tag now belongs."""
    if is_union_of_sections(kind):
        if isinstance(value, str) and old_form:
            raise ScenarioError(f"{where}: {value!r} is the old form; now {old_form}")
        if not isinstance(value, (Tagged, dict)):
            tags = " | ".join(f"!{m.__name__}" for m in get_args(kind))
            raise ScenarioError(f"{where}: expected a tag and a mapping ({tags}), got {value!r}")
        kind, value = union_member(value, kind, where)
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


def from_data(value, kind, where: str, old_keys: dict, old_form: Optional[str] = None):
    """Checked data (``check_value``) as ``kind``: a section is built on its defaults."""
    check_value(value, kind, where, old_keys, old_form)
    return _built(value, kind, where)


def _built(value, kind, where: str):
    """Data that ``check_value`` accepted, as ``kind`` (checked once, at the top)."""
    if is_union_of_sections(kind):
        kind, value = union_member(value, kind, where)
    if dataclasses.is_dataclass(kind):
        types = {f.name: f.type for f in dataclasses.fields(kind)}
        return kind(**{k: _built(v, types[k], f"{where}.{k}") for k, v in value.items()})
    if get_origin(kind) is list:
        return [_built(v, get_args(kind)[0], f"{where}[{i}]") for i, v in enumerate(value)]
    return float(value) if kind is float else value


def record(node):
    """A config as plain data (JSON-ready); a section chosen by tag carries it as ``tag``."""
    if isinstance(node, list):
        return [record(x) for x in node]
    if not dataclasses.is_dataclass(node):
        return node
    data = {}
    for f in dataclasses.fields(node):
        value = record(getattr(node, f.name))
        data[f.name] = {"tag": type(getattr(node, f.name)).__name__, **value} if is_union_of_sections(f.type) else value
    return data


def yaml_text(value) -> str:
    """Data read by ``read_yaml`` written back as one line of YAML, tags kept: how an
    override of a section chosen by tag travels (sweep records are JSON)."""
    if isinstance(value, Tagged):
        return f"!{value.tag} {yaml_text(value.value)}"
    if isinstance(value, dict):
        return "{" + ", ".join(f"{k}: {yaml_text(v)}" for k, v in value.items()) + "}"
    if isinstance(value, list):
        return "[" + ", ".join(yaml_text(v) for v in value) + "]"
    if isinstance(value, float):  # YAML's spelling, which read_yaml reads back as a float
        return ".nan" if value != value else {math.inf: ".inf", -math.inf: "-.inf"}.get(value, repr(value))
    return json.dumps(value)
