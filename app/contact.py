"""A contact task's metrics: the ``contact`` section of metrics.json."""

from __future__ import annotations

import numpy as np

from rmfc.contact_task import PHASES, ContactPlan, face_normal, pressed_force, surface_pose
from rmfc.scenario import set_point_pose

# Within this share of the commanded force, the force has settled (settle_time_s).
SETTLE_BAND = 0.10
# The impact's transient: from the first touch to this long after the contact is found (s).
IMPACT_WINDOW = 0.1
# The touch's own bounce: contact lost within this long of the contact found is the
# impact's; contact_lost_after_touch_ms counts what is lost after it (s).
TOUCH_GRACE = 0.05


def _phase_mask(contact, *names) -> np.ndarray:
    return np.isin(contact.phase, [PHASES.index(name) for name in names])


def touched_face(result) -> bool:
    """Whether ``result`` is a contact task's run whose source found the face."""
    return result.contact is not None and result.contact.found is not None


def _true_normal(result) -> np.ndarray:
    """The simulated face's outward normal in W (tilted as the controller was not told)."""
    return face_normal(result.scenario.contact, true=True)


def normal_force(result) -> np.ndarray:
    """The force (N) the face presses the probe with, along the true face's normal, per sample."""
    return _true_normal(result) @ result.contact.f_W_contact


def sensed_normal_force(result) -> np.ndarray:
    """The normal force as the force loop observes it, ``-n . (R_WS f_o)`` per sample, with
    R_WS the start's (the task holds the hand's orientation, to within its angle error)."""
    n = plan_of(result).n
    R_WS = set_point_pose(result.scenario, 0).rotation().matrix()
    return pressed_force(n, R_WS, result.F_S_observed)


def tangential_error(result) -> np.ndarray:
    """|C's position error| in the true face's plane (m), per sample."""
    n, e = _true_normal(result), result.p_error
    return np.linalg.norm(e - np.outer(n, n @ e), axis=0)


def probe_depth(result) -> np.ndarray:
    """How far (m) the probe's surface is inside the simulated face, per sample (negative:
    above it): the probe's radius less C's height above the face. C is where the plant has
    it: the path it was commanded along, with the contact the source found, plus its error."""
    c, config = result.contact, result.scenario.contact
    p_WC = plan_of(result).at(result.t, *c.found)[0].p.T + result.p_error
    X_WF = surface_pose(config, true=True)
    return config.probe_radius - _true_normal(result) @ (p_WC - X_WF.translation()[:, None])


def _rms(x) -> float:
    return float(np.sqrt(np.mean(np.square(x))))


def _settle_time(t, f, force: float, t_c: float, until: np.ndarray):
    """From contact, how long until the force stays within the band of ``force`` (s);
    None if it never does (out of the band at the window's end) or there is no window."""
    window = (t >= t_c) & until
    outside = window & (np.abs(f - force) > SETTLE_BAND * force)
    if not window.any() or outside[np.flatnonzero(window)[-1]]:
        return None
    last_out = t[outside].max() if outside.any() else t_c
    return float(last_out - t_c)


def contact_metrics(result) -> dict:
    """The contact section of a run's metrics.json record."""
    c, config, t = result.contact, result.scenario.contact, result.t
    dS = result.scenario.sensor.period
    f = normal_force(result)
    if c.found is None:
        return {"touched": False, "phases": {"approach": 0.0}, "normal_force_peak_N": float(f.max(initial=0.0)),
                "missed": "never touched the face"}
    t_c, p_c = c.found
    slide = _phase_mask(c, "slide")
    held = _phase_mask(c, "ramp_up", "press", "slide", "hold")  # before the force is let go
    after_ramp = _phase_mask(c, "press", "slide", "hold")  # the impact's transient is over
    touched = np.flatnonzero(f > 0)
    impact = (t >= t[touched[0]] if touched.size else t > t_c) & (t <= t_c + IMPACT_WINDOW)
    tangential = tangential_error(result)[slide]
    slid = slide.any()  # a run stopped before the slide has no slide's metrics (None)
    lost = f < config.lost_below
    record = {
        "touched": True,
        "contact_time_s": t_c,
        "contact_point_m": [float(x) for x in p_c],
        "phases": plan_of(result).phase_starts(t_c),
        "force_N": config.force,
        "force_rms_error_N": _rms(f[slide] - config.force) if slid else None,
        "force_peak_error_N": float(np.max(np.abs(f[slide] - config.force))) if slid else None,
        "impact_peak_N": float(f[impact].max(initial=0.0)),
        "settle_time_s": _settle_time(t, f, config.force, t_c, held),
        "contact_lost_ms": float(np.count_nonzero(lost[held]) * dS * 1e3),
        "contact_lost_after_ramp_ms": float(np.count_nonzero(lost[after_ramp]) * dS * 1e3),
        "contact_lost_after_touch_ms": float(np.count_nonzero(lost[held & (t >= t_c + TOUCH_GRACE)]) * dS * 1e3),
        "probe_depth_peak_mm": float(probe_depth(result).max() * 1e3),
        "tangential_peak_mm": float(tangential.max() * 1e3) if slid else None,
        "tangential_rms_mm": _rms(tangential) * 1e3 if slid else None,
    }
    return {**record, "missed": _missed(record, config)}


def _missed(contact: dict, config) -> str | None:
    """What the force task missed and by how much, against its bounds (docs/contact.md,
    "The verdict"); None if it missed nothing. A bound the run has no figure for (a run
    stopped before its slide has no force RMS) is not judged: that run diverged."""
    checks = (
        ("contact lost {:.0f} ms after the ramp (contact.max_lost_ms {:g})",
         contact["contact_lost_after_ramp_ms"], config.max_lost_ms),
        ("force RMS {:.3f} N over the slide (contact.tolerance_N {:g})",
         contact["force_rms_error_N"], config.tolerance_N),
        ("the probe {:.1f} mm into the face, deeper than its radius ({:g} mm)",
         contact["probe_depth_peak_mm"], config.probe_radius * 1e3),
    )
    misses = [what.format(value, bound) for what, value, bound in checks if value is not None and value > bound]
    return ", ".join(misses) or None


def missed(record: dict) -> str | None:
    """What a run's force task missed (its metrics.json record's), or None: held, or not a
    force task."""
    return record.get("contact", {}).get("missed")


def verdict(record: dict) -> str:
    """A run's verdict from its metrics.json record: diverged (why), the force task missed
    (what, by how much), or tracked."""
    if record["diverged"]:
        return f"diverged ({record['diverged_reason']})"
    return f"missed: {missed(record)}" if missed(record) else "tracked"


def plan_of(result) -> ContactPlan:
    return ContactPlan(result.scenario.contact, set_point_pose(result.scenario, 0))


def contact_summary(contact: dict) -> str:
    """A contact section in a few words, for a run's summary line."""
    if not contact.get("touched"):
        return "never touched the face"
    if contact["force_rms_error_N"] is None:
        return f"impact {contact['impact_peak_N']:.2f} N, stopped before the slide"
    return (f"force RMS {contact['force_rms_error_N']:.3f} N over the slide, impact {contact['impact_peak_N']:.2f} N, "
            f"contact lost {contact['contact_lost_ms']:.0f} ms, tangential peak {contact['tangential_peak_mm']:.3f} mm")
