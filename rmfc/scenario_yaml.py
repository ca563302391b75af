"""A scenario written back as YAML that ``load_scenario`` reads as the same scenario,
every float to the bit: what a run's folder keeps as ``scenario.yaml``.

Drake's ``yaml_dump_typed`` is not used: it writes no tag for a kind that subclasses
its slot's first kind (``!DelayTolerant`` is a ForceConvergent), which then loads as the
first kind.
"""

import yaml

from rmfc.scenario import Scenario
from rmfc.schema import TAG, record


class _Dumper(yaml.SafeDumper):
    """PyYAML's safe dumper; floats as ``repr`` writes them (exact), strings quoted
    whenever the reader could take them for a number."""


def _represent_dict(dumper, data):
    """A mapping; a section chosen by tag (its ``_tag`` key) written ``!Tag {...}``."""
    if TAG in data:
        return dumper.represent_mapping(data[TAG], {k: v for k, v in data.items() if k != TAG})
    return dumper.represent_dict(data)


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


_Dumper.add_representer(dict, _represent_dict)
_Dumper.add_representer(str, _represent_str)
_Dumper.add_representer(list, _represent_list)


def scenario_yaml(scenario: Scenario) -> str:
    """``scenario`` as the text of a scenario file."""
    return yaml.dump(record(scenario, TAG), Dumper=_Dumper, sort_keys=False, width=100)
