"""The force task's plan: where the control point goes in each phase, and the force.

A contact task (``contact: !Surface``, docs/contact.md) runs through these phases:
``approach`` (C moves along -n at ``approach_speed`` until the normal force passes
``threshold``: a guarded move), ``ramp_up`` (the force rises to ``force``), ``press``
(it dwells there), ``slide`` (C moves along the face, holding the force), ``hold``,
``ramp_down`` (the force falls to 0), ``lift`` (C rises off the face under motion
control) and ``done``. Every phase after the approach is timed from the instant of
contact t_c, and placed from the contact point p_c; the approach is the only phase whose
end is an event.

``ContactPlan.at(t, t_c, p_c)`` is the plan as the task source follows it, with the
contact it found. ``sample(times)`` is the nominal plan, with the contact where the
controller believes the face is: the path that the reachability check follows and that
the divergence monitor and the overlay compare against.
"""

from __future__ import annotations

import numpy as np
from pydrake.math import RigidTransform, RollPitchYaw, RotationMatrix

from rmfc.paul import PathSamples

PHASES = ("approach", "ramp_up", "press", "slide", "hold", "ramp_down", "lift", "done")
#: Phases in which the normal axis is under force control.
FORCE_PHASES = ("ramp_up", "press", "slide", "hold", "ramp_down")


def surface_pose(config: "rmfc.contact_config.Surface", true: bool = False) -> RigidTransform:
    """X_WF of the face's frame F: as the controller believes it, or (``true``) as the
    simulated box has it, tilted by ``config.tilt`` about F's x."""
    X_WF = RigidTransform(RollPitchYaw(config.rpy), np.asarray(config.position, float))
    return X_WF @ RigidTransform(RotationMatrix.MakeXRotation(config.tilt)) if true else X_WF


def face_normal(config: "rmfc.contact_config.Surface", true: bool = False) -> np.ndarray:
    """n, the face's outward normal in W (3): as the controller believes it, or (``true``)
    as the simulated box has it."""
    return surface_pose(config, true).rotation().matrix()[:, 2]


def pressed_force(n_W, R_WS, F_S_observed):
    """The normal force (N) the face presses the probe with, as the wrist sensor observes
    it: ``-n . (R_WS f_o)``, f_o the force of the net wrench F_o = reading - F_gw
    ([moment; force] in S: 6, or 6 x k for k samples)."""
    return -(np.asarray(n_W) @ R_WS) @ np.asarray(F_S_observed)[3:]


def cruise(t, length: float, speed: float, blend: float):
    """A straight move of ``length`` (m) from rest to rest, at ``speed`` (m/s) between
    cosine speed-ups and slow-downs of ``blend`` (s) each: (s, sd, sdd) at times ``t``
    (arrays), and the move's duration. A move too short to cruise is all blend."""
    t = np.asarray(t, dtype=float)
    if length <= 0:
        zero = np.zeros_like(t)
        return zero, zero, zero, 0.0
    if blend <= 0:
        T = length / speed
        inside = (t > 0) & (t < T)
        return np.clip(t, 0, T) * speed, np.where(inside, speed, 0.0), np.zeros_like(t), T
    speed = min(speed, length / blend)
    T = length / speed + blend

    def speed_up(u):  # u in [0, blend]
        w = np.pi / blend
        return 0.5 * speed * (u - np.sin(w * u) / w), 0.5 * speed * (1 - np.cos(w * u)), 0.5 * speed * w * np.sin(w * u)

    up = speed_up(np.clip(t, 0, blend))
    down = speed_up(np.clip(T - t, 0, blend))
    s = np.where(t < blend, up[0], np.where(t > T - blend, length - down[0], 0.5 * speed * blend + speed * (t - blend)))
    sd = np.where(t < blend, up[1], np.where(t > T - blend, down[1], speed))
    sdd = np.where(t < blend, up[2], np.where(t > T - blend, -down[2], 0.0))
    s, sd, sdd = (np.where(t <= 0, 0.0, x) for x in (s, sd, sdd))
    return np.where(t >= T, length, s), np.where(t >= T, 0.0, sd), np.where(t >= T, 0.0, sdd), T


def smoothstep(h):
    """3h^2 - 2h^3 on [0, 1], clipped: a ramp whose rate starts and ends at 0."""
    h = np.clip(h, 0.0, 1.0)
    return h * h * (3 - 2 * h)


def smoothstep_rates(h):
    """The first and second derivatives of ``smoothstep`` in h (0 outside [0, 1])."""
    inside = (h > 0) & (h < 1)
    return np.where(inside, 6 * h * (1 - h), 0.0), np.where(inside, 6 - 12 * h, 0.0)


