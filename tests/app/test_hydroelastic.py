"""The force task on a compliant-hydroelastic face (``contact.model: hydroelastic``): the
face an elastic foundation, the force meter reading its contact as the plant has it, the
refusal of a force that presses the probe too deep, and the closed loop pinned."""

import dataclasses
import json

import numpy as np
import pytest
from pydrake.multibody.tree import JacobianWrtVariable
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from contact_reference import SHORT
from rmfc.app import cli, cmd_run
from rmfc.app.contact import normal_force, probe_depth, sensed_normal_force
from rmfc.app.exit_codes import MISSED
from rmfc.contact_task import PHASES, face_normal, surface_pose
from rmfc.diagrams.arm_plant import AddArmPlant
from rmfc.diagrams.station import MakeArmStation
from rmfc.ik import solve_pose_ik
from rmfc.scenario import load_scenario, set_point_pose
from rmfc.systems.lcm.joint_gravity import gravity_torque

HYDROELASTIC = {"contact.model": "hydroelastic"}
#: contact_reference.SHORT, shorter still in contact (a hydroelastic step costs 13-15
#: point ones): 0.2 s ramps and a 2 cm slide.
HYDRO_SHORT = {**SHORT, "contact.ramp_time": 0.2, "contact.slide": [0.02, 0.0]}
#: The closed loop's figures, ``rmfc run contact`` with HYDROELASTIC and
#: HYDRO_SHORT, on the machine that wrote them (x86_64, Python 3.11.7,
#: drake 1.51.1); the test holds them within 10 %. On the default modulus, the shipped
#: table top's equivalent, the task holds as on the point face (docs/contact.md, Hydroelastic).
REFERENCE = {"force_rms_error_N": 0.010251, "contact_lost_ms": 10.0, "contact_lost_after_ramp_ms": 0.0}
#: The probe is a polyhedron inside the sphere: at rest its force is the sphere's within
#: 5 % (rmfc.models.contact.PROBE_SAG_PER_DEPTH).
TESSELLATION = 0.05


def _set(overrides: dict) -> list:
    """The command line's ``--set`` of ``overrides``."""
    return [arg for key, value in overrides.items() for arg in ("--set", f"{key}={value}")]


def _pi_E_over_H(config) -> float:
    """pi E / H (N/m^3), H the box's smallest half size: Drake's pressure is E d / H."""
    return np.pi * config.hydroelastic_modulus / (0.5 * min(config.size))


def foundation_force(config, x):
    """The elastic foundation's force (N) on a rigid sphere (radius R) x (m) into the face:
    (E / H) pi x^2 (R - x / 3), E / H times the cap's volume (Drake's hydro_params)."""
    return _pi_E_over_H(config) * x**2 * (config.probe_radius - x / 3)


def foundation_depth(config, force):
    """The depth (m) at which ``foundation_force`` is ``force``, for a depth up to R."""
    R, k = config.probe_radius, _pi_E_over_H(config)
    roots = np.roots([-k / 3, k * R, 0.0, -force])  # k (R x^2 - x^3 / 3) = force
    (x,) = [r.real for r in roots if abs(r.imag) < 1e-9 * R and 0 < r.real <= R]
    return x


@pytest.fixture(scope="module")
def pressed():
    """The station of the hydroelastic task, the arm at rest pressing the probe into the
    face as deep as the elastic foundation holds the commanded force, its actuators holding
    the arm's weight and pushing with that force at C: (scenario, station, simulator,
    plant) after 5 ms of it."""
    scenario = load_scenario("contact").with_(**HYDROELASTIC)
    config = scenario.contact
    station = MakeArmStation(scenario)
    plant = station.GetSubsystemByName("plant")
    C = plant.GetFrameByName("control_point")
    n, p_F = face_normal(config, true=True), surface_pose(config, true=True).translation()
    X_WC = set_point_pose(scenario, 0)
    height = (config.probe_radius - foundation_depth(config, config.force)) - n @ (X_WC.translation() - p_F)
    X_WC.set_translation(X_WC.translation() + height * n)
    q, residual = solve_pose_ik(plant, C, X_WC, scenario.plant.initial_q)
    assert residual < 1e-9
    simulator = Simulator(station)
    context = plant.GetMyMutableContextFromRoot(simulator.get_mutable_context())
    tau = gravity_torque(plant, context, plant.MakeActuationMatrix().T, q)
    J = plant.CalcJacobianTranslationalVelocity(context, JacobianWrtVariable.kV, C, np.zeros(3),
                                                plant.world_frame(), plant.world_frame())
    station.GetInputPort("actuation").FixValue(
        station.GetMyContextFromRoot(simulator.get_context()), tau - J.T @ (config.force * n))
    simulator.AdvanceTo(0.005)
    return scenario, station, simulator, plant


def test_the_meter_sums_the_hydroelastic_contact_on_the_probe_as_the_contact_results_have_it(pressed):
    """The probe and the face meet in hydroelastic contact only (no point-contact
    fallback), and the meter's force is that contact's force on the hand, F_Ac_W with A
    the probe's body or its opposite."""
    scenario, station, simulator, plant = pressed
    context = plant.GetMyContextFromRoot(simulator.get_context())
    results = plant.get_contact_results_output_port().Eval(context)
    assert (results.num_point_pair_contacts(), results.num_hydroelastic_contacts()) == (0, 1)
    info = results.hydroelastic_contact_info(0)
    probe = plant.GetCollisionGeometriesForBody(plant.GetBodyByName(scenario.plant.hand_body))
    on_hand = info.F_Ac_W().translational() * (1 if info.contact_surface().id_M() in probe else -1)
    meter = station.GetSubsystemByName("contact_force")
    meter_context = meter.GetMyContextFromRoot(simulator.get_context())
    measured = meter.EvalUniquePeriodicDiscreteUpdate(meter_context).get_vector(0).get_value()
    np.testing.assert_allclose(measured, on_hand, rtol=1e-12, atol=1e-12)


