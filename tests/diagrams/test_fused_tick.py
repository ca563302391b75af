"""``controller_tick: fused``: the paper's controller as one system running the stages'
steps, equal to the stage Diagram sample by sample; what it has no step for, refused."""

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator

from rmfc import MakeRmfcDiagram, Scenario, load_scenario
from rmfc.diagrams.signal_log import LoggedSignals
from rmfc.scenario import ScenarioError
from rmfc.systems.extensions.null_space_posture import SimpleNullSpace
from rmfc.systems.stages.force_convergent_estimator import ForceConvergent, ForceConvergentEstimator

#: The paper's path at the fastest timing the Stanford arm's joint-speed check accepts,
#: with a short settle: 2.5 s simulated.
SHORT = {"trajectory.segment_time": 0.6, "trajectory.transition_time": 0.1, "trajectory.settle_time": 0.1}


def _run(scenario, duration=2.5):
    """(signals logged every dS, the plant's state logged every dS) of a run of ``duration`` s."""
    diagram = MakeRmfcDiagram(scenario)
    simulator = Simulator(diagram)
    simulator.AdvanceTo(duration)
    context = simulator.get_context()
    _, signals = LoggedSignals(diagram, context)
    return signals, diagram.GetSubsystemByName("state_log").FindLog(context).data()


def _assert_fused_equals_stages(scenario, duration=2.5):
    """The fused tick's torques, logged wrenches and the plant's state equal the stage
    Diagram's, sample by sample, to 1e-12 relative."""
    stages, stages_state = _run(scenario, duration)
    fused, fused_state = _run(scenario.with_(controller_tick="fused"), duration)
    samples = round(duration / scenario.sensor.period) + 1
    assert stages["actuation"].shape[1] == samples
    np.testing.assert_allclose(fused["actuation"], stages["actuation"], rtol=1e-12, atol=0)
    for name in ("F_S_desired", "F_S_observed", "F_S_applied"):  # the logged wrenches too
        np.testing.assert_allclose(fused[name], stages[name], rtol=1e-12, atol=0, err_msg=name)
    # Between the logged samples, every torque the plant applied shows in its state.
    np.testing.assert_allclose(fused_state, stages_state, rtol=1e-12, atol=0)


@pytest.mark.parametrize("mass", [0.0, 8.0])
@pytest.mark.parametrize("blocks", [
    {},
    {"controller.servo": "!Pid {}"},
    {"controller.estimator": "!LoadMatched {skip_stale: true}"},
    {"controller.estimator": "!DelayTolerant {}"},
])
def test_the_fused_tick_commands_the_stage_diagrams_torques_sample_by_sample(mass, blocks):
    _assert_fused_equals_stages(Scenario().with_(**SHORT, **{"payload.mass": mass}, **blocks))


@pytest.mark.parametrize("blocks", [
    {"controller.servo": "!Pid {damping: !CappedZeta {}, integral_scaling: payload_share}"},
    {"controller.servo": "!Pd {damping: !UnitDamping {}}", "controller.estimator": "!LoadMatched {}"},
    {"controller.tare": "!AtRest {}"},
    {"controller.tare": "!Weigh {}", "controller.estimator": "!LoadMatched {}"},
    {"controller.tare": "!Weigh {}", "controller.servo": "!Pid {integral_scaling: payload_share}"},
    {"controller.tare": "!AtRest {samples: 20}", "controller.estimator": "!DelayTolerant {}"},
    {"payload.source": "online"},
])
def test_the_fused_tick_runs_every_block_of_the_robust_variant_as_the_stage_diagram(blocks):
    """The other kinds and the optional blocks, on the paper's path at 8 kg."""
    _assert_fused_equals_stages(Scenario().with_(**SHORT, **{"payload.mass": 8.0}, **blocks))


