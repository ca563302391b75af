"""``controller_tick: fused``: the paper's controller as one system running the stages'
steps, equal to the stage Diagram sample by sample; what it has no step for, refused."""

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator

from rmfc import MakeRmfcDiagram, Scenario
from rmfc.diagrams.signal_log import LoggedSignals
from rmfc.scenario import ScenarioError
from rmfc.systems.stages.force_convergent_estimator import ForceConvergent, ForceConvergentEstimator

#: The paper's path at the fastest timing the Stanford arm's joint-speed check accepts,
#: with a short settle: 2.5 s simulated.
SHORT = {"trajectory.segment_time": 0.6, "trajectory.transition_time": 0.1, "trajectory.settle_time": 0.1}


def _run(scenario):
    """(signals logged every dS, the plant's state logged every dS) of a whole run."""
    diagram = MakeRmfcDiagram(scenario)
    simulator = Simulator(diagram)
    simulator.AdvanceTo(2.5)
    context = simulator.get_context()
    _, signals = LoggedSignals(diagram, context)
    return signals, diagram.GetSubsystemByName("state_log").FindLog(context).data()


@pytest.mark.parametrize("mass", [0.0, 8.0])
def test_the_fused_tick_commands_the_stage_diagrams_torques_sample_by_sample(mass):
    scenario = Scenario().with_(**SHORT, **{"payload.mass": mass})
    stages, stages_state = _run(scenario)
    fused, fused_state = _run(scenario.with_(controller_tick="fused"))
    assert stages["actuation"].shape == (6, 2501)
    np.testing.assert_allclose(fused["actuation"], stages["actuation"], rtol=1e-12, atol=0)
    for name in ("F_S_desired", "F_S_observed", "F_S_applied"):  # the logged wrenches too
        np.testing.assert_allclose(fused[name], stages[name], rtol=1e-12, atol=0, err_msg=name)
    # Between the logged samples, every torque the plant applied shows in its state.
    np.testing.assert_allclose(fused_state, stages_state, rtol=1e-12, atol=0)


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
    ({"controller.estimator": "!LoadMatched {}"}, None,
     "blocks['estimator'] (rmfc.systems.robust.load_matched_estimator.LoadMatchedEstimator)"),
    ({"controller.servo": "!Pid {}"}, None, "blocks['servo'] (rmfc.systems.robust.mass_centre_pid_servo."),
    ({"controller.null_space": "!SimpleNullSpace {}"}, None, "blocks['null_space'] ("),
    ({}, {"estimator": _leaky}, "blocks['estimator'] (test_fused_tick._Leaky)"),
    ({"controller": "!Osc {}"}, None, "controller !Osc"),
    ({"payload.source": "online"}, None, "payload_estimator (rmfc.systems.extensions.online_payload_estimator."),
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
