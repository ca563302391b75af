"""Diagram builders."""

from rmfc.diagrams.arm_plant import AddArmPlant, ArmPlant  # noqa: F401
from rmfc.diagrams.rmfc_diagram import MakeRmfcDiagram  # noqa: F401
