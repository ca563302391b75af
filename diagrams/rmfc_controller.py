"""The RMFC controller's blocks, each chosen by the scenario from a small table."""

from __future__ import annotations

from pydrake.math import RigidTransform
from pydrake.systems.primitives import Adder

from rmfc.load import LoadModel
from rmfc.scenario import Scenario
from rmfc.sensor_faults import SensorFaults
from rmfc.spatial import gravity_holding_wrench
from rmfc.systems.force_convergent_estimator import ForceConvergentEstimator
from rmfc.systems.jacobian_transpose_map import JacobianTransposeMap
from rmfc.systems.mass_centre_error import MassCentreError
from rmfc.systems.mass_centre_servo import MassCentreServo, paper_zeta
from rmfc.systems.null_space_posture import NullSpacePosture
from rmfc.systems.online_payload_estimator import OnlinePayloadEstimator
from rmfc.systems.paper_wrist_sensor import PaperWristSensor
from rmfc.systems.physical_wrist_sensor import PhysicalWristSensor
from rmfc.systems.wrist_gravity_model import WristGravityModel
from rmfc.systems.wrist_wrench_feedforward import WristWrenchFeedforward
from rmfc.diagrams.arm_plant import ArmPlant


def _gravity(arm: ArmPlant):
    """g in W, as the simulated plant has it (the controller assumes the same)."""
    return arm.plant.gravity_field().gravity_vector()


def GravityWrench(arm: ArmPlant, load: LoadModel, q) -> list:
    """F_gw of ``load`` with the arm at ``q`` (the reading of a sensor holding it still)."""
    context = arm.plant.CreateDefaultContext()
    arm.plant.SetPositions(context, q)
    R_WS = arm.sensor_frame.CalcPoseInWorld(context).rotation()
    return gravity_holding_wrench(R_WS, load.X_SM.translation(), load.mass, _gravity(arm))


def _physical_sensor(builder, arm, scenario, F0):
    faults = SensorFaults.from_config(scenario.sensor)
    sensor = PhysicalWristSensor(arm.plant, arm.weld, scenario.sensor.period, F0, faults)
    sensor = builder.AddNamedSystem("wrist_sensor", sensor)
    builder.Connect(arm.plant.get_reaction_forces_output_port(), sensor.get_input_port())
    return sensor


def _paper_sensor(builder, arm, scenario, F0):
    faults = SensorFaults.from_config(scenario.sensor)
    sensor = PaperWristSensor(
        arm.plant, arm.sensor_frame, arm.load, scenario.sensor.period, F0, _gravity(arm), faults
    )
    sensor = builder.AddNamedSystem("wrist_sensor", sensor)
    builder.Connect(arm.plant.get_state_output_port(), sensor.get_input_port())
    return sensor


# Each table maps a scenario choice (rmfc.scenario.CHOICES) to one constructor.
SENSOR_MODELS = {"physical": _physical_sensor, "paper": _paper_sensor}

DAMPING = {
    "paper_zeta": lambda arm, ctrl, load: paper_zeta(arm.arm_mass, ctrl.m_g, load.mass),
    "unit": lambda arm, ctrl, load: 1.0,
}

ESTIMATORS = {
    "force_convergent": lambda scenario, F_gw0: ForceConvergentEstimator(
        scenario.controller.servo_period,
        scenario.sensor.period,
        scenario.controller.N,
        F_gw0,
        scenario.controller.add_gain,
        compute_offset=0.5 * scenario.plant.time_step,
    ),
    "feedforward": lambda scenario, F_gw0: WristWrenchFeedforward(gravity_gain=1.0),
    "none": lambda scenario, F_gw0: WristWrenchFeedforward(gravity_gain=0.0),
}


def _identified_load(scenario: Scenario, model: ArmPlant, q0) -> LoadModel:
    """Mass and centre of mass from static poses before the run; inertia as configured."""
    from rmfc.payload_experiment import identify_payload  # builds a second plant: only here

    static = identify_payload(scenario, q0)[0]
    return LoadModel(static.mass, RigidTransform(model.load.X_SM.rotation(), static.com), model.load.I_M)


# payload.source -> the load the stages are built with (online starts from the model's).
LOAD_MODELS = {
    "configured": lambda scenario, model, q0: model.load,
    "identified": _identified_load,
    "online": lambda scenario, model, q0: model.load,
}


