"""``docs/scenario.md``, written from the scenario's dataclasses (a test keeps it current)::

    python -m rmfc.app.schema_doc --write          # from any directory, into the checkout's docs/
    python -m rmfc.app.schema_doc > docs/scenario.md  # the same, from the repository's root
"""

import dataclasses
import inspect
import sys
from pathlib import Path
from typing import get_args

from rmfc.scenario import ControllerCommon, Scenario
from rmfc.schema import interval, is_union_of_sections

INTRO = """# The scenario schema

*Written by `python -m rmfc.app.schema_doc` from the dataclasses of `rmfc.scenario`,
`rmfc.controller_config` and the block modules, where each block's config lives; do not
edit by hand.*

A scenario is the `rmfc.scenario.Scenario` dataclass, loaded strictly with Drake's
`yaml_load_typed`, as sweeps, faults files and `--set` values are, beside a thin check that
names the key's path, refuses a key given twice and a number where an integer belongs,
and reads YAML 1.2's numbers (`1e-4`). A missing key keeps its default, which is the paper's
scenario; [`scenarios/paper.yaml`](../scenarios/paper.yaml) writes it out with comments.
The shipped scenarios are the files in [`scenarios/`](../scenarios/), each named without
its path (`rmfc run iiwa_like`).

A section chosen by a YAML tag holds one of several configs: the controller's kind
(`controller: !Osc {}`) and, for RMFC, the block of each slot
(`estimator: !LoadMatched {ratio: 0.14, skip_stale: true}`). Untagged, it is the first
config listed (the paper's). In a sweep or `Scenario.with_` the override
`controller.estimator: "!Feedforward {}"` switches a slot (untagged, `{ratio: 0.2}` sets
keys of its current block), and `controller.kind: osc` the controller's kind, keeping the
keys every kind has. A key of the schema before each slot
had one tag (`controller.loop_gain`, ...) is refused with the key that replaced it.

Bounds are checked by one walker over these fields (`rmfc.schema.check_fields`);
`rmfc.scenario.validate` adds what relates fields: periods that are multiples of each
other, N within `servo_period/sensor.period`, rotations that are rotations, a segment at
least twice its transition. Before anything is simulated, `CheckScenario` loads the
model and follows the whole path by IK: a set point out of reach or a joint limit passed
on the way is refused with the segment, the time and the amount. What else is refused,
and how (one line, exit code 2, nothing written), is in [reliability.md](reliability.md);
a station of your own arm needs a few `plant.*` keys more: [real_arms.md](real_arms.md).
*(open)* marks a value the paper leaves open ([algorithm.md](algorithm.md), section 11).
"""


def _default(f) -> str:
    if f.default is not dataclasses.MISSING:
        value = f.default
    elif f.default_factory is not dataclasses.MISSING:
        value = f.default_factory()
    else:
        return ""
    if dataclasses.is_dataclass(value):
        return f"`!{type(value).__name__}`" if is_union_of_sections(f.type) else ""
    if isinstance(value, list) and value and dataclasses.is_dataclass(value[0]):
        return f"the paper's {len(value)} ({', '.join(getattr(v, 'name', '') for v in value)})"
    return "none" if value in ([], "") else f"`{value}`"


def _bounds(m: dict) -> str:
    parts = []
    if m.get("choices"):
        parts.append(" \\| ".join(f"`{c}`" for c in m["choices"]))
    if m.get("low") is not None or m.get("high") is not None:
        parts.append(interval(m).replace("-inf", "−∞").replace("inf", "∞"))
    if m.get("size") is not None:
        parts.append(f"{m['size']} numbers{' or none' if m['optional'] else ''}")
    return "; ".join(parts)


def _rows(schema, path: str, within: str = ""):
    """(key, default, unit, meaning, allowed) of each field; ``within`` names the tag
    whose config holds them."""
    for f in dataclasses.fields(schema):
        key, m = f"{path}.{f.name}" if path else f.name, f.metadata
        shown = f"`{key}`" + (f" (in `!{within}`)" if within else "")
        if is_union_of_sections(f.type):
            tags = ", ".join(f"`!{c.__name__}`" for c in get_args(f.type))
            yield shown, _default(f), "", m.get("doc", ""), f"tags: {tags}"
            for member in get_args(f.type):
                if dataclasses.fields(member):
                    yield from _rows(member, key, member.__name__)
        elif dataclasses.is_dataclass(f.type):
            yield from _rows(f.type, key, within)
        else:
            yield shown, _default(f), m.get("unit", ""), m.get("doc", ""), _bounds(m)


def _table(schema, path: str) -> list:
    lines = ["| key | default | unit | meaning | allowed |", "|---|---|---|---|---|"]
    for row in _rows(schema, path):
        lines.append("| " + " | ".join(cell.replace("|", "\\|") if i != 4 else cell for i, cell in enumerate(row)) + " |")
    return lines


def schema_markdown() -> str:
    out = [INTRO]
    for f in dataclasses.fields(Scenario):
        if is_union_of_sections(f.type) and f.name != "controller":  # a section by tag: a table per tag
            doc = f.metadata.get("doc") or ""
            out += [f"## `{f.name}`", "", f"One of: {doc}.", ""]
            for member in get_args(f.type):
                out += [f"### `{f.name}: !{member.__name__}`", "", " ".join(inspect.cleandoc(member.__doc__).split()), ""]
                out += (_table(member, f.name) + [""]) if dataclasses.fields(member) else []
        elif is_union_of_sections(f.type):  # the controller: RMFC's table, the baselines' line
            rmfc, *baselines = get_args(f.type)
            out += [f"## `{f.name}: !{rmfc.__name__}`", "", inspect.cleandoc(rmfc.__doc__), ""]
            out += _table(rmfc, f.name) + [""]
            common = ", ".join(f"`{c.name}`" for c in dataclasses.fields(ControllerCommon))
            out += ["The baselines have the keys every kind has (" + common + ") and no others:", ""]
            out += [f"- `!{kind.__name__}`: {' '.join(inspect.cleandoc(kind.__doc__).split())}" for kind in baselines]
            out += [""]
        elif dataclasses.is_dataclass(f.type):
            out += [f"## `{f.name}`", "", (f.metadata.get("doc") or "").capitalize() + ".", ""]
            out += _table(f.type, f.name) + [""]
        else:
            out += [f"## `{f.name}`", "", f"{f.metadata.get('doc', '')} (default `{f.default}`).", ""]
    return "\n".join(out).rstrip() + "\n"


def page_path() -> Path:
    """docs/scenario.md of the source checkout this package runs from (``app/`` sits at the
    repository's root, beside ``docs/``)."""
    docs = Path(__file__).resolve().parents[1] / "docs"
    if not docs.is_dir():
        raise SystemExit(f"rmfc.app.schema_doc: no docs/ beside {Path(__file__).resolve().parent} "
                         "(an installed package, not a checkout): print it instead, without --write")
    return docs / "scenario.md"


def main(argv=None) -> None:
    """Prints the page; with ``--write``, writes it into the checkout's docs/scenario.md."""
    argv = sys.argv[1:] if argv is None else argv
    if argv and argv != ["--write"]:
        raise SystemExit("usage: python -m rmfc.app.schema_doc [--write]")
    if argv:
        path = page_path()
        path.write_text(schema_markdown())
        print(f"wrote {path}")
    else:
        print(schema_markdown(), end="")


if __name__ == "__main__":
    main()
