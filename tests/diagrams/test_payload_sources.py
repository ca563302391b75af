"""Payload identification on the simulated arm, and the controller run without being told the load."""

import numpy as np
import pytest

from rmfc.diagrams import IdentifiedLoad, MakeRmfcController, MakeStageArgs
from rmfc.diagrams.rmfc_diagram import CheckScenario
from rmfc.diagrams.payload_experiment import identify_payload
from rmfc.scenario import Scenario, ScenarioError
from rmfc.app.simulate import metrics, simulate

NOISE = [0.005] * 3 + [0.05] * 3  # N m, N per axis
BIAS = [0.01, -0.02, 0.005, 0.1, -0.2, 0.3]


@pytest.mark.parametrize("mass", [1.0, 3.0, 8.0])
def test_static_identification_lands_within_3_standard_errors(mass):
    scenario = Scenario().with_(
        **{"payload.mass": mass, "payload.p_SP": [0.02, -0.01, 0.12], "sensor.noise_sigma": NOISE,
           "sensor.bias": BIAS, "sensor.seed": int(mass)}
    )
    static, _, truth = identify_payload(scenario, CheckScenario(scenario))
    assert abs(static.mass - truth.mass) < 3 * static.mass_se
    assert np.all(np.abs(static.com - truth.X_SM.translation()) < 3 * static.com_se)
    assert np.all(np.abs(static.bias - BIAS) < 3 * static.bias_se)
    assert static.condition_number < 10


def test_motion_identifies_the_inertia_about_the_centre_of_mass():
    scenario = Scenario().with_(**{"payload.mass": 3.0, "payload.p_SP": [0.02, -0.01, 0.12]})
    _, moving, truth = identify_payload(scenario, CheckScenario(scenario), dynamic=True)
    R = truth.X_SM.rotation().matrix()
    np.testing.assert_allclose(moving.inertia_com, R @ np.diag(truth.I_M) @ R.T, atol=1e-9)


def _final_error(source, factor, kind="rmfc"):
    scenario = Scenario().with_(
        **{"payload.mass": 8.0, "controller.load_error.mass_factor": factor, "payload.source": source,
           "controller.kind": kind}
    )
    return metrics(simulate(scenario))["final_error_mm"]


@pytest.mark.slow
def test_a_wrongly_configured_mass_leaves_the_predicted_offset():
    # 8 kg configured as 4: dm g / (m_e Kp) = 4 * 9.81 / (4.5 * 100) = 87 mm.
    np.testing.assert_allclose(_final_error("configured", 0.5), 4 * 9.81 / (4.5 * 100) * 1e3, rtol=0.05)
    assert _final_error("configured", 0.5, kind="osc") > 10  # the full-model OSC is off too


@pytest.mark.slow
@pytest.mark.parametrize("factor", [0.5, 1.5])
def test_online_identification_from_a_50_percent_wrong_mass_ends_within_1_mm(factor):
    assert _final_error("online", factor) < 1.0


@pytest.mark.slow
def test_identified_payload_tracks_like_the_true_one():
    assert _final_error("identified", 0.5) < 0.1


def test_the_controller_builder_takes_the_identified_load_and_never_identifies_itself():
    scenario = Scenario().with_(**{"payload.mass": 8.0, "payload.source": "identified"})
    with pytest.raises(ScenarioError, match="payload.source: identified needs the identified load"):
        MakeRmfcController(scenario)
    load = IdentifiedLoad(scenario)
    args = MakeStageArgs(scenario, load)
    assert args.load is load
    np.testing.assert_allclose(load.mass, 8.0 + args.hand.mass, rtol=1e-6)  # static poses weigh hand + cube
    np.testing.assert_allclose(args.initial_F_S_gravity[3:] @ args.initial_F_S_gravity[3:], (load.mass * 9.81) ** 2, rtol=1e-9)
    with pytest.raises(ScenarioError, match="payload.source: configured, but an identified load was given"):
        MakeRmfcController(Scenario(), load=load)
