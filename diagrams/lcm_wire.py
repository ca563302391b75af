"""What goes over the wire between the robot and the controller: channels, protocols,
encoded messages, and when in a tick each side reads and acts."""

from __future__ import annotations

import dataclasses

from pydrake.common.value import AbstractValue
from pydrake.systems.lcm import SerializerInterface
from pydrake.systems.primitives import Adder, Gain

from rmfc.scenario import Scenario, ScenarioError


@dataclasses.dataclass
class Channels:
    """The LCM channel names of a run."""

    status: str = "RMFC_STATUS"  # drake.lcmt_panda_status, robot -> controller
    wrench: str = "RMFC_WRENCH"  # drake.lcmt_force_torque, robot -> controller
    command: str = "RMFC_COMMAND"  # drake.lcmt_panda_command, controller -> robot


#: The wire protocols (docs/lcm.md): ``rmfc``, whose command echoes the status's stamp and
#: carries the whole torque; ``franka``, Drake's Franka driver's: ``utime`` the sender's
#: wall clock, the robot's time in the status's ``robot_utime``, torques without gravity,
#: which FCI adds.
PROTOCOLS = ("rmfc", "franka")


#: protocol -> the status's field that stamps its sample (the robot's clock).
STAMP_FIELD = {"rmfc": "utime", "franka": "robot_utime"}


def DefaultChannels(protocol: str) -> Channels:
    """The channels of ``protocol``: Drake's Franka driver's are PANDA_STATUS and
    PANDA_COMMAND (a wrist sensor has no channel of its own there)."""
    return Channels(status="PANDA_STATUS", command="PANDA_COMMAND") if protocol == "franka" else Channels()


def check_protocol(protocol: str) -> None:
    if protocol not in PROTOCOLS:
        raise ScenarioError(f"protocol: {protocol!r} is not one of {', '.join(PROTOCOLS)}")


def gravity_shifted(builder, name: str, torque, gravity, sign: float):
    """``torque + sign gravity``, as a named Adder: FCI's torques (sign -1) and the whole
    torques they stand for (+1)."""
    n = torque.size()
    total = builder.AddNamedSystem(name, Adder(2, n))
    builder.Connect(torque, total.get_input_port(0))
    if sign > 0:
        builder.Connect(gravity, total.get_input_port(1))
    else:
        minus = builder.AddNamedSystem(f"{name}_gravity_negated", Gain(-1.0, n))
        builder.Connect(gravity, minus.get_input_port())
        builder.Connect(minus.get_output_port(), total.get_input_port(1))
    return total.get_output_port()


@dataclasses.dataclass
class HoldGains:
    """The robot's hold PD in acceleration, through the arm's mass matrix M(q): every
    joint a critically damped (zeta 1) second order of natural frequency wn."""

    wn: float = 20.0  # rad/s
    zeta: float = 1.0


class EncodedMessage(SerializerInterface):
    """A serializer that keeps LCM messages of ``lcm_type`` encoded (bytes, as on the
    wire): copying a message object between systems (a deep copy) costs more than the
    rest of a tick, bytes cost nothing. The systems that read them decode."""

    def __init__(self, lcm_type):
        SerializerInterface.__init__(self)
        self._default = lcm_type().encode()

    def CreateDefaultValue(self):
        return AbstractValue.Make(self._default)

    def Deserialize(self, buffer, abstract_value):
        abstract_value.set_value(bytes(buffer))

    def Serialize(self, abstract_value):
        return abstract_value.get_value()


#: s, the oldest command the robot's driver follows; an older one makes it hold. Drake's
#: Franka driver lets a command live 50 to 100 ms (``--expire_sec``); 20 ms rides out the
#: stalls of a loaded machine, which the delay-tolerant force loop takes as delay.
COMMAND_TIMEOUT = 0.02


def TickOffsets(scenario: Scenario) -> tuple:
    """(read, driver) offsets (s) after each robot tick k dS: the robot publishes its
    samples of k dS once it reached k dS + read (a quarter plant step, as a controller
    reads them in one process), and its driver takes the answering command at k dS +
    driver (half a plant step, as the compare-add): the torque acts from the next plant
    step, with no more delay than in one process."""
    h = scenario.plant.time_step
    return 0.25 * h, 0.5 * h
