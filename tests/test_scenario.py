"""Scenario loading: strict YAML, the shipped paper.yaml, one-line errors."""

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from rmfc.scenario import Scenario, ScenarioError, load_scenario, set_point_poses, validate

REPO = Path(__file__).resolve().parents[1]
PAPER_YAML = REPO / "scenarios" / "paper.yaml"
SEED_POSC3 = [[0, 1, 0, 30], [-0.8, 0, -0.6, -10], [-0.6, 0, -0.8, 4]]


def test_shipped_paper_yaml_is_the_builtin_default():
    assert load_scenario(PAPER_YAML) == Scenario()


def test_paper_set_points_are_rotations_in_metres():
    poses = set_point_poses(Scenario())
    np.testing.assert_allclose(poses[0].translation(), np.array([30, 10, 2]) * 0.0254, rtol=1e-15)
    for X in poses:
        R = X.rotation().matrix()
        np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-15)
        np.testing.assert_allclose(np.linalg.det(R), 1.0, rtol=1e-15)


def _write(tmp_path, text):
    path = tmp_path / "s.yaml"
    path.write_text(text)
    return path


def test_unknown_key_is_an_error_naming_the_file_and_key(tmp_path):
    path = _write(tmp_path, "controller:\n  wm: 10\n")
    with pytest.raises(ScenarioError, match=r"s\.yaml.*wm"):
        load_scenario(path)


def test_wrong_type_is_an_error(tmp_path):
    path = _write(tmp_path, "controller:\n  N: two\n")
    with pytest.raises(ScenarioError, match=r"s\.yaml"):
        load_scenario(path)


def test_seed_posc3_is_refused_naming_the_set_point():
    scenario = Scenario()
    scenario.trajectory.set_points[2].rows = SEED_POSC3
    with pytest.raises(ScenarioError, match=r"set_points\[2\] \(POSC3\): rotation is not a rotation .*det = -0\.28"):
        validate(scenario)


@pytest.mark.parametrize(
    "overrides, message",
    [
        ({"controller.N": 3}, r"controller\.N: must be in 1\.\.2"),
        ({"controller.wn": 0.0}, r"controller\.wn: must be > 0"),
        ({"controller.servo_period": 0.0025}, r"servo_period.*not a multiple"),
        ({"payload.mass": -1.0}, r"payload\.mass"),
        ({"trajectory.segment_time": 0.3}, r"shorter than twice the transition time"),
        ({"sensor.model": "magic"}, r"sensor\.model"),
    ],
)
def test_invalid_values_are_refused(overrides, message):
    with pytest.raises(ScenarioError, match=message):
        validate(Scenario().with_(**overrides))


def test_with_never_mutates_the_callers_scenario():
    base = Scenario()
    changed = base.with_(**{"controller.N": 1, "payload.mass": 8.0})
    assert (base.controller.N, base.payload.mass) == (2, 0.0)
    assert (changed.controller.N, changed.payload.mass) == (1, 8.0)