def test_a_static_press_reads_the_commanded_force_on_the_face_and_on_the_wrist(pressed):
    """At rest at the elastic foundation's depth for f_d, the face pushes the hand back with
    f_d along its normal (within the probe's tessellation), nothing along the face, and the
    wrist sensor, less the load's weight, reads that reaction (0.05 N)."""
    scenario, station, simulator, plant = pressed
    config = scenario.contact
    n = face_normal(config, true=True)
    context = simulator.get_context()
    f = station.GetOutputPort("f_W_contact").Eval(context)
    np.testing.assert_allclose(n @ f, config.force, rtol=TESSELLATION)
    np.testing.assert_allclose(f - (n @ f) * n, np.zeros(3), atol=0.01)
    plant_context = plant.GetMyContextFromRoot(context)
    v = plant.GetVelocities(plant_context)
    np.testing.assert_allclose(v, np.zeros_like(v), atol=1e-3)  # at rest: rad/s
    arm, q = AddArmPlant(DiagramBuilder(), scenario), plant.GetPositions(plant_context)
    S = plant.GetBodyByName(scenario.plant.hand_body).body_frame()  # the station's S, as arm's
    R_WS = S.CalcPoseInWorld(plant_context).rotation().matrix()
    reading = station.GetOutputPort("wrist_wrench").Eval(context)
    np.testing.assert_allclose(R_WS @ (reading - arm.gravity_wrench(arm.load, q))[3:], -f, atol=0.05)


@pytest.mark.parametrize("force", [1.0, 10.0, 100.0])
def test_the_refusals_depth_bounds_the_elastic_foundations_from_above_and_is_exact_at_the_radius(force):
    """``pressed_depth`` is sqrt(3 f H / (2 pi E R)): above the depth where the elastic
    foundation holds f (at most 1.22 times it), and equal to it when that depth is R."""
    config = load_scenario("contact").with_(**HYDROELASTIC, **{"contact.force": force}).contact
    exact = foundation_depth(config, force)
    assert exact < config.pressed_depth() <= np.sqrt(1.5) * exact
    at_radius = dataclasses.replace(config, force=foundation_force(config, config.probe_radius))
    np.testing.assert_allclose(at_radius.pressed_depth(), config.probe_radius, rtol=1e-12)


def test_a_force_that_would_press_the_probe_deeper_than_its_radius_is_refused_in_one_line_naming_the_modulus(
        tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    code = cli.main(["run", "contact", *_set({**HYDROELASTIC, "contact.hydroelastic_modulus": 1e5})])
    assert (code, capsys.readouterr().err, list(tmp_path.iterdir())) == (2, (
        "rmfc: error: contact with --set: contact.force: 10 N on a face of 100000 Pa (contact.hydroelastic_modulus) "
        "presses the probe up to 10.9 mm in at rest, deeper than its radius (contact.probe_radius 10 mm): its "
        "centre, the control point, would be inside the face\n"), [])


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    """(exit code, metrics.json's run, RunResult) of ``rmfc run contact --set
    contact.model=hydroelastic``, shortened (HYDRO_SHORT)."""
    out = tmp_path_factory.mktemp("hydroelastic") / "out"
    results, simulated = [], cmd_run.simulate

    def simulate(*args, **kwargs):  # the command's own, its RunResult kept
        results.append(simulated(*args, **kwargs))
        return results[-1]

    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(cmd_run, "simulate", simulate)
        code = cli.main(["run", "contact", "--out", str(out), *_set({**HYDRO_SHORT, **HYDROELASTIC})])
    (record,) = json.loads((out / "metrics.json").read_text())["runs"]
    return code, record, results[0]


@pytest.mark.slow
@pytest.mark.parametrize("key", sorted(REFERENCE))
def test_the_hydroelastic_runs_force_rms_and_contact_lost_are_within_10_percent_of_the_reference(run, key):
    code, record, _ = run
    assert code == (MISSED if record["contact"]["missed"] else 0)
    np.testing.assert_allclose(record["contact"][key], REFERENCE[key], rtol=0.10, atol=1e-3 if REFERENCE[key] == 0 else 0)


@pytest.mark.slow
def test_at_the_end_of_the_press_the_probe_is_as_deep_as_the_elastic_foundation_holds_its_force(run):
    """Held at the end of the press, the probe is where the face, an elastic foundation,
    pushes back with the force the meter measures (within the probe's tessellation: a force
    5 % short is a depth 2.5 % deep), and the wrist sensor reads that force (0.05 N)."""
    result = run[2]
    k = int(np.flatnonzero(result.contact.phase == PHASES.index("press"))[-1])
    f = normal_force(result)[k]
    np.testing.assert_allclose(f, result.scenario.contact.force, rtol=0.05)  # pressing, as commanded
    np.testing.assert_allclose(probe_depth(result)[k], foundation_depth(result.scenario.contact, f),
                               rtol=TESSELLATION / 2)
    np.testing.assert_allclose(sensed_normal_force(result)[k], f, atol=0.05)