def _add_online_estimator(builder, scenario, arm, load, encoders, sensor, gravity):
    """RLS on the sensor while the arm moves; its estimate feeds the gravity model."""
    online = builder.AddNamedSystem(
        "payload_estimator",
        OnlinePayloadEstimator(
            arm.plant, arm.sensor_frame, scenario.sensor.period, load,
            offset=0.25 * scenario.plant.time_step,  # after the samples, before compare-add
        ),
    )
    builder.Connect(encoders.get_output_port(), online.GetInputPort("estimated_state"))
    builder.Connect(sensor.GetOutputPort("F_S_measured"), online.GetInputPort("F_S_measured"))
    builder.Connect(online.GetOutputPort("load_mass_com"), gravity.GetInputPort("load_mass_com"))
    return online


def _with_null_space(builder, scenario, model, q0, encoders, actuation):
    """J^T F_aw, plus the null-space posture term when controller.null_space is on."""
    ctrl = scenario.controller
    if ctrl.null_space == "none":
        return actuation
    term = builder.AddNamedSystem(
        "null_space",
        NullSpacePosture(model.plant, model.sensor_frame, q0, ctrl.null_space_stiffness,
                         ctrl.null_space_damping, ctrl.null_space),
    )
    builder.Connect(encoders.get_output_port(), term.get_input_port())
    total = builder.AddNamedSystem("actuation_sum", Adder(2, model.plant.num_actuators()))
    builder.Connect(actuation, total.get_input_port(0))
    builder.Connect(term.get_output_port(), total.get_input_port(1))
    return total.get_output_port()


def AddRmfcController(builder, scenario: Scenario, arm: ArmPlant, model: ArmPlant, q0, samplers) -> dict:
    """Adds stages 1-5 and the wrist sensor; returns the output ports to log by name.

    ``arm`` is the simulated plant (its kinematics serve the stages too: they are the
    same as the model's); ``model`` the controller's own, whose load the stages use.
    ``samplers`` holds the ``trajectory``, ``encoders`` and ``servo_encoders`` systems.
    """
    ctrl, plant = scenario.controller, arm.plant
    load = LOAD_MODELS[scenario.payload.source](scenario, model, q0)
    X_SC = arm.control_point.GetFixedPoseInBodyFrame()
    error = builder.AddNamedSystem(
        "mass_centre_error", MassCentreError(plant, arm.sensor_frame, load.X_SM, X_SC)
    )
    zeta = DAMPING[ctrl.damping](model, ctrl, load)
    servo = builder.AddNamedSystem("servo", MassCentreServo(load, ctrl.wn, zeta))
    gravity = builder.AddNamedSystem(
        "wrist_gravity", WristGravityModel(plant, arm.sensor_frame, load, _gravity(arm))
    )
    sensor = SENSOR_MODELS[scenario.sensor.model](
        builder, arm, scenario, GravityWrench(arm, arm.load, q0)
    )
    estimator = builder.AddNamedSystem(
        "estimator", ESTIMATORS[ctrl.estimator](scenario, GravityWrench(arm, load, q0))
    )
    jt = builder.AddNamedSystem("jacobian_transpose", JacobianTransposeMap(plant, arm.sensor_frame))

    trajectory, encoders = samplers["trajectory"], samplers["encoders"]
    builder.Connect(samplers["servo_encoders"].get_output_port(), error.GetInputPort("estimated_state"))
    for name in ("X_WC_desired", "V_WC_desired", "A_WC_desired"):
        builder.Connect(trajectory.GetOutputPort(name), error.GetInputPort(name))
    for name in ("X_me", "Xdot_me", "Xddot_md"):
        builder.Connect(error.GetOutputPort(name), servo.GetInputPort(name))
    builder.Connect(encoders.get_output_port(), gravity.GetInputPort("estimated_state"))
    builder.Connect(servo.GetOutputPort("F_S_desired"), estimator.GetInputPort("F_S_desired"))
    builder.Connect(sensor.GetOutputPort("F_S_measured"), estimator.GetInputPort("F_S_measured"))
    builder.Connect(gravity.GetOutputPort("F_S_gravity"), estimator.GetInputPort("F_S_gravity"))
    builder.Connect(encoders.get_output_port(), jt.GetInputPort("estimated_state"))
    builder.Connect(estimator.GetOutputPort("F_S_applied"), jt.GetInputPort("F_S_applied"))
    logs = {"actuation": _with_null_space(builder, scenario, model, q0, encoders, jt.GetOutputPort("actuation"))}
    if scenario.payload.source == "online":
        online = _add_online_estimator(builder, scenario, arm, load, encoders, sensor, gravity)
        logs["load_mass_com"] = online.GetOutputPort("load_mass_com")
    return logs | {
        "F_S_desired": servo.GetOutputPort("F_S_desired"),
        "F_S_observed": estimator.GetOutputPort("F_S_observed"),
        "F_S_applied": estimator.GetOutputPort("F_S_applied"),
        "dropouts": sensor.GetOutputPort("dropouts"),
    }
