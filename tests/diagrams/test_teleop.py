"""Teleoperation: the arm follows the pose sliders, and a target out of reach is held."""

import re

import numpy as np
import pytest
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.systems.analysis import Simulator

from rmfc.app.cli import main
from rmfc.app.teleop import run_teleop
from rmfc.app.viewer import start_meshcat
from rmfc.diagrams.controller_ports import MakeControllerModel
from rmfc.diagrams.rmfc_controller import FusedRefused
from rmfc.diagrams.teleop import MakeTeleopDiagram
from rmfc.scenario import load_scenario, set_point_pose
from rmfc.systems.teleop.reachable_target import ReachableTarget
from rmfc.systems.teleop.teleop_panel import ERROR_SLIDER, HELD_BUTTON


@pytest.fixture(scope="module")
def meshcat():
    return start_meshcat(0, quiet=True)


def _teleop(meshcat, name):
    diagram = MakeTeleopDiagram(load_scenario(name), meshcat)
    simulator = Simulator(diagram)
    simulator.Initialize()
    plant = diagram.GetSubsystemByName("station").GetSubsystemByName("plant")
    return diagram, simulator, plant


def _X_WC(diagram, simulator, plant) -> RigidTransform:
    context = plant.GetMyContextFromRoot(simulator.get_context())
    return plant.GetFrameByName("control_point").CalcPoseInWorld(context)


def _move(meshcat, **steps):
    for name, step in steps.items():
        meshcat.SetSliderValue(name, meshcat.GetSliderValue(name) + step)


def _slider_pose(meshcat) -> RigidTransform:
    value = {name: meshcat.GetSliderValue(name) for name in ("roll", "pitch", "yaw", "x", "y", "z")}
    return RigidTransform(RollPitchYaw(value["roll"], value["pitch"], value["yaw"]), [value["x"], value["y"], value["z"]])


@pytest.mark.slow
def test_the_arm_reaches_the_slider_target_within_a_millimetre(meshcat):
    diagram, simulator, plant = _teleop(meshcat, "paper_8kg")
    _move(meshcat, x=0.05, z=-0.03, yaw=0.2)  # as a user drags the sliders
    target = _slider_pose(meshcat)
    simulator.AdvanceTo(4.0)
    X_WC = _X_WC(diagram, simulator, plant)
    assert np.linalg.norm(X_WC.translation() - target.translation()) < 1e-3
    angle = (target.rotation().inverse() @ X_WC.rotation()).ToAngleAxis().angle()
    assert angle < np.radians(0.1)
    np.testing.assert_allclose(meshcat.GetSliderValue(ERROR_SLIDER), 0.0, atol=0.05)  # mm, as the page shows
    assert diagram.GetOutputPort("target_held").Eval(simulator.get_context())[0] == 0


def test_a_target_out_of_reach_is_held_at_the_last_reachable_one_and_the_page_says_so(meshcat):
    diagram, simulator, plant = _teleop(meshcat, "paper_8kg")
    context = simulator.get_context()
    start = diagram.GetOutputPort("X_WC_desired").Eval(context)
    _move(meshcat, x=0.5, z=0.5)  # 70 cm away: beyond the arm's reach
    simulator.AdvanceTo(0.3)
    assert diagram.GetOutputPort("target_held").Eval(context)[0] == 1
    assert diagram.GetOutputPort("X_WC_desired").Eval(context).IsExactlyEqualTo(start)
    assert HELD_BUTTON in meshcat.GetButtonNames()
    _move(meshcat, x=-0.5 + 0.02, z=-0.5)  # back within reach: 2 cm from the start
    simulator.AdvanceTo(0.6)
    assert diagram.GetOutputPort("target_held").Eval(context)[0] == 0
    assert HELD_BUTTON not in meshcat.GetButtonNames()
    goal = diagram.GetSubsystemByName("target").GetMyContextFromRoot(context).get_abstract_state(0).get_value()
    assert goal.IsNearlyEqualTo(_slider_pose(meshcat), 1e-12)  # the sliders' pose, now the goal
    assert 0.01 < np.linalg.norm(goal.translation() - start.translation()) < 0.03


@pytest.mark.parametrize("name", ["paper", "panda", "ur5", "iiwa_like"])
def test_teleop_builds_and_runs_on_every_shipped_arm(meshcat, name):
    diagram, simulator, plant = _teleop(meshcat, name)
    start = _X_WC(diagram, simulator, plant)
    simulator.AdvanceTo(0.1)
    assert np.linalg.norm(_X_WC(diagram, simulator, plant).translation() - start.translation()) < 0.01


