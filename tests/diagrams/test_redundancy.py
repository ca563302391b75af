"""Arms with more joints than the task: serial chains only, and the null-space block."""

import numpy as np
import pytest

from rmfc.app.cli import main
from rmfc.diagrams import MakeRmfcDiagram
from rmfc.scenario import load_scenario
from rmfc.app.simulate import metrics, simulate
from rmfc.systems.extensions.null_space_posture import NullSpacePosture, SimpleNullSpace
from helpers import REPO, state_log

SCENARIOS = REPO / "scenarios"

BRANCHED = """<?xml version="1.0"?>
<robot name="branched">
  <link name="base"><inertial><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="a"><inertial><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="finger"><inertial><mass value="0.1"/><inertia ixx="0.001" iyy="0.001" izz="0.001" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="hand"><inertial><mass value="0.5"/><inertia ixx="0.001" iyy="0.001" izz="0.001" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="a"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="100" velocity="1"/></joint>
  <joint name="side" type="revolute"><parent link="base"/><child link="finger"/><axis xyz="0 1 0"/><limit lower="-3" upper="3" effort="100" velocity="1"/></joint>
  <joint name="weld" type="fixed"><parent link="a"/><child link="hand"/><origin xyz="0 0 0.5"/></joint>
</robot>
"""


def test_a_branched_model_is_refused_naming_the_joint(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "branched.urdf").write_text(BRANCHED)
    (tmp_path / "b.yaml").write_text("plant:\n  model: branched.urdf\n  initial_q: [0.0, 0.0]\n")
    assert main(["run", "b.yaml"]) == 2
    assert capsys.readouterr().err.strip() == (
        "rmfc: error: b.yaml: plant.model: not a serial chain: joint 'side' is not between the base and 'hand'"
        " (list the joints to drive in plant.actuated_joints; the others are welded)"
    )


def _run(name, **overrides):
    return metrics(simulate(load_scenario(SCENARIOS / f"{name}.yaml").with_(**{"payload.mass": 3.0, **overrides})))


@pytest.mark.slow
def test_iiwa_like_tracks_with_the_null_space_block_and_drifts_without():
    on, off = _run("iiwa_like", **{"controller.null_space": "!SimpleNullSpace {}"}), _run("iiwa_like")
    assert on["peak_error_mm"]["norm"] < 1.0 and on["final_error_mm"] < 0.1, on
    assert off["peak_error_mm"]["norm"] > 5.0, off  # the elbow's self-motion


@pytest.mark.slow
def test_a_24_joint_chain_tracks_with_the_dynamically_consistent_projector():
    run = _run("chain24", **{"controller.null_space": "!DynamicNullSpace {}"})
    assert not run["diverged"] and run["final_error_mm"] < 0.1, run


def test_the_null_space_is_a_slot_that_blocks_can_fill():
    scenario = load_scenario(SCENARIOS / "iiwa_like.yaml")
    configured = MakeRmfcDiagram(scenario.with_(**{"controller.null_space": SimpleNullSpace(stiffness=30.0)}))
    swapped = MakeRmfcDiagram(scenario, blocks={"null_space": SimpleNullSpace(stiffness=30.0).build})
    block = swapped.GetSubsystemByName("controller").GetSubsystemByName("null_space")
    assert type(block) is NullSpacePosture
    np.testing.assert_array_equal(state_log(swapped, 0.1), state_log(configured, 0.1))
