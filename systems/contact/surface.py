"""``contact: !Surface``: a face in the station and the force task on it, as one object.

A contact config is the contact task: it says what the task adds to the simulated plant
(the box and the probe), to the station (the contact-force meter, the arrows), to the
controller (the ``force_task`` slot's block), to the loop (its source's reads and
commands) and to the checks. ``NoContact`` (``rmfc.systems.stages.paul_trajectory_source``)
has the same methods and adds nothing: free space, Paul's path.
"""

import dataclasses
import math
from typing import ClassVar, Union

import numpy as np
from pydrake.math import RollPitchYaw, RotationMatrix
from pydrake.multibody.meshcat import ContactVisualizer, ContactVisualizerParams

from rmfc.contact_task import PHASES, ContactPlan, face_normal, surface_pose
from rmfc.models.contact import AddContactScene
from rmfc.schema import ByTag, ScenarioError, param, section
from rmfc.systems.contact.contact_force_meter import ContactForceMeter
from rmfc.systems.contact.contact_task_source import ContactTaskSource
from rmfc.systems.contact.force_integral import ForceIntegral, NoIntegral
from rmfc.systems.contact.friction_feedforward import CoulombFeedforward, NoFeedforward
from rmfc.systems.contact.hybrid_force_task import HybridForceTask
from rmfc.systems.contact.impact_approach import FullSpeed, SlowTouch
from rmfc.systems.contact.normal_damping import Fixed, FromStiffness
from rmfc.systems.contact.stiffness_estimate import Assumed, OnTouch

#: The stiff face's blocks (docs/contact.md, "Stiff faces"), each a key of the task whose
#: first kind is its ablation: k̂ on touch, tau_n of k̂, the impact phase, the force integral,
#: the friction feedforward along the slide.
StiffnessEstimateConfig = Union[Assumed, OnTouch]
NormalDampingConfig = Union[Fixed, FromStiffness]
ImpactConfig = Union[FullSpeed, SlowTouch]
ForceIntegralConfig = Union[NoIntegral, ForceIntegral]
FrictionFeedforwardConfig = Union[NoFeedforward, CoulombFeedforward]

MAX_FORCE = 1000.0  # N, of a commanded or a threshold force
MAX_EXTENT = 10.0  # m, of the surface's position and size

# The contact-force arrows: drawn every 20 ms, 10 N to 10 cm.
CONTACT_DRAW_PERIOD = 0.02
CONTACT_NEWTONS_PER_METRE = 100.0


