"""The impact phase: the guarded approach slowed, near the face, to a speed the loop can
absorb (docs/contact.md, "Stiff faces").

The guard sees the face only at the servo's ticks: between the touch and the tick at which
the force loop takes the normal over, the probe goes on in at the approach's speed v, and
the force grows by ``k v dt``. Held to ``rise`` times the commanded force f_d:
``v <= rise f_d / (k_e dt)``, k_e the stiffest face expected (Volpe & Khosla 1993: the
impact is the loop's to absorb, by a speed matched to the environment's stiffness). The
approach cruises at ``approach_speed`` until ``zone`` above the face as the controller
believes it, then at that speed (``rmfc.contact_task.approach_profile``).
"""

import dataclasses

from rmfc.schema import ByTag, param


def touch_speed_limit(force: float, stiffness: float, reaction_time: float, rise: float) -> float:
    """The fastest touch (m/s) whose force grows by at most ``rise * force`` (N) on a face
    of ``stiffness`` (N/m) before the loop reacts, ``reaction_time`` (s) later."""
    return rise * force / (stiffness * reaction_time)


@dataclasses.dataclass
class FullSpeed(ByTag):
    """The approach touches at ``contact.approach_speed`` (the ablation)."""

    def touch(self, contact) -> None:
        """(speed (m/s), zone (m)) of the slow part of the approach; None: none."""
        return None

    def problem(self, servo_period: float) -> None:
        """Why the impact phase cannot run with the servo's period (s), or None."""
        return None


@dataclasses.dataclass
class SlowTouch(ByTag):
    """The last ``zone`` of the approach at ``touch_speed_limit`` of contact.expected_stiffness."""

    zone: float = param(0.004, "how far above the face as the controller believes it the approach slows down (its position's uncertainty)", "m", 0, 1.0, low_open=True)
    rise: float = param(0.5, "the force's growth before the loop reacts, over the commanded force", "", 0, 10, low_open=True)
    reaction_time: float = param(0.002, "from the touch to the loop's reaction: the guard's and the force loop's sample, at least controller.servo_period", "s", 0, 1, low_open=True)

    def touch(self, contact) -> tuple:
        speed = touch_speed_limit(contact.force, contact.expected_stiffness, self.reaction_time, self.rise)
        return min(speed, contact.approach_speed), self.zone

    def problem(self, servo_period: float):
        if self.reaction_time < servo_period:
            return (f"{self.reaction_time:g} s: the loop reacts to the touch at its servo's ticks "
                    f"(controller.servo_period {servo_period:g} s), no sooner")
        return None