def test_the_set_point_approaches_a_step_smoothly_and_settles_on_the_goal():
    scenario = load_scenario("paper_8kg")
    model = MakeControllerModel(scenario)
    X0 = set_point_pose(scenario, 0)
    dut = ReachableTarget(model.arm.plant, model.arm.control_point, model.q0, X0, 1e-3, 0.02)
    simulator = Simulator(dut)
    context = simulator.get_mutable_context()
    goal = RigidTransform(X0.rotation(), X0.translation() + [0.04, 0.0, 0.0])
    dut.GetInputPort("X_WC_requested").FixValue(context, goal)
    accelerations = []
    for t in np.arange(1e-3, 5.0, 1e-3):
        simulator.AdvanceTo(t)
        accelerations.append(dut.GetOutputPort("A_WC_desired").Eval(context)[3])
    X = dut.GetOutputPort("X_WC_desired").Eval(context)
    # A triple pole at -4 rad/s leaves (1 + 20 + 200) e^-20 of the 4 cm step after 5 s: 2e-8 m.
    np.testing.assert_allclose(X.translation(), goal.translation(), atol=1e-7)
    assert np.max(np.abs(np.diff(accelerations))) < 0.01  # m/s^2 per ms: no step in the feedforward
    assert np.max(accelerations) > 0.1  # it did move


@pytest.mark.parametrize("given, tick", [([], "fused"), (["--set", "controller_tick=stages"], "stages")])
def test_rmfc_teleop_runs_for_a_given_time_and_exits_0_on_the_fused_tick_unless_set(capsys, given, tick):
    """A real-time command: the fused tick by default, as ``rmfc control``."""
    assert main(["teleop", "paper_8kg", "--port", "0", "--duration", "0.1", *given]) == 0
    out = capsys.readouterr().out
    assert re.search(rf"^rmfc: teleop paper_8kg at \S+ \(controller_tick {tick}\): ", out, re.MULTILINE), out
    assert "rmfc: teleop: stopped at 0.10 s" in out


def test_teleop_runs_the_stage_diagram_and_says_so_when_the_fused_tick_has_no_step(meshcat, monkeypatch):
    """A block the fused tick cannot run (here: every build refused while fused)."""
    import rmfc.app.teleop as teleop

    def refusing(scenario, meshcat):
        if scenario.controller_tick == "fused":
            raise FusedRefused("blocks['estimator'] (mine.Leaky) has no step the fused tick runs")
        return MakeTeleopDiagram(scenario, meshcat)

    monkeypatch.setattr(teleop, "MakeTeleopDiagram", refusing)
    lines = []
    run_teleop(load_scenario("paper_8kg").with_(controller_tick="fused"), meshcat, 0.05, say=lines.append)
    assert lines[0] == ("rmfc: teleop: controller_tick: fused: blocks['estimator'] (mine.Leaky) has no step the "
                        "fused tick runs: running the stage Diagram"), lines
    assert "(controller_tick stages)" in lines[1], lines


@pytest.mark.parametrize("asked, below", [(0.1, False), (1e3, True)])
def test_teleop_says_the_real_time_rate_it_reaches_and_when_it_is_below_the_rate_asked(meshcat, asked, below):
    """Every report_every wall seconds and at the end; paced at 0.1 x it reaches 0.1 x, and
    no machine runs the arm at 1000 x."""
    lines = []
    run_teleop(load_scenario("paper_8kg"), meshcat, 0.2, realtime_rate=asked, say=lines.append, report_every=0.4)
    reports = [re.fullmatch(r"rmfc: teleop: (\d+\.\d+) x real time over (the last \d+\.\d s|the whole run \(0.20 s simulated\))"
                            r"(, below the \S+ x asked for: .*)?", line) for line in lines[1:]]
    assert all(reports), lines
    assert reports[-1].group(2).startswith("the whole run")
    assert all(bool(r.group(3)) == below for r in reports), lines
    if not below:  # 2 s of wall clock: a report every 0.4 s of it, each at the pace asked
        assert len(reports) >= 4
        np.testing.assert_allclose([float(r.group(1)) for r in reports], asked, rtol=0.1)