@dataclasses.dataclass
class Surface(ByTag):
    """A box whose top face is the task's surface, and the probe and the task on it.

    The surface frame F sits at the centre of the top face: its z is the face's outward
    normal n, its x and y span the face. The controller plans in F as given here; the
    simulated box is tilted by ``tilt`` about F's x (the controller is not told).
    """

    #: The task source's outputs that the run logs, beside the station's f_W_contact.
    logged_outputs: ClassVar[tuple] = ("force_command", "phase")
    #: The controller's outputs the task source reads (its guarded approach).
    reads: ClassVar[tuple] = ("F_S_observed",)

    position: list[float] = param([0.80, 0.25, 0.0], "F's origin in W: the centre of the top face", "m", -MAX_EXTENT, MAX_EXTENT, size=3)
    rpy: list[float] = param([0.0, 0.0, 0.0], "F's orientation in W (roll, pitch, yaw); F's z is the face's normal", "rad", size=3)
    size: list[float] = param([0.4, 0.4, 0.05], "the box's extents along F's x, y, z", "m", 0, MAX_EXTENT, size=3, low_open=True)
    tilt: float = param(0.0, "the simulated box's tilt about F's x, unknown to the controller", "rad", -0.5, 0.5)
    friction: float = param(0.3, "Coulomb friction, static = dynamic, probe on face", "", 0, 10)
    model: str = param("point", "how probe and face meet: point (Drake's compliant point contact of stiffness) or hydroelastic (a compliant-hydroelastic face of hydroelastic_modulus, a rigid probe; docs/contact.md)", choices=("point", "hydroelastic"))
    stiffness: float = param(2e4, "point-contact stiffness of the face", "N/m", 0, 1e8, low_open=True)
    hydroelastic_modulus: float = param(1.8e9, "E of the compliant-hydroelastic face (model hydroelastic): pressure E d / H at depth d, H the box's smallest half size. 1.8e9 (a soft wood): with a 5 cm box, a 1 cm probe and 10 N, its stiffness at the force, 2 sqrt(pi E R f / H), is the shipped table top's 3e5 N/m; a point face of k matches E = k^2 H / (4 pi R f) (docs/contact.md, Hydroelastic)", "Pa", 0, 1e12, low_open=True)
    dissipation: float = param(20.0, "Hunt-Crossley dissipation of the face", "s/m", 0, 1e4)
    probe_radius: float = param(0.01, "the probe sphere's radius; its centre is the control point C", "m", 0, 1.0, low_open=True)
    force: float = param(10.0, "the commanded normal force while sliding", "N", 0, MAX_FORCE, low_open=True)
    threshold: float = param(2.0, "the normal force that ends the guarded approach", "N", 0, MAX_FORCE, low_open=True)
    approach_speed: float = param(0.02, "of C towards the face, and of the lift off", "m/s", 0, 1.0, low_open=True)
    ramp_time: float = param(0.5, "of each force ramp, up and down", "s", 0, 60, low_open=True)
    dwell_time: float = param(0.5, "at the commanded force before and after the slide", "s", 0, 60)
    slide: list[float] = param([0.1, 0.0], "the slide along the face, along F's x and y", "m", -MAX_EXTENT, MAX_EXTENT, size=2)
    slide_speed: float = param(0.05, "the slide's cruise speed", "m/s", 0, 1.0, low_open=True)
    blend: float = param(0.2, "each move's speed-up and slow-down (approach, slide, lift); the approach's guard is armed once it cruises", "s", 0, 60)
    lift: float = param(0.03, "how far C rises off the face at the end", "m", 0, 1.0)
    normal_damping: float = param(400.0, "b: while pressing, the commanded reaction damps C's normal velocity with b m_e (m_e the load's mass)", "1/s", 0, 1e4)
    damping_time: float = param(0.005, "tau_d: while pressing, C's velocity error is damped by its apparent mass over tau_d, after the compare-add", "s", 0, 10, low_open=True)
    expected_stiffness: float = param(1e6, "the stiffest face the controller expects before it touches: the impact's touch speed, and k̂ until it is estimated", "N/m", 0, 1e9, low_open=True)
    stiffness_estimate: StiffnessEstimateConfig = section(Assumed, "k̂, the face's stiffness the other blocks use; untagged, !Assumed (expected_stiffness)")
    normal_damping_law: NormalDampingConfig = section(Fixed, "tau_n, the damping time along the normal; untagged, !Fixed (damping_time)")
    impact: ImpactConfig = section(FullSpeed, "the touch's speed; untagged, !FullSpeed (approach_speed throughout)")
    integral: ForceIntegralConfig = section(NoIntegral, "integral force control along the normal; untagged, !NoIntegral (none)")
    friction_feedforward: FrictionFeedforwardConfig = section(NoFeedforward, "the face's Coulomb friction fed forward along the desired slide, on F_mw; untagged, !NoFeedforward (none)")
    push_depth: float = param(0.0, "0: the normal under force control; > 0: an impedance push: no force control, C's target this far into the face, ramped in and out as the force would be (needed by a controller without a force loop: !JtGravity, !JointInverseDynamics)", "m", 0, 0.1)
    lost_below: float = param(0.5, "contact counts as lost while the surface's normal force is below this", "N", 0, MAX_FORCE, low_open=True)
    max_lost_ms: float = param(20.0, "the task misses when contact is lost for longer than this in all, from the end of the force's ramp up to the end of the hold", "ms", 0, 1e6)
    tolerance_N: float = param(1.0, "the task misses when the normal force's RMS error over the slide exceeds this", "N", 0, MAX_FORCE, low_open=True)

    # --- the path and its source ---------------------------------------------------

    def path(self, poses, trajectory) -> ContactPlan:
        """The nominal plan from the first set point (``poses[0]``), the contact where the
        controller believes the face."""
        return ContactPlan(self, poses[0])

    def trajectory_source(self, path: ContactPlan, period: float, start_time: float, control_arm):
        """A ``ContactTaskSource`` on the controller's own model (``control_arm()``)."""
        if start_time:
            raise ScenarioError("contact: a contact task starts with its run (start_time 0)")
        arm = control_arm()
        source = ContactTaskSource(path, arm.plant, arm.sensor_frame, arm.control_point, period)
        source.owner = arm.owner  # the model plant's builder lives as long as the source
        return source

    def segment_name(self, path: ContactPlan, trajectory, t: float) -> str:
        return f"contact phase {PHASES[int(path.phase_index(t - path.nominal_contact_time))]}"

    def press(self, path: ContactPlan):
        """(force (N), X_WC at the nominal contact, n) that the station must hold; None in
        free space."""
        return self.force, path.evaluate(path.nominal_contact_time)[0], path.n

    # --- the plant and the station -------------------------------------------------

    def add_to_plant(self, plant, hand_frame, X_SC) -> None:
        """The box (tilted as simulated) and the probe at C; before ``Finalize``."""
        AddContactScene(plant, hand_frame, X_SC, surface_pose(self, true=True), self)

    def add_to_station(self, builder, plant, hand_body, period: float) -> None:
        """``contact_force`` (the face's force on the hand, every dS), exported as
        ``f_W_contact``."""
        meter = builder.AddNamedSystem("contact_force", ContactForceMeter(plant, hand_body, period))
        builder.Connect(plant.get_contact_results_output_port(), meter.get_input_port())
        builder.ExportOutput(meter.get_output_port(), "f_W_contact")

    def add_to_meshcat(self, builder, plant, meshcat) -> None:
        """The contact forces, as arrows."""
        ContactVisualizer.AddToBuilder(builder, plant, meshcat, ContactVisualizerParams(
            publish_period=CONTACT_DRAW_PERIOD, newtons_per_meter=CONTACT_NEWTONS_PER_METRE))

    # --- the controller --------------------------------------------------------------

    def blocks(self) -> dict:
        """slot -> factory (``StageArgs -> System``) of the blocks the task adds to RMFC."""
        return {"force_task": self.build_force_task}

    def build_force_task(self, a) -> HybridForceTask:
        """The ``force_task`` slot's block, from ``a`` (``rmfc.diagrams.blocks.StageArgs``)."""
        dt = a.controller.servo_period
        return HybridForceTask(a.plant, a.sensor_frame, a.control_point, face_normal(self),
                               self.normal_damping * a.load.mass, self.damping_time,
                               self.stiffness_estimate.build(self.expected_stiffness, dt, self.threshold),
                               self.normal_damping_law.build(self.damping_time, dt),
                               self.integral.build(dt, self.force, self.threshold), period=dt,
                               offset=0.5 * a.compute_offset,  # at the servo's sample (its read offset)
                               friction=self.friction_feedforward.build())

    def servo_load(self, load, X_SC):
        """The load as stages 1 and 2 servo it: at C, where the probe touches
        (``LoadModel.at``): a servo at M would let the hand pivot about a probe that
        friction holds."""
        return load.at(X_SC)

    def hybrid_task(self, load_mass: float):
        """The force task's terms for a hybrid controller (the OSC's): the face's normal,
        the normal damping (N s/m) and tau_d (s); None in free space."""
        return dict(n_W=face_normal(self), normal_damping=self.normal_damping * load_mass,
                    damping_time=self.damping_time)

    # --- the checks ------------------------------------------------------------------

    def require_free_space(self, command: str) -> None:
        """ScenarioError: ``command`` runs free space only."""
        raise ScenarioError(f"contact: {command} runs free-space scenarios only; a contact task runs "
                            "with rmfc run and rmfc sweep (docs/contact.md)")

    def check_set_points(self, set_points, check) -> None:
        check(len(set_points) == 1, "trajectory.set_points",
              f"a contact task starts at one set point (its phases make the path), got {len(set_points)}")

    def pressed_depth(self) -> float:
        """How far (m) the commanded force f presses the probe into the face at rest: f / k
        in point contact; in hydroelastic contact an upper bound, below."""
        if self.model == "point":
            return self.force / self.stiffness
        return self.hydroelastic_depth()

    def face_compliance(self) -> str:
        """The face's stiffness or modulus with its key, as a refusal names it."""
        if self.model == "point":
            return f"{self.stiffness:g} N/m (contact.stiffness)"
        return f"{self.hydroelastic_modulus:g} Pa (contact.hydroelastic_modulus)"

    def hydroelastic_depth(self) -> float:
        """An upper bound (m) on the depth x at which the compliant-hydroelastic face holds
        the rigid probe (radius R) against f at rest, for x up to R.

        The face is an elastic foundation of depth H (the box's smallest half size: Drake's
        pressure E d / H), so f = (E / H) V, V the volume the probe's cap overlaps (Drake,
        "Estimation of Hydroelastic Parameters", hydro_params_formulas, after Gonthier 2007
        §4.3 and Johnson 1987 §4.3); for a rigid sphere on a linear field it is exact:
        f = (E / H) pi x^2 (R - x / 3). With R - x / 3 >= 2 R / 3 for x <= R,
        x <= sqrt(3 f H / (2 pi E R)): 1.22 times the small-depth sqrt(f H / (pi E R)),
        and exact at x = R, where the refusal bites.
        """
        H = 0.5 * min(self.size)
        return math.sqrt(3 * self.force * H / (2 * math.pi * self.hydroelastic_modulus * self.probe_radius))

    def validate(self, scenario, check, X_WC0) -> None:
        """What the task asks of the rest of the scenario, each refusal through ``check(ok,
        key, message)``; ``X_WC0`` is the first set point's pose."""
        check(scenario.sensor.model == "physical", "sensor.model",
              f"{scenario.sensor.model}: a contact task needs the physical sensor, which reads the contact")
        ctrl = scenario.controller
        check(ctrl.force_loop or self.push_depth > 0, "contact.push_depth",
              f"0: controller !{type(ctrl).__name__} has no force loop; with it a contact task is an "
              "impedance push, whose target goes push_depth (m) into the face")
        plan = ContactPlan(self, X_WC0)
        problem = plan.problem()
        check(problem is None, *(problem or ("", "")))
        payload, contact = scenario.payload, self
        pressed = self.pressed_depth()  # an impedance push commands no force: its verdict judges its depth
        up_to = "" if self.model == "point" else "up to "  # hydroelastic: a bound
        check(contact.push_depth > 0 or pressed < contact.probe_radius, "contact.force",
              f"{contact.force:g} N on a face of {self.face_compliance()} presses the probe {up_to}"
              f"{pressed * 1e3:.1f} mm in at rest, deeper than its radius (contact.probe_radius "
              f"{contact.probe_radius * 1e3:g} mm): its centre, the control point, would be inside the face")
        # C's damping after the compare-add acts once per servo period dt: v <- (1 - dt / tau_d) v
        # grows once dt > 2 tau_d (docs/algorithm.md, section 22); a push has no such damping.
        check(contact.push_depth > 0 or ctrl.servo_period < 2 * contact.damping_time, "contact.damping_time",
              f"{contact.damping_time:g} s: C's velocity is damped once per servo period (controller.servo_period "
              f"{ctrl.servo_period:g} s), and that damping grows the velocity unless servo_period < 2 damping_time")
        problem = self.impact.problem(ctrl.servo_period)
        check(problem is None, "contact.impact.reaction_time", problem or "")
        if payload.mass > 0:  # the cube is on the hand too: it must clear the face while the probe presses
            half = 0.5 * payload.edge
            corners = half * np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)])
            R_SP = RotationMatrix(RollPitchYaw(payload.rpy_SP)).matrix()
            lowest = plan.lowest_height(np.asarray(payload.p_SP) + corners @ R_SP.T, ctrl.p_SC)
            probe = plan.lowest_height([ctrl.p_SC], ctrl.p_SC) - contact.probe_radius
            sinks = pressed + contact.push_depth  # how far the probe goes in
            where = "starts inside the face" if lowest < 0 else f"starts {lowest * 1e3:.1f} mm above the face"
            check(lowest > probe + sinks, "payload.p_SP",
                  f"{payload.p_SP}: the cube (edge {payload.edge} m) would touch the face: its lowest corner {where}, "
                  f"the probe {probe * 1e3:.1f} mm, and the probe goes {sinks * 1e3:.1f} mm in "
                  f"(against controller.p_SC {ctrl.p_SC})")

    # --- the closed loop ---------------------------------------------------------------

    def add_to_loop(self, builder, station, trajectory, controller) -> list:
        """The task source reads the state and what the controller observes, and commands
        the force; returns the ports the run logs (``f_W_contact``, ``logged_outputs``)."""
        for name in self.reads:
            if not controller.HasOutputPort(name):
                raise ScenarioError(f"contact: the task's guarded approach reads {name}, which controller "
                                    f"{controller.get_name()} lacks")
        builder.Connect(station.GetOutputPort("estimated_state"), trajectory.GetInputPort("estimated_state"))
        for name in self.reads:
            builder.Connect(controller.GetOutputPort(name), trajectory.GetInputPort(name))
        builder.Connect(trajectory.GetOutputPort("force_command"), controller.GetInputPort("force_command"))
        return [station.GetOutputPort("f_W_contact")] + [trajectory.GetOutputPort(n) for n in self.logged_outputs]
