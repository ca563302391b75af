"""Shared fixtures: the paper's arm, built once per test session."""

import importlib
import os

import numpy as np
import pytest
from pydrake.systems.framework import DiagramBuilder

from rmfc.diagrams.arm_plant import AddArmPlant
from rmfc.scenario import Scenario


def make_arm(payload_mass=3.0, p_SP=(0.0, 0.0, 0.1108), time_step=0.0):
    """The Stanford arm with a payload, and the built diagram of plant + scene graph.

    Continuous by default: its reaction forces are computed from the context at hand.
    """
    scenario = Scenario().with_(
        **{"payload.mass": payload_mass, "payload.p_SP": list(p_SP), "plant.time_step": time_step}
    )
    builder = DiagramBuilder()
    arm = AddArmPlant(builder, scenario)
    return arm, builder.Build()


@pytest.fixture(scope="session")
def arm():
    return make_arm()[0]


@pytest.fixture
def rng():
    return np.random.default_rng(20261214)


def random_q(plant, rng):
    lower, upper = plant.GetPositionLowerLimits(), plant.GetPositionUpperLimits()
    return rng.uniform(lower, upper)


def missing_dependency(reason: str):
    """Skips a test whose dependency `make test` installs but this machine lacks; under
    CI=true, where `make test` must have installed it, fails instead."""
    if os.environ.get("CI", "").lower() == "true":
        pytest.fail(f"{reason} (CI=true: make test installs it, so this is a failure)")
    pytest.skip(reason)


def require_module(name: str):
    """``importlib.import_module(name)``, or ``missing_dependency`` when it is not installed."""
    try:
        return importlib.import_module(name)
    except ImportError:
        missing_dependency(f"{name} is not installed (pip install -e '.[test,dask]')")
