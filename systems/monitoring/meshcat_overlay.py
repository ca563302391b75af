"""What the controller wants and sees, drawn into Meshcat beside the arm."""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.geometry import Cylinder, MeshcatCone, Rgba
from pydrake.math import RigidTransform, RotationMatrix

from rmfc.leaf_system import LeafSystem

# Colours that no part of the arm model uses (the links are orange, the hand blue, the
# pedestal dark grey, the cube steel grey), so that the arm's orange stays its own.
# F_mw is a wide translucent sleeve and F_o a thin solid rod, so that both show where
# the force loop has made them equal.
F_MW_RGBA, F_MW_RADIUS = Rgba(0.85, 0.10, 0.85, 0.35), 0.009  # magenta: F_mw, desired
F_O_RGBA, F_O_RADIUS = Rgba(0.10, 0.80, 0.90, 1.0), 0.004  # cyan: F_o, measured
PATH_RGBA = Rgba(0.35, 0.20, 0.75, 1.0)  # violet: commanded path of C
AXIS_RGB = ((0.9, 0.1, 0.1), (0.1, 0.75, 0.1), (0.1, 0.2, 0.9))  # x, y, z

SCALE_SLIDER = "force arrows (mm per N)"
F_MW_SLIDER = "|F_mw| desired, magenta (N)"
F_O_SLIDER = "|F_o| measured, cyan (N)"


def _axis_offsets(length: float):
    """Poses in a triad's frame of the x, y, z cylinders (each along its own z)."""
    half = 0.5 * length
    return (
        RigidTransform(RotationMatrix.MakeYRotation(np.pi / 2), [half, 0.0, 0.0]),
        RigidTransform(RotationMatrix.MakeXRotation(-np.pi / 2), [0.0, half, 0.0]),
        RigidTransform([0.0, 0.0, half]),
    )


def _z_towards(direction) -> RotationMatrix:
    """A rotation whose z axis is the unit vector ``direction`` (shape (3,))."""
    z = np.asarray(direction, dtype=float)
    helper = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = np.cross(helper, z)
    x /= np.linalg.norm(x)
    return RotationMatrix(np.column_stack([x, np.cross(z, x), z]))


