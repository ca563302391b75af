"""What the teleoperation page shows beside the arm: the live error and a held target."""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform

from rmfc.leaf_system import LeafSystem

#: The Meshcat slider that reads out the control point's distance from its set point.
ERROR_SLIDER = "control point error (mm)"
#: The Meshcat button shown while the requested target is out of reach (clicking does nothing).
HELD_BUTTON = "target out of reach: held at the last reachable pose"


class TeleopPanel(LeafSystem):
    """Reads out, in the Meshcat control panel, how far the arm is from its set point,
    and says when the requested target is held back.

    .. pydrake_system::

        name: TeleopPanel
        input_ports:
        - plant_state
        - X_WC_desired
        - target_held

    Every ``publish_period`` it sets the slider ``ERROR_SLIDER`` to |p_WC - p_WC_desired|
    (mm), the plant's control point against ``X_WC_desired``, and shows the button
    ``HELD_BUTTON`` while ``target_held`` (1) is above 0.5.

    Args:
        meshcat: the pydrake.geometry.Meshcat of the page.
        plant: the simulated arm's MultibodyPlant (kinematics only).
        control_point: the control-point frame C in ``plant``.
        publish_period: s.
    """

    def __init__(self, meshcat, plant, control_point, publish_period: float = 0.05):
        super().__init__()
        self._meshcat = meshcat
        self._plant = plant
        self._plant_context = plant.CreateDefaultContext()  # scratch cache only
        self._C = control_point
        self._state = self.DeclareVectorInputPort("plant_state", plant.num_multibody_states())
        self._X_WC_desired = self.DeclareAbstractInputPort("X_WC_desired", AbstractValue.Make(RigidTransform()))
        self._held = self.DeclareVectorInputPort("target_held", 1)
        meshcat.AddSlider(ERROR_SLIDER, 0.0, 1000.0, 0.001, 0.0)
        self.DeclarePeriodicPublishEvent(publish_period, 0.0, self._publish)

    def _publish(self, context):
        self._plant.SetPositionsAndVelocities(self._plant_context, self._state.Eval(context))
        p_WC = self._C.CalcPoseInWorld(self._plant_context).translation()
        error = np.linalg.norm(p_WC - self._X_WC_desired.Eval(context).translation())
        self._meshcat.SetSliderValue(ERROR_SLIDER, 1e3 * error)
        shown = HELD_BUTTON in self._meshcat.GetButtonNames()
        held = self._held.Eval(context)[0] > 0.5
        if held and not shown:
            self._meshcat.AddButton(HELD_BUTTON)
        elif shown and not held:
            self._meshcat.DeleteButton(HELD_BUTTON)
