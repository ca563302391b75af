"""Shared fixtures: the paper's arm, built once per test session; helpers are in helpers.py."""

import numpy as np
import pytest

from helpers import make_arm


@pytest.fixture(scope="session")
def arm():
    return make_arm()[0]


@pytest.fixture
def rng():
    return np.random.default_rng(20261214)
