"""A scenario written back as YAML that ``load_scenario`` reads as the same scenario,
every float to the bit: what a run's folder keeps as ``scenario.yaml``.

Drake's ``yaml_dump_typed`` is not used: it writes no tag for a kind that subclasses
its slot's first kind (``!DelayTolerant`` is a ForceConvergent), which then loads as the
first kind.
"""

import yaml

from rmfc.scenario import Scenario, scenario_record


class _TaggedMapping(dict):
    """A section chosen by tag, written ``!Tag {...}``."""

    def __init__(self, tag: str = "", data=()):
        super().__init__(data)
        self.tag = tag


class _Dumper(yaml.SafeDumper):
    """PyYAML's safe dumper; floats as ``repr`` writes them (exact), strings quoted
    whenever the reader could take them for a number."""


def _represent_tagged(dumper, data):
    return dumper.represent_mapping(f"!{data.tag}", dict(data))


def _represent_str(dumper, text):
    # PyYAML quotes by YAML 1.1's rules, under which 1e3 is a string; the scenario
    # reader takes YAML 1.2's numbers, under which it is a float.
    try:
        float(text)
        style = "'"
    except ValueError:
        style = None
    return dumper.represent_scalar("tag:yaml.org,2002:str", text, style=style)


def _represent_list(dumper, items):
    """A list of numbers on one line (a pose, a row), a list of sections as a block."""
    flow = not any(isinstance(x, (dict, list)) for x in items)
    return dumper.represent_sequence("tag:yaml.org,2002:seq", items, flow_style=flow)


_Dumper.add_representer(_TaggedMapping, _represent_tagged)
_Dumper.add_representer(str, _represent_str)
_Dumper.add_representer(list, _represent_list)


def _yaml_data(node):
    """A scenario record as YAML data: each section chosen by tag as a tagged mapping
    (the record's ``tag`` key, and the controller's ``kind``, are not scenario keys)."""
    if isinstance(node, list):
        return [_yaml_data(x) for x in node]
    if not isinstance(node, dict):
        return node
    data = {k: _yaml_data(v) for k, v in node.items() if k not in ("tag", "kind")}
    return _TaggedMapping(node["tag"], data) if "tag" in node else data


def scenario_yaml(scenario: Scenario) -> str:
    """``scenario`` as the text of a scenario file."""
    return yaml.dump(_yaml_data(scenario_record(scenario)), Dumper=_Dumper, sort_keys=False, width=100)
