"""The scenario: every parameter of a run, as typed dataclasses loaded strictly from YAML.

Its schema (``rmfc.scenario_schema``), its checks (``rmfc.scenario_checks``) and its
overrides (``rmfc.scenario_overrides``) live apart; this module loads it and gathers
them. Drake's ``yaml_load_typed`` loads every file, beside the thin checks of
``rmfc.schema`` that name the key's path.
"""

from pathlib import Path
from typing import Union

from pydrake.common.yaml import yaml_load_typed

from rmfc.controller_config import (  # noqa: F401 (the controller's configs, re-exported)
    CONTROLLER_KINDS,
    INCH,
    MAX_LENGTH,
    MAX_MASS,
    MAX_PERIOD,
    OLD_KEYS,
    ControllerCommon,
    ControllerConfig,
    JointInverseDynamics,
    JtGravity,
    LoadErrorConfig,
    Osc,
    Rmfc,
)
from rmfc.scenario_checks import require_free_space, set_point_pose, set_point_poses, validate  # noqa: F401
from rmfc.scenario_schema import (  # noqa: F401 (the schema, re-exported)
    DelayConfig,
    GuardConfig,
    MonitorConfig,
    PayloadConfig,
    PlantConfig,
    ReflexConfig,
    Scenario,
    SensorConfig,
    SetPoint,
    TrajectoryConfig,
)
from rmfc.schema import ScenarioError, check_keys, read_yaml, record  # noqa: F401 (read_yaml: --set reads with it)
from rmfc.scenarios import shipped, shipped_names


def scenario_record(scenario: Scenario) -> dict:
    """The scenario as plain data (JSON-ready): each section chosen by tag carries its
    ``tag``, and the controller its ``kind``."""
    data = record(scenario)
    data["controller"] = {"kind": scenario.controller.kind, **data["controller"]}
    return data


def resolve_file(filename: Union[str, Path], sweep: bool = False) -> Path:
    """``filename`` if it is a file, else the shipped scenario (or sweep) of that name."""
    path = Path(filename)
    if path.is_file():
        return path
    found = shipped(str(filename), sweep)
    if found is None:
        what = "sweep" if sweep else "scenario"
        raise ScenarioError(
            f"{filename}: no such file, nor a shipped {what} ({', '.join(shipped_names(sweep))})"
        )
    return found


def load_scenario(filename: Union[str, Path]) -> Scenario:
    """Loads and validates a scenario file, or a shipped scenario by name (``paper``).

    Unknown keys and wrong types are errors that name the key.
    """
    filename = resolve_file(filename)
    scenario = load_typed(filename, Scenario)
    for key in ("model", "hand_model"):
        model = getattr(scenario.plant, key)
        if model and "://" not in model:
            # A model file given by path is relative to the scenario that names it.
            path = filename.parent / model
            if not path.is_file():
                raise ScenarioError(f"{filename}: plant.{key}: {model}: no such file")
            setattr(scenario.plant, key, str(path.resolve()))
    validate(scenario, where=str(filename))
    return scenario


def load_typed(filename: Path, schema):
    """A YAML file loaded as ``schema`` (a dataclass) by Drake's ``yaml_load_typed``,
    after the thin checks that name the key: unknown, old or twice-given keys, wrong
    types and bad YAML are ScenarioErrors that name the file and the key."""
    try:
        text = filename.read_text()
        check_keys(read_yaml(text), schema, "", OLD_KEYS)
        return yaml_load_typed(schema=schema, data=text)
    except ScenarioError as e:
        raise ScenarioError(f"{filename}: {e}") from None
    except Exception as e:  # pydrake raises RuntimeError; PyYAML its own errors
        message = " ".join(str(e).split()) or type(e).__name__
        raise ScenarioError(f"{filename}: {message}") from None
