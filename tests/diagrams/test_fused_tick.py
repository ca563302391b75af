"""``controller_tick: fused``: each controller kind as one system running its blocks'
steps, equal to its stage Diagram sample by sample; what it has no step for, refused."""

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.controllers import InverseDynamicsController

from rmfc import MakeRmfcDiagram, Scenario, load_scenario
from rmfc.contact_task import ContactPlan
from rmfc.diagrams.controller_ports import MakeControllerModel
from rmfc.diagrams.rmfc_diagram import MakeController
from rmfc.diagrams.signal_log import LoggedSignals
from rmfc.scenario import ScenarioError, set_point_pose
from rmfc.systems.baselines.joint_reference_ik import JointInverseDynamicsStep, JointReferenceIK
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


def _assert_fused_equals_stages(scenario, duration=2.5) -> dict:
    """The fused tick's torques, every other logged signal (the wrenches, a force task's)
    and the plant's state equal the stage Diagram's, sample by sample, to 1e-12 relative;
    returns the stage Diagram's signals."""
    stages, stages_state = _run(scenario, duration)
    fused, fused_state = _run(scenario.with_(controller_tick="fused"), duration)
    samples = round(duration / scenario.sensor.period) + 1
    assert stages["actuation"].shape[1] == samples
    assert fused.keys() == stages.keys()
    # atol 0: the fused tick runs the same steps on the same numbers in the same order, so
    # even a value that crosses zero needs no absolute floor (the runs agree bit for bit).
    for name in stages:
        np.testing.assert_allclose(fused[name], stages[name], rtol=1e-12, atol=0, err_msg=name)
    # Between the logged samples, every torque the plant applied shows in its state.
    np.testing.assert_allclose(fused_state, stages_state, rtol=1e-12, atol=0)
    return stages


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


@pytest.mark.parametrize("blocks", [{}, {"contact.stiffness_estimate": "!OnTouch {}", "contact.integral": "!ForceIntegral {}"}])
def test_the_fused_tick_runs_the_force_task_of_the_contact_scenario(blocks):
    """contact.yaml (!Pid, !CappedZeta, the force task with its stiff-face blocks), and with
    k̂ on touch and the force integral: to 0.5 s past the planned touch, past k̂'s 0.2 s."""
    scenario = load_scenario("contact").with_(**blocks)
    touch = ContactPlan(scenario.contact, set_point_pose(scenario, 0)).nominal_contact_time
    stages = _assert_fused_equals_stages(scenario, round(touch + 0.5, 1))
    assert np.linalg.norm(stages["f_W_contact"], axis=0).max() > 1.0


@pytest.mark.parametrize("mass", [0.0, 8.0])
@pytest.mark.parametrize("kind", ["osc", "jt_gravity", "joint_inverse_dynamics"])
def test_the_fused_tick_runs_each_baseline_as_its_stage_diagram(kind, mass):
    """A baseline's fused form (``FusedBaselineTick``: the servo sampler's state and the
    baseline's step; for joint_inverse_dynamics the IK's and the arithmetic of Drake's
    InverseDynamicsController, ki = 0) on the paper's path."""
    _assert_fused_equals_stages(load_scenario("paper").with_(**SHORT, **{"payload.mass": mass, "controller.kind": kind}))


@pytest.mark.parametrize("controller, overrides", [
    ("!Osc {p_SC: [0, 0, 0.2], wn: 50.0}", {}),  # the hybrid OSC: z, closed on F_o
    ("!JtGravity {p_SC: [0, 0, 0.2], wn: 50.0}", {"contact.push_depth": 0.005}),  # the push: F_o for the guard
])
def test_the_fused_tick_runs_the_contact_baselines_as_their_stage_diagrams(controller, overrides):
    """The baselines of scenarios/sweeps/contact.yaml on contact.yaml, to 0.5 s past the
    planned touch: the probe presses the face with more than 1 N."""
    scenario = load_scenario("contact").with_(controller=controller, **overrides)
    touch = ContactPlan(scenario.contact, set_point_pose(scenario, 0)).nominal_contact_time
    stages = _assert_fused_equals_stages(scenario, round(touch + 0.5, 1))
    assert np.linalg.norm(stages["f_W_contact"], axis=0).max() > 1.0


