"""The station and the controllers as separate Diagrams, and blocks swapped from a script."""

import importlib.util
import re
import subprocess
import sys

import numpy as np
import pytest
from pydrake.systems.framework import LeafSystem, PortDataType

from rmfc import MakeArmStation, MakeRmfcController, MakeRmfcDiagram, MakeTrajectorySource, Scenario, metrics, simulate
from rmfc.diagrams import BlockError, MakeController, StagePorts
from rmfc.diagrams.controller_ports import CONTROLLER_INPUTS, REPORT_INPUTS, ReadsReports
from rmfc.controller_config import DelayTolerant, ForceConvergent
from rmfc.diagrams.blocks import ForceTaskFactory
from rmfc.scenario import CONTROLLER_KINDS, load_scenario

from helpers import REPO, state_log
G = 9.81
HAND = 0.5  # kg


def _load_example(name: str):
    spec = importlib.util.spec_from_file_location(name, REPO / "examples" / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _ports(system, kind: str) -> dict:
    count = system.num_input_ports() if kind == "input" else system.num_output_ports()
    get = system.get_input_port if kind == "input" else system.get_output_port
    return {
        get(i).get_name(): get(i).size() if get(i).get_data_type() == PortDataType.kVectorValued else "abstract"
        for i in range(count)
    }


def test_station_starts_at_rest_at_the_first_set_point_reading_the_loads_weight():
    scenario = Scenario().with_(**{"payload.mass": 3.0})
    dut = MakeArmStation(scenario)
    assert dut.get_name() == "station"
    context = dut.CreateDefaultContext()
    dut.GetInputPort("actuation").FixValue(context, np.zeros(6))
    x = dut.GetOutputPort("state").Eval(context)
    np.testing.assert_allclose(dut.GetOutputPort("estimated_state").Eval(context), x, atol=0)
    np.testing.assert_allclose(x[6:], 0, atol=0)
    plant = dut.GetSubsystemByName("plant")
    X_WC = plant.GetFrameByName("control_point").CalcPoseInWorld(plant.GetMyContextFromRoot(context))
    np.testing.assert_allclose(X_WC.translation(), np.array([30, 10, 2]) * 0.0254, atol=1e-12)
    F = dut.GetOutputPort("wrist_wrench").Eval(context)
    np.testing.assert_allclose(np.linalg.norm(F[3:]), (3.0 + HAND) * G, rtol=1e-12)


def test_station_clamps_the_actuation_to_the_torque_limits():
    dut = MakeArmStation(Scenario().with_(**{"plant.torque_limits": [50.0] * 6}))
    context = dut.CreateDefaultContext()
    dut.GetInputPort("actuation").FixValue(context, [80.0, -80.0, 10.0, 0.0, 60.0, -5.0])
    np.testing.assert_allclose(
        dut.GetOutputPort("actuation_applied").Eval(context), [50.0, -50.0, 10.0, 0.0, 50.0, -5.0], atol=0
    )


def test_trajectory_source_gives_the_three_desired_motion_outputs():
    dut = MakeTrajectorySource(Scenario())
    assert _ports(dut, "output") == {"X_WC_desired": "abstract", "V_WC_desired": 6, "A_WC_desired": 6}
    X = dut.GetOutputPort("X_WC_desired").Eval(dut.CreateDefaultContext())
    np.testing.assert_allclose(X.translation(), np.array([30, 10, 2]) * 0.0254, atol=1e-15)


@pytest.mark.parametrize("kind", sorted(CONTROLLER_KINDS))
def test_every_controller_has_the_same_ports(kind):
    dut = MakeController(Scenario().with_(**{"controller.kind": kind}))
    expected = {"estimated_state": 12, "wrist_wrench": 6, "X_WC_desired": "abstract", "V_WC_desired": 6, "A_WC_desired": 6,
                "actuation_reported": 6, "state_time": 1, "wrench_time": 1, "force_command": 2}
    assert _ports(dut, "input") == expected
    assert list(_ports(dut, "input")) == list(CONTROLLER_INPUTS)
    assert _ports(dut, "output")["actuation"] == 6


def test_rmfc_controller_has_every_stage_as_a_named_subsystem():
    dut = MakeRmfcController(Scenario())
    names = {system.get_name() for system in dut.GetSystems()}
    assert set(StagePorts(6)) <= names
    assert dut.get_name() == "rmfc_controller"


def test_controller_holds_the_load_it_believes_in_not_the_true_one():
    # 3 kg configured as 1.5 kg: F_aw(0) = F_gw of 0.5 + 1.5 kg.
    scenario = Scenario().with_(**{"payload.mass": 3.0, "controller.load_error.mass_factor": 0.5})
    dut = MakeRmfcController(scenario)
    F_aw = dut.GetOutputPort("F_S_applied").Eval(dut.CreateDefaultContext())
    np.testing.assert_allclose(np.linalg.norm(F_aw[3:]), (1.5 + HAND) * G, rtol=1e-12)


def test_hand_wiring_gives_the_same_state_as_MakeRmfcDiagram():
    scenario = Scenario().with_(**{"payload.mass": 8.0})
    by_hand = state_log(_load_example("station_and_controller").build(scenario), 0.4)
    built = state_log(MakeRmfcDiagram(scenario), 0.4)
    assert by_hand.shape == built.shape
    np.testing.assert_allclose(by_hand, built, rtol=0, atol=1e-9)


def test_a_swapped_block_that_equals_the_builtin_gives_the_same_state_and_is_named():
    scenario = Scenario().with_(**{"payload.mass": 8.0})
    blocks = {"estimator": ForceConvergent().build}
    swapped = state_log(MakeRmfcDiagram(scenario, blocks=blocks), 0.3)
    builtin = state_log(MakeRmfcDiagram(scenario), 0.3)
    np.testing.assert_allclose(swapped, builtin, rtol=0, atol=0)


def test_metrics_name_the_block_in_each_slot_and_label_the_swap():
    scenario = Scenario().with_(**{"payload.mass": 8.0})
    example = _load_example("custom_estimator")
    m = metrics(simulate(scenario, duration=0.05, blocks={"estimator": example.HalfStepEstimator}))
    assert m["blocks"]["estimator"] == "custom_estimator.HalfStepEstimator"
    assert m["blocks"]["servo"] == "rmfc.systems.stages.mass_centre_servo.MassCentreServo"
    assert m["controller"] == "rmfc[estimator=custom_estimator.HalfStepEstimator]"
    builtin = metrics(simulate(scenario, duration=0.05))
    assert builtin["controller"] == "rmfc"
    assert builtin["blocks"]["estimator"] == "rmfc.systems.stages.force_convergent_estimator.ForceConvergentEstimator"


def _servo_with(port_name: str, size: int, extra_input=None):
    """A servo factory whose block declares its output ``port_name`` of ``size``, and
    the input ``extra_input`` (name, size) beside the slot's."""

    class BadServo(LeafSystem):
        def __init__(self):
            super().__init__()
            for name, n in (("X_me", 6), ("Xdot_me", 6), ("Xddot_md", 6), *([extra_input] if extra_input else [])):
                self.DeclareVectorInputPort(name, n)
            self.DeclareVectorOutputPort(port_name, size, lambda c, o: o.SetFromVector(np.zeros(size)))

    return lambda args: BadServo()


@pytest.mark.parametrize(
    "blocks, message",
    [
        ({"servo": _servo_with("F_desired", 6)}, r"blocks\['servo'\] \(.*BadServo\): no output port 'F_S_desired' \(it has: F_desired\)"),
        ({"servo": _servo_with("F_S_desired", 3)}, r"blocks\['servo'\] \(.*BadServo\): output port 'F_S_desired' has size 3, needs size 6"),
        ({"serv": _servo_with("F_S_desired", 6)}, r"blocks\['serv'\]: no such slot \(slots: mass_centre_error, servo, "),
        ({"servo": _servo_with("F_S_desired", 6, ("gain", 1))},
         r"blocks\['servo'\] \(.*BadServo\): input port 'gain' is not one of its slot's \(X_me, Xdot_me, Xddot_md, load_mass_com\)"),
        ({"servo": _servo_with("F_S_desired", 6, ("load_mass_com", 3))},
         r"blocks\['servo'\] \(.*BadServo\): input port 'load_mass_com' has size 3, needs size 4"),
        ({"servo": lambda args: 42}, r"blocks\['servo'\]: the factory returned int, not a pydrake System"),
    ],
)
def test_a_block_with_a_missing_or_missized_port_is_refused_at_build_time(blocks, message):
    with pytest.raises(BlockError, match=message):
        MakeRmfcController(Scenario(), blocks)


def test_a_force_task_block_is_refused_without_a_contact_task():
    surface = load_scenario("contact").contact
    with pytest.raises(BlockError, match=r"blocks\['force_task'\] \(.*HybridForceTask\): needs contact: !Surface"):
        MakeRmfcController(Scenario(), {"force_task": ForceTaskFactory(surface)})


class _GravityWithoutLoad(LeafSystem):
    """A gravity model without the slot's optional ``load_mass_com``."""

    def __init__(self, n: int):
        super().__init__()
        self.DeclareVectorInputPort("estimated_state", 2 * n)
        self.DeclareVectorOutputPort("F_S_gravity", 6, lambda c, o: o.SetFromVector(np.zeros(6)))


@pytest.mark.parametrize("keys, why", [
    ({"controller.tare": "!Weigh {}"}, "controller.tare !Weigh"),
    ({"payload.source": "online", "payload.mass": 3.0}, "payload.source online"),
])
def test_a_weighed_or_estimated_load_is_refused_by_a_gravity_model_that_cannot_take_it(keys, why):
    """The gravity model's slot declares ``load_mass_com`` as an input it must have once
    something provides the load: the wiring refuses it, naming who provides it."""
    blocks = {"wrist_gravity": lambda a: _GravityWithoutLoad(a.plant.num_velocities())}
    with pytest.raises(BlockError, match=rf"blocks\['wrist_gravity'\] \(.*_GravityWithoutLoad\): {why} feeds its "
                                         r"'load_mass_com', which it lacks"):
        MakeRmfcController(Scenario().with_(**keys), blocks)


def test_blocks_are_refused_for_a_baseline():
    with pytest.raises(BlockError, match="only the rmfc controller"):
        MakeController(Scenario().with_(**{"controller.kind": "osc"}), {"servo": _servo_with("F_S_desired", 6)})


def test_custom_estimator_example_prints_both_runs(tmp_path):
    result = subprocess.run(
        [sys.executable, str(REPO / "examples" / "custom_estimator.py"), "0.5"],
        cwd=tmp_path, capture_output=True, text=True,
    )
    assert result.returncode == 0, result.stderr
    runs = re.findall(r"^(\S+): peak (\S+) mm, final (\S+) mm, estimator (\S+)$", result.stdout, re.MULTILINE)
    assert [(r[0], r[3]) for r in runs] == [
        ("rmfc", "rmfc.systems.stages.force_convergent_estimator.ForceConvergentEstimator"),
        ("rmfc[estimator=__main__.HalfStepEstimator]", "__main__.HalfStepEstimator"),
    ]
    # References: this script at 0.5 s on the committed code (8 kg, peak norms in mm).
    np.testing.assert_allclose([float(r[1]) for r in runs], [0.5228, 1.1214], rtol=0.10)


@pytest.mark.parametrize("estimator, reads", [(ForceConvergent(), False), (DelayTolerant(), True)])
def test_the_station_reports_applied_torques_and_stamps_only_to_a_controller_that_reads_them(estimator, reads):
    scenario = Scenario().with_(**{"controller.estimator": estimator})
    assert ReadsReports(MakeController(scenario)) == reads
    station = MakeRmfcDiagram(scenario).GetSubsystemByName("station")
    assert all(station.HasOutputPort(name) == reads for name in REPORT_INPUTS)


class _HalfInFlight(LeafSystem):
    """An estimator with the slot's ports and F_S_reported, but not sensor_share."""

    def __init__(self):
        super().__init__()
        for name in ("F_S_desired", "F_S_measured", "F_S_gravity", "F_S_reported"):
            self.DeclareVectorInputPort(name, 6)
        for name in ("F_S_applied", "F_S_observed"):
            self.DeclareVectorOutputPort(name, 6, lambda c, o: o.SetFromVector(np.zeros(6)))


def test_a_block_with_half_of_a_port_pair_is_refused_naming_both():
    with pytest.raises(BlockError, match=r"blocks\['estimator'\] \(.*_HalfInFlight\): has F_S_reported but not "
                                         r"sensor_share: the slot's ports F_S_reported, sensor_share come together"):
        MakeRmfcController(Scenario(), {"estimator": lambda args: _HalfInFlight()})