class MeshcatOverlay(LeafSystem):
    """Draws the desired and actual control-point frames, the commanded path and the
    wrist wrenches into Meshcat, next to the MeshcatVisualizer's arm.

    .. pydrake_system::

        name: MeshcatOverlay
        input_ports:
        - plant_state
        - X_WC_desired
        - F_S_desired
        - F_S_observed

    Every ``publish_period`` it sets, at the context's time (so that a Meshcat recording
    keeps them), the pose of two triads: ``<prefix>/C_desired`` (X_WC_desired, thin and
    translucent) and ``<prefix>/C_actual`` (the plant's ``control_point`` frame, solid);
    and two arrows from the sensor origin: ``<prefix>/F_mw`` (F_S_desired, a wide translucent
    magenta sleeve) and ``<prefix>/F_o`` (F_S_observed, a thin cyan rod), force parts only, rotated into W, of
    length ``scale * |f|`` (hidden while their port is not connected: a controller
    without a force loop). The scale is the Meshcat slider "force arrows (mm per N)";
    two more sliders read out |F_mw| and |F_o| (N). At initialization it clears
    ``prefix`` and draws the commanded path of C once, as a line.

    Args:
        meshcat: the pydrake.geometry.Meshcat to draw into.
        plant: the arm's MultibodyPlant (kinematics only).
        sensor_frame: the wrist-sensor frame S in ``plant``; wrenches are in S,
            [moment; force] (N m, N), shape (6,).
        control_point: the actual control-point frame C in ``plant``.
        path: the commanded path (rmfc.paul.PaulPath); its positions of C (m, in W),
            sampled ``path_samples`` times over ``path.duration``, make the line.
        publish_period: s; default MeshcatVisualizer's 1/64 s, so that recorded
            frames line up with the arm's.
        force_scale: initial arrow scale, m per N.
        triad_length: length (m) of the actual triad's axes; the desired one is 1.5x.
        prefix: Meshcat path of everything drawn here.
    """

    def __init__(
        self, meshcat, plant, sensor_frame, control_point, path, publish_period=1 / 64,
        force_scale=0.02, triad_length=0.08, path_samples=400, prefix="/rmfc",
    ):
        super().__init__()
        self._meshcat = meshcat
        self._plant = plant
        self._plant_context = plant.CreateDefaultContext()  # scratch cache only
        self._S = sensor_frame
        self._C = control_point
        self._path = path
        self._force_scale = force_scale
        self._triad_length = triad_length
        self._path_samples = path_samples
        self._prefix = prefix
        self._state = self.DeclareVectorInputPort("plant_state", plant.num_multibody_states())
        self._X_WC_desired = self.DeclareAbstractInputPort(
            "X_WC_desired", AbstractValue.Make(RigidTransform())
        )
        self._F_desired = self.DeclareVectorInputPort("F_S_desired", 6)
        self._F_observed = self.DeclareVectorInputPort("F_S_observed", 6)
        self.DeclareInitializationPublishEvent(self._initialize)
        self.DeclarePeriodicPublishEvent(publish_period, 0.0, self._publish)

    def _initialize(self, context):
        meshcat, prefix = self._meshcat, self._prefix
        meshcat.Delete(prefix)
        self._draw_triad(f"{prefix}/C_desired", 1.5 * self._triad_length, 0.003, 0.45)
        self._draw_triad(f"{prefix}/C_actual", self._triad_length, 0.006, 1.0)
        for name, rgba, radius in (("F_mw", F_MW_RGBA, F_MW_RADIUS), ("F_o", F_O_RGBA, F_O_RADIUS)):
            meshcat.SetObject(f"{prefix}/{name}/shaft/cylinder", Cylinder(radius, 1.0), rgba)
            meshcat.SetTransform(f"{prefix}/{name}/shaft/cylinder", RigidTransform([0, 0, 0.5]))
            head = MeshcatCone(0.03, 2.5 * radius, 2.5 * radius)
            meshcat.SetObject(f"{prefix}/{name}/head", head, rgba)
        times = np.linspace(0.0, self._path.duration, self._path_samples)
        line = self._path.sample(times).p.T
        meshcat.SetLine(f"{prefix}/C_path", line, 3.0, PATH_RGBA)
        sliders = meshcat.GetSliderNames()
        if SCALE_SLIDER not in sliders:
            meshcat.AddSlider(SCALE_SLIDER, 0.0, 200.0, 1.0, 1e3 * self._force_scale)
        for name in (F_MW_SLIDER, F_O_SLIDER):
            if name not in sliders:
                meshcat.AddSlider(name, 0.0, 500.0, 0.01, 0.0)
        self._publish(context)

    def _draw_triad(self, path, length, radius, alpha):
        for axis, X_TA, rgb in zip("xyz", _axis_offsets(length), AXIS_RGB):
            self._meshcat.SetObject(f"{path}/{axis}", Cylinder(radius, length), Rgba(*rgb, alpha))
            self._meshcat.SetTransform(f"{path}/{axis}", X_TA)

    def _publish(self, context):
        meshcat, prefix, t = self._meshcat, self._prefix, context.get_time()
        self._plant.SetPositionsAndVelocities(self._plant_context, self._state.Eval(context))
        X_WS = self._S.CalcPoseInWorld(self._plant_context)
        p = X_WS.translation()
        meshcat.SetTransform(f"{prefix}/C_desired", self._X_WC_desired.Eval(context), t)
        meshcat.SetTransform(f"{prefix}/C_actual", self._C.CalcPoseInWorld(self._plant_context), t)
        scale = 1e-3 * meshcat.GetSliderValue(SCALE_SLIDER)
        for name, port, slider in (
            ("F_mw", self._F_desired, F_MW_SLIDER),
            ("F_o", self._F_observed, F_O_SLIDER),
        ):
            f_W = X_WS.rotation() @ port.Eval(context)[3:] if port.HasValue(context) else 0 * p
            magnitude = float(np.linalg.norm(f_W))
            meshcat.SetSliderValue(slider, magnitude)
            length = scale * magnitude
            visible = length > 1e-6
            meshcat.SetProperty(f"{prefix}/{name}", "visible", visible, t)
            if not visible:
                continue
            X_WA = RigidTransform(_z_towards(f_W / magnitude), p)
            meshcat.SetTransform(f"{prefix}/{name}", X_WA, t)
            meshcat.SetProperty(f"{prefix}/{name}/shaft", "scale", [1.0, 1.0, length], t)
            # The cone's apex is its origin: flip it so that it points along +z.
            X_AH = RigidTransform(RotationMatrix.MakeXRotation(np.pi), [0.0, 0.0, length + 0.03])
            meshcat.SetTransform(f"{prefix}/{name}/head", X_AH, t)