def _ports(diagram) -> tuple:
    return ([diagram.get_input_port(i).get_name() for i in range(diagram.num_input_ports())],
            [diagram.get_output_port(i).get_name() for i in range(diagram.num_output_ports())])


@pytest.mark.parametrize("kind", ["rmfc", "osc", "jt_gravity", "joint_inverse_dynamics"])
def test_the_default_is_the_stage_diagram_and_fused_is_one_system_with_its_ports(kind):
    scenario = Scenario().with_(**{"controller.kind": kind})
    assert scenario.controller_tick == "stages"
    stages, fused = MakeController(scenario), MakeController(scenario.with_(controller_tick="fused"))
    assert stages.HasSubsystemNamed("servo_encoders") and not stages.HasSubsystemNamed("fused_tick")
    names = {system.get_name() for system in fused.GetSystems()}
    assert {name for name in names if not name.startswith("unused_")} == {"fused_tick"}
    assert _ports(fused) == _ports(stages) and fused.reads == stages.reads


def test_the_joint_inverse_dynamics_step_is_drakes_controller_bit_for_bit(rng):
    """At random states and references of the 8 kg model: the PID law with ki = 0 summed
    in its order, then the plant's inverse dynamics with its gravity."""
    model = MakeControllerModel(Scenario().with_(**{"payload.mass": 8.0}))
    plant = model.arm.plant
    n, wn = plant.num_positions(), 10.0
    kp, kd = [wn**2] * n, [2 * wn] * n
    drake = InverseDynamicsController(plant, kp, [0.0] * n, kd, True)
    step = JointInverseDynamicsStep(JointReferenceIK(plant, model.arm.control_point, model.q0, 2e-3).step, plant, kp, kd)
    context, plant_context = drake.CreateDefaultContext(), plant.CreateDefaultContext()
    for _ in range(20):
        x, x_d, a_d = rng.normal(size=2 * n), rng.normal(size=2 * n), rng.normal(size=n)
        drake.get_input_port_estimated_state().FixValue(context, x)
        drake.get_input_port_desired_state().FixValue(context, x_d)
        drake.get_input_port_desired_acceleration().FixValue(context, a_d)
        tau = step(plant_context, x, np.concatenate([x_d, a_d]))
        # rtol = atol = 0: the same operations on the same numbers, in the same order.
        np.testing.assert_allclose(tau, drake.get_output_port_control().Eval(context), rtol=0, atol=0)


class _Leaky(ForceConvergentEstimator):
    """A user's estimator: a subclass of the paper's, with a step of its own."""

    def _compare_add(self, context, discrete_state):
        super()._compare_add(context, discrete_state)
        discrete_state.set_value(0.99 * discrete_state.value())


def _leaky(a):
    return _Leaky(a.controller.servo_period, a.sensor_period, a.controller.N, a.initial_F_S_gravity,
                  compute_offset=a.compute_offset)


def test_fused_refuses_in_one_line_naming_a_block_it_has_no_step_for():
    scenario = Scenario().with_(controller_tick="fused")
    blocks = {"estimator": _leaky}
    with pytest.raises(ScenarioError) as error:
        MakeRmfcDiagram(scenario, blocks=blocks)
    message = str(error.value)
    assert message.startswith("controller_tick: fused: ") and "blocks['estimator'] (test_fused_tick._Leaky)" in message
    assert "\n" not in message and message.endswith("use controller_tick: stages"), message
    MakeRmfcDiagram(scenario.with_(controller_tick="stages"), blocks=blocks)  # the stages run it


def test_fused_runs_the_paper_blocks_given_as_blocks_too():
    """A factory that returns the paper's own block, with its parameters, has its step."""
    gain = 0.5
    blocks = {"estimator": lambda a: ForceConvergent(add_gain=gain).build(a)}
    fused = MakeRmfcDiagram(Scenario().with_(controller_tick="fused"), blocks=blocks)
    assert fused.GetSubsystemByName("controller").GetSubsystemByName("fused_tick").tick.compare_add.gain == gain
