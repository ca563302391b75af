"""Scenario loading: strict YAML, the shipped paper.yaml, one-line errors."""

import dataclasses
import typing

import numpy as np
import pytest
from pydrake.common.yaml import yaml_load_typed

from rmfc.scenario import Scenario, ScenarioError, load_scenario, read_yaml, set_point_poses, validate
from rmfc.systems.robust.delay_tolerant_estimator import DelayTolerant
from rmfc.systems.robust.load_matched_estimator import LoadMatched
from rmfc.systems.stages.force_convergent_estimator import ForceConvergent

from helpers import REPO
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


def test_the_printed_posc3_is_refused_naming_the_set_point():
    scenario = Scenario()
    scenario.trajectory.set_points[2].rows = SEED_POSC3
    with pytest.raises(ScenarioError, match=r"set_points\[2\] \(POSC3\): rotation is not a rotation .*det = -0\.28"):
        validate(scenario)


@pytest.mark.parametrize(
    "overrides, message",
    [
        ({"controller.N": 3}, r"controller\.N: must be in 1\.\.2"),
        ({"controller.wn": 0.0}, r"controller\.wn: must be in \(0, 10000\]"),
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


@pytest.mark.parametrize(
    "text, kind",
    [
        ("controller:\n  N: 1\n", "rmfc"),  # untagged: RMFC
        ("controller: !Rmfc\n  N: 1\n", "rmfc"),
        ("controller: !Osc\n  wn: 12.0\n", "osc"),
        ("controller: !JtGravity {}\n", "jt_gravity"),
        ("controller: !JointInverseDynamics\n  servo_period: 0.004\n", "joint_inverse_dynamics"),
    ],
)
def test_the_controllers_tag_chooses_its_kind(tmp_path, text, kind):
    assert load_scenario(_write(tmp_path, text)).controller.kind == kind


@pytest.mark.parametrize(
    "text, message",
    [
        ("controller: !Osc\n  N: 2\n", r"s\.yaml: controller\.N: unknown key for Osc \(known: servo_period, wn, load_error, p_SC\)"),
        ("controller: !JtGravity\n  estimator: none\n", r"s\.yaml: controller\.estimator: unknown key for JtGravity"),
        ("controller: !Pid\n  wn: 1.0\n", r"s\.yaml: controller: !Pid is not one of !Rmfc, !Osc, !JtGravity, !JointInverseDynamics"),
        ("payload: !Osc\n  mass: 1.0\n", r"s\.yaml: payload: a tag \(!Osc\) is not allowed here"),
    ],
)
def test_a_key_of_another_controller_kind_is_a_load_time_error(tmp_path, text, message):
    with pytest.raises(ScenarioError, match=message):
        load_scenario(_write(tmp_path, text))


def test_switching_the_kind_keeps_the_shared_keys_and_refuses_rmfc_only_ones():
    osc = Scenario().with_(**{"controller.wn": 7.0, "controller.kind": "osc"})
    assert (osc.controller.kind, osc.controller.wn) == ("osc", 7.0)
    with pytest.raises(ScenarioError, match=r"override controller\.N: no such key for controller kind osc"):
        osc.with_(**{"controller.N": 1})
    with pytest.raises(ScenarioError, match=r"override controller\.kind: osc has no N \(set for rmfc\)"):
        Scenario().with_(**{"controller.N": 1, "controller.kind": "osc"})
    with pytest.raises(ScenarioError, match=r"override controller\.kind: 'pid' is not one of rmfc, osc"):
        Scenario().with_(**{"controller.kind": "pid"})


def test_a_shipped_scenario_loads_by_name_from_any_folder(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert load_scenario("paper") == Scenario()
    assert load_scenario("iiwa_like.yaml").name == "iiwa_like"
    with pytest.raises(ScenarioError, match=r"^nope: no such file, nor a shipped scenario \(chain12, .*paper"):
        load_scenario("nope")


def test_yaml_1_2_numbers_are_floats_in_a_file_and_in_an_override(tmp_path):
    loaded = load_scenario(_write(tmp_path, "controller:\n  wn: 1e1\n  servo_period: 2E-3\nname: 1e3\n"))
    assert (loaded.controller.wn, loaded.controller.servo_period, loaded.name) == (10.0, 0.002, "1e3")
    assert Scenario().with_(**{"controller.wn": read_yaml("1e1")}).controller.wn == 10.0


def test_an_override_keeps_the_kind_it_does_not_name_and_takes_a_config_as_given():
    matched = Scenario().with_(**{"controller.estimator": LoadMatched(ratio=0.2, skip_stale=True)})
    assert matched.with_(**{"controller.estimator": {"ratio": 0.3}}).controller.estimator == LoadMatched(ratio=0.3, skip_stale=True)
    assert matched.with_(**{"controller.estimator": read_yaml("!LoadMatched {}")}).controller.estimator == LoadMatched()  # afresh
    osc = Scenario().with_(controller=read_yaml("!Osc {wn: 12}"))
    assert osc.with_(**{"controller.wn": 3}).controller.kind == "osc"
    # a kind that subclasses another is a kind of its own, both ways
    tolerant = Scenario().with_(**{"controller.estimator": DelayTolerant()})
    assert type(tolerant.controller.estimator) is DelayTolerant
    assert type(tolerant.with_(**{"controller.estimator": ForceConvergent()}).controller.estimator) is ForceConvergent


@pytest.mark.parametrize("overrides, message", [
    ({"controller.N": 2.0}, "override controller.N: expected int, got 2.0"),
    ({"controller.servo": "!Pid"}, "override controller.servo: !Pid needs a mapping after it: !Pid {}"),
    ({"payload.p_SP": [0.0, "x", 0.1]}, "override payload.p_SP[1]: expected float, got 'x'"),
    ({"payload.mass": read_yaml("!Osc {}")}, "override payload.mass: a tag (!Osc) is not allowed here"),
])
def test_a_bad_override_names_its_path(overrides, message):
    with pytest.raises(ScenarioError) as e:
        Scenario().with_(**overrides)
    assert str(e.value) == message


def _sections(kind, seen):
    """Every config dataclass a scenario can hold, from ``kind`` down (Unions' members too)."""
    if dataclasses.is_dataclass(kind) and kind not in seen:
        seen.add(kind)
        for f in dataclasses.fields(kind):
            _sections(f.type, seen)
    for member in typing.get_args(kind):
        _sections(member, seen)
    return seen


@pytest.mark.parametrize("config", sorted(_sections(Scenario, set()), key=lambda c: c.__name__), ids=lambda c: c.__name__)
def test_every_float_key_of_every_section_loads_from_yaml(config):
    """Drake's loader reads a field's type from its annotation: an annotation left a string
    (``from __future__ import annotations`` in the config's module) fails on a value given."""
    floats = [f.name for f in dataclasses.fields(config) if f.type is float]
    for name in floats:
        loaded = yaml_load_typed(schema=config, data=f"{name}: 0.375")
        assert getattr(loaded, name) == 0.375
    assert all(not isinstance(f.type, str) for f in dataclasses.fields(config)), config