@pytest.mark.parametrize("mass, blocks", [
    (0.0, {"controller.estimator": "!Feedforward {}"}),
    (8.0, {"controller.estimator": "!NoEstimator {}", "controller.tare": "!Weigh {}"}),
])
def test_the_fused_tick_runs_the_open_loop_ablations_as_the_stage_diagram(mass, blocks):
    """F_aw of F_mw and F_gw, no state: over the first move (1.2 s), as the every-kind runs."""
    _assert_fused_equals_stages(Scenario().with_(**SHORT, **{"payload.mass": mass}, **blocks), 1.2)


def test_the_fused_tick_runs_the_robust_variant_of_its_scenario():
    """robust.yaml: !Pid (its F_mw follows the weighed mass), !LoadMatched {skip_stale},
    !Weigh, over its first move (1.2 s)."""
    _assert_fused_equals_stages(load_scenario("robust"), 1.2)


def test_the_fused_tick_runs_the_real_arm_loop_of_the_panda_scenario():
    """panda.yaml: the delay-tolerant compare-add, its aligner and in-flight model, and
    the simple null-space term, on seven joints (the first 0.8 s of its path)."""
    scenario = load_scenario("panda")
    assert isinstance(scenario.controller.null_space, SimpleNullSpace)
    _assert_fused_equals_stages(scenario, 0.8)


def test_the_fused_tick_adds_the_dynamically_consistent_null_space_term():
    _assert_fused_equals_stages(load_scenario("panda").with_(**{"controller.null_space": "!DynamicNullSpace {}"}), 0.4)


def test_the_fused_tick_runs_the_force_task_of_the_contact_scenario():
    """contact.yaml (!Pid, !CappedZeta, the force task): the probe touches the face at
    1.1 s, and the force loop presses it to 1.6 s."""
    _assert_fused_equals_stages(load_scenario("contact"), 1.6)


def test_the_default_is_the_stage_diagram_and_fused_is_one_system():
    assert Scenario().controller_tick == "stages"
    stages = MakeRmfcDiagram(Scenario()).GetSubsystemByName("controller")
    fused = MakeRmfcDiagram(Scenario().with_(controller_tick="fused")).GetSubsystemByName("controller")
    assert stages.HasSubsystemNamed("estimator") and not stages.HasSubsystemNamed("fused_tick")
    names = {system.get_name() for system in fused.GetSystems()}
    assert {name for name in names if not name.startswith("unused_")} == {"fused_tick"}


class _Leaky(ForceConvergentEstimator):
    """A user's estimator: a subclass of the paper's, with a step of its own."""

    def _compare_add(self, context, discrete_state):
        super()._compare_add(context, discrete_state)
        discrete_state.set_value(0.99 * discrete_state.value())


def _leaky(a):
    return _Leaky(a.controller.servo_period, a.sensor_period, a.controller.N, a.initial_F_S_gravity,
                  compute_offset=a.compute_offset)


@pytest.mark.parametrize("overrides, blocks, named", [
    ({}, {"estimator": _leaky}, "blocks['estimator'] (test_fused_tick._Leaky)"),
    ({"controller": "!Osc {}"}, None, "controller !Osc"),
])
def test_fused_refuses_in_one_line_naming_a_block_it_has_no_step_for(overrides, blocks, named):
    scenario = Scenario().with_(controller_tick="fused", **overrides)
    with pytest.raises(ScenarioError) as error:
        MakeRmfcDiagram(scenario, blocks=blocks)
    message = str(error.value)
    assert message.startswith("controller_tick: fused: ") and named in message, message
    assert "\n" not in message and message.endswith("use controller_tick: stages")
    MakeRmfcDiagram(scenario.with_(controller_tick="stages"), blocks=blocks)  # the stages run it


def test_fused_runs_the_paper_blocks_given_as_blocks_too():
    """A factory that returns the paper's own block, with its parameters, has its step."""
    gain = 0.5
    blocks = {"estimator": lambda a: ForceConvergent(add_gain=gain).build(a)}
    fused = MakeRmfcDiagram(Scenario().with_(controller_tick="fused"), blocks=blocks)
    assert fused.GetSubsystemByName("controller").GetSubsystemByName("fused_tick").tick.compare_add.gain == gain
