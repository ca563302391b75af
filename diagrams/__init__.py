"""Diagram builders: the station, the controllers, the trajectory and the whole diagram."""

from rmfc.diagrams.arm_plant import AddArmPlant, ArmPlant  # noqa: F401
from rmfc.diagrams.baselines import (  # noqa: F401
    MakeJointInverseDynamicsController,
    MakeJtGravityController,
    MakeOscController,
)
from rmfc.diagrams.blocks import MakeStageArgs, StageArgs  # noqa: F401
from rmfc.diagrams.payload_experiment import IdentifiedLoad  # noqa: F401
from rmfc.diagrams.rmfc_controller import MakeRmfcController  # noqa: F401
from rmfc.diagrams.slots import SLOTS, BlockError, StagePorts  # noqa: F401
from rmfc.diagrams.rmfc_diagram import CheckScenario, MakeController, MakeRmfcDiagram  # noqa: F401
from rmfc.diagrams.lcm_wire import Channels  # noqa: F401
from rmfc.diagrams.over_lcm import MakeLcmController, MakeLcmRobot  # noqa: F401
from rmfc.diagrams.station import MakeArmStation  # noqa: F401
from rmfc.diagrams.trajectory import MakePaulPath, MakeTrajectorySource  # noqa: F401
from rmfc.diagrams.signal_log import LogSignals, LoggedSignals  # noqa: F401