class ContactPlan:
    """The phases of a contact task from the start pose ``X_WC0`` (C at rest above the face)."""

    def __init__(self, config: "rmfc.contact_config.Surface", X_WC0: RigidTransform):
        self.config = config
        X_WF = surface_pose(config)
        self.R_WF = X_WF.rotation().matrix()
        self.p_WF = X_WF.translation()
        self.n = self.R_WF[:, 2]
        self.R0 = X_WC0.rotation().matrix()
        self.p0 = X_WC0.translation()
        self.gap = float(self.n @ (self.p0 - self.p_WF)) - config.probe_radius
        c = config
        slide = self.R_WF[:, :2] @ np.asarray(c.slide, float)
        self.slide_length = float(np.linalg.norm(slide))
        self.slide_direction = slide / self.slide_length if self.slide_length > 0 else np.zeros(3)
        self.slide_time = cruise(0.0, self.slide_length, c.slide_speed, c.blend)[3]
        self.lift_time = cruise(0.0, c.lift, c.approach_speed, c.blend)[3]
        # Each phase's start, from the contact instant t_c (s).
        durations = (c.ramp_time, c.dwell_time, self.slide_time, c.dwell_time, c.ramp_time, self.lift_time)
        self.starts = np.concatenate([[0.0], np.cumsum(durations)])
        # The impact phase (``contact.impact``): the approach's last ``zone`` at the touch speed.
        self.touch = c.impact.touch(c)
        self.nominal_contact_time = self._reach_time(self.gap)
        self.nominal_contact_point = self.p0 - self.gap * self.n

    @property
    def duration(self) -> float:
        """From the start to the end of the lift, with the nominal contact (s)."""
        return self.nominal_contact_time + self.starts[-1]

    def _fast_part(self) -> tuple:
        """(length (m), speed (m/s)) of the approach's fast part with an impact phase: a
        rest-to-rest move at ``approach_speed - v_t`` on top of the endless cruise at the
        touch speed v_t, so that the two together reach ``zone`` above the face at the
        touch speed; (0, 0) without (or with a touch speed no slower)."""
        c = self.config
        if self.touch is None or self.touch[0] >= c.approach_speed:
            return 0.0, 0.0
        v_t, zone = self.touch
        extra = c.approach_speed - v_t
        # With the bump's duration L / extra + blend, the slow cruise's v_t (t - blend / 2)
        # and L add to gap - zone.
        return max(0.0, (self.gap - zone - 0.5 * v_t * c.blend) * extra / c.approach_speed), extra

    def _touch_speed(self) -> float:
        c = self.config
        return c.approach_speed if self.touch is None else min(self.touch[0], c.approach_speed)

    def _reach_time(self, distance: float) -> float:
        """When the approach has gone ``distance`` (m), past its speed-ups (s)."""
        length, extra = self._fast_part()
        v_t, blend = self._touch_speed(), self.config.blend
        end = cruise(0.0, length, extra, blend)[3] if length > 0 else 0.0
        gone = length + v_t * (max(end, blend) - 0.5 * blend)
        return max(end, blend) + (distance - gone) / v_t

    def approach(self, t):
        """C's approach at times t: (p (k, 3), v (k, 3), a (k, 3)); it never ends by itself.
        With an impact phase it cruises at ``approach_speed`` until ``zone`` above the face
        as the controller believes it, then at the touch speed."""
        c = self.config
        t = np.asarray(t, dtype=float)
        s, sd, sdd, _ = cruise(t, np.inf, self._touch_speed(), c.blend)
        length, extra = self._fast_part()
        if length > 0:
            s, sd, sdd = (x + y for x, y in zip((s, sd, sdd), cruise(t, length, extra, c.blend)[:3]))
        return self.p0 - np.outer(s, self.n), -np.outer(sd, self.n), -np.outer(sdd, self.n)

    def phase_index(self, tau):
        """The phase at time ``tau`` since contact (an array; approach for tau < 0)."""
        tau = np.asarray(tau, dtype=float)
        return np.where(tau < 0, 0, np.searchsorted(self.starts, tau, side="right")).astype(int)

    def at(self, t, t_c: float, p_c) -> tuple:
        """The plan at times ``t`` with contact found at ``t_c`` (s; None: not yet) at
        ``p_c`` (3, the control point then): (PathSamples, selection (k,), force (k,),
        phase (k,)). The selection is 1 where the normal is under force control; the force
        is the commanded normal force (N) the face is pressed with. An impedance push
        (``push_depth``) has neither: its target goes ``push_depth`` into the face instead."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        c = self.config
        p, v, a = self.approach(t)
        selection, force = np.zeros_like(t), np.zeros_like(t)
        phase = np.zeros(len(t), dtype=int)
        if t_c is not None:
            tau = t - t_c
            phase = self.phase_index(tau)
            after = tau >= 0
            starts = self.starts
            s, sd, sdd, _ = cruise(tau - starts[2], self.slide_length, c.slide_speed, c.blend)
            lift, liftd, liftdd, _ = cruise(tau - starts[5], c.lift, c.approach_speed, c.blend)
            d, n = self.slide_direction, self.n
            p_on = np.asarray(p_c, float) + np.outer(s, d) + np.outer(lift, n)
            v_on = np.outer(sd, d) + np.outer(liftd, n)
            a_on = np.outer(sdd, d) + np.outer(liftdd, n)
            p, v, a = (np.where(after[:, None], on, off) for on, off in ((p_on, p), (v_on, v), (a_on, a)))
            pressing = np.isin(phase, [PHASES.index(name) for name in FORCE_PHASES])
            if c.push_depth > 0:  # the impedance push: the target into the face, no force control
                depth = self._push(tau)
                p, v, a = (x - np.outer(pressing * d_k, n) for x, d_k in zip((p, v, a), depth))
            else:
                selection = np.where(pressing, 1.0, 0.0)
                up = c.threshold + (c.force - c.threshold) * smoothstep(tau / c.ramp_time)
                down = c.force * (1 - smoothstep((tau - starts[4]) / c.ramp_time))
                force = np.where(pressing, np.where(tau < starts[4], up, down), 0.0)
        k = len(t)
        V = np.hstack([np.zeros((k, 3)), v])
        A = np.hstack([np.zeros((k, 3)), a])
        return PathSamples(R=np.repeat(self.R0[None], k, axis=0), p=p, V=V, A=A), selection, force, phase

    def _push(self, tau) -> tuple:
        """An impedance push's depth into the face at ``tau`` since contact, and its two
        rates: ramped in over the first ramp and out over the second, as the force."""
        c, T = self.config, self.config.ramp_time
        h_in, h_out = tau / T, (tau - self.starts[4]) / T
        r_in, r_out = smoothstep_rates(h_in), smoothstep_rates(h_out)
        depth = c.push_depth * (smoothstep(h_in) - smoothstep(h_out))
        return depth, c.push_depth * (r_in[0] - r_out[0]) / T, c.push_depth * (r_in[1] - r_out[1]) / T**2

    def sample(self, times) -> PathSamples:
        """The nominal plan at ``times``: contact where the controller believes the face."""
        return self.at(times, self.nominal_contact_time, self.nominal_contact_point)[0]

    def evaluate(self, t: float):
        samples = self.sample([t])
        return samples.pose(0), samples.V[0], samples.A[0]

    def lowest_height(self, p_S, p_SC) -> float:
        """How far (m) above the simulated face (tilted) the lowest of the points ``p_S``
        (k x 3, in the hand's frame S, C at ``p_SC`` with S's orientation) starts."""
        X_WF = surface_pose(self.config, true=True)
        p_W = self.p0 + (np.asarray(p_S, float) - np.asarray(p_SC, float)) @ self.R0.T
        return float(np.min((p_W - X_WF.translation()) @ X_WF.rotation().matrix()[:, 2]))

    def problem(self):
        """``(key, what)`` of the first thing that makes this plan impossible, or None:
        the probe starting on or in the face, or a slide that leaves it."""
        c = self.config
        if self.gap <= 0:
            return "contact", (f"the probe starts inside the face: its surface is {-self.gap * 1e3:.1f} mm "
                               "below the face (trajectory.set_points[0] against contact.position)")
        if self.gap <= 0.5 * c.approach_speed * c.blend:
            return "contact.blend", (f"the probe starts {self.gap * 1e3:.1f} mm above the face, within the "
                                     "approach's speed-up: the guard would not be armed before it touches")
        half = 0.5 * np.asarray(c.size[:2], float)
        R_FW = self.R_WF.T
        for name, p in (("the start", self.p0), ("the slide's end", self.p0 + self.slide_length * self.slide_direction)):
            p_F = R_FW @ (p - self.p_WF)
            if np.any(np.abs(p_F[:2]) > half):
                return "contact.slide" if name != "the start" else "contact.position", (
                    f"{name} is off the face: at ({p_F[0]:.3f}, {p_F[1]:.3f}) m in its frame, "
                    f"the face spans +-{half[0]:.3f} x +-{half[1]:.3f} m")
        return None

    def phase_starts(self, t_c: float) -> dict:
        """phase name -> its start time (s), for contact found at ``t_c``."""
        return {"approach": 0.0, **{name: t_c + float(s) for name, s in zip(PHASES[1:], self.starts)}}
