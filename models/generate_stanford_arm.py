"""Generate ``stanford_arm.urdf`` from the standard-DH table of the Stanford arm.

This module is the single source of the Stanford arm's numbers (docs/algorithm.md,
section 9). Run it to (re)write the URDF next to it::

    python -m rmfc.models.generate_stanford_arm

Conventions
-----------
Standard DH, SI units: ``T_{i-1,i} = Rz(theta_i) Tz(d_i) Tx(a_i) Rx(alpha_i)`` with
``theta_i = theta_offset_i + q_i`` for a revolute joint and ``d_i = d_i + q_i`` for a
prismatic one (``DHJoint.d`` is the fixed part, 0 for the prismatic joint 3).

URDF link frames *are* the DH frames: link ``link<i>`` has frame DH frame i, ``base``
has DH frame 0 (the task frame W, at the foot of the pedestal), and ``hand`` has the
flange frame E = DH frame 6 translated ``FLANGE_OFFSET`` along its z (the wrist-sensor
frame S). This is possible because every revolute joint has ``a_i = 0``: with
``a_i = 0`` the motion ``Rz(q_i)`` commutes with ``Tz(d_i)``, so

    T_{i-1,i}(q) = [Rz(off) Tz(d) Tx(a) Rx(alpha)] * Rot(u, q),  u = Rx(-alpha) z

i.e. URDF joint i has the fixed origin ``Rz(off) Tz(d) Tx(a) Rx(alpha)`` (xyz and
rpy = (alpha, 0, off)) and its axis ``u = (0, sin alpha, cos alpha)`` expressed in the
child (= joint) frame. A prismatic joint's translation commutes with any fixed
translation, so it works for any ``a``. Hence the COM and inertia given in DH frame i
go into the URDF unchanged.
"""

from __future__ import annotations

import math
from pathlib import Path

from rmfc.models.urdf_writer import (  # noqa: F401  (DHJoint, HAND_* and EFFORT_LIMIT re-exported)
    DEG,
    EFFORT_LIMIT,
    HAND_COM,
    HAND_INERTIA,
    HAND_JOINT_NAME,
    HAND_MASS,
    HAND_SIZE,
    NO_ROTATION as _NONE,
    Y_AXIS as _Y_AXIS,
    DHJoint,
    collision_filter_xml,
    dh_joint_xml,
    fmt as _f,
    hand_xml,
    link_xml,
    materials_xml,
    transmission_xml,
    write_main,
)

__all__ = [
    "DHJoint",
    "DH_TABLE",
    "FLANGE_OFFSET",
    "PEDESTAL_HEIGHT",
    "HAND_MASS",
    "HAND_SIZE",
    "HAND_COM",
    "HAND_INERTIA",
    "BASE_MASS",
    "EFFORT_LIMIT",
    "LINK_NAMES",
    "JOINT_NAMES",
    "ACTUATOR_NAMES",
    "HAND_JOINT_NAME",
    "URDF_PATH",
    "urdf_text",
    "main",
]

# The table of docs/algorithm.md, section 9. Joint 5 allows +-135 deg (the paper's set points need ~100 deg).
DH_TABLE: tuple[DHJoint, ...] = (
    DHJoint("joint1", "link1", "R", 0.412, 0.0, -math.pi / 2, 0.0,
            -170 * DEG, 170 * DEG, 2.0,
            9.29, (0.0, 0.0175, -0.1105), (0.276, 0.255, 0.071), 0.953),
    DHJoint("joint2", "link2", "R", 0.154, 0.0, math.pi / 2, 0.0,
            -170 * DEG, 170 * DEG, 2.0,
            5.01, (0.0, -0.1054, 0.0), (0.108, 0.018, 0.100), 2.193),
    DHJoint("joint3", "link3", "P", 0.0, 0.0, 0.0, -math.pi / 2,
            0.3048, 1.27, 1.0,
            4.25, (0.0, 0.0, -0.6447), (2.51, 2.51, 0.006), 0.782),
    DHJoint("joint4", "link4", "R", 0.0, 0.0, -math.pi / 2, 0.0,
            -170 * DEG, 170 * DEG, 3.0,
            1.08, (0.0, 0.0092, -0.0054), (0.002, 0.001, 0.001), 0.106),
    DHJoint("joint5", "link5", "R", 0.0, 0.0, math.pi / 2, 0.0,
            -135 * DEG, 135 * DEG, 3.0,
            0.63, (0.0, 0.0, 0.0566), (0.003, 0.003, 0.0004), 0.097),
    DHJoint("joint6", "link6", "R", 0.0, 0.0, 0.0, 0.0,
            -170 * DEG, 170 * DEG, 3.0,
            0.51, (0.0, 0.0, 0.1554), (0.013, 0.013, 0.0003), 0.020),
)

#: Tool flange E = DH frame 6 translated this far along its z (m).
FLANGE_OFFSET = 0.263
#: Pedestal height (= d_1): DH frame 0 (task frame W) is at its foot.
PEDESTAL_HEIGHT = DH_TABLE[0].d

#: Pedestal mass: not in the table; irrelevant because the base is welded to the world.
BASE_MASS = 20.0

LINK_NAMES: tuple[str, ...] = ("base",) + tuple(j.link for j in DH_TABLE) + ("hand",)
JOINT_NAMES: tuple[str, ...] = tuple(j.name for j in DH_TABLE)
ACTUATOR_NAMES: tuple[str, ...] = tuple(f"{j.name}_actuator" for j in DH_TABLE)

URDF_PATH = Path(__file__).resolve().parent / "stanford_arm.urdf"

# ---------------------------------------------------------------------------
# Visual / collision shapes, each in its link frame (= DH frame); a shape is as in
# rmfc.models.urdf_writer.
# ---------------------------------------------------------------------------

_h = PEDESTAL_HEIGHT


def _shapes() -> dict[str, list[tuple]]:
    boom_len = 1.29  # link 3 COM at z = -0.6447: the boom runs from z = -1.29 to its tip
    return {
        # DH frame 0, z up, at the foot of the pedestal.
        "base": [
            ("box", (0.36, 0.36, 0.04), (0, 0, 0.02), _NONE, "rmfc_dark_grey", True),
            ("cylinder", (0.09, 0.30), (0, 0, 0.19), _NONE, "rmfc_dark_grey", True),
        ],
        # DH frame 1 at the top of the pedestal; the joint-1 axis is -y1 (vertical),
        # z1 points horizontally towards the shoulder (d2 = 0.154 along z1).
        "link1": [
            # turret, heights 0.34 .. 0.46 (y1 = -(h - 0.412))
            ("cylinder", (0.10, 0.12), (0, -(0.40 - _h), 0), _Y_AXIS, "rmfc_orange", True),
            # shoulder yoke / drive housing along z1
            ("box", (0.16, 0.16, 0.25), (0, 0, -0.085), _NONE, "rmfc_orange", True),
            # shoulder motor cap on the back
            ("cylinder", (0.06, 0.06), (0, 0, -0.24), _NONE, "rmfc_dark_grey", False),
        ],
        # DH frame 2 on the shoulder axis (y2); z2 is the boom direction.
        "link2": [
            # shoulder hub between the yoke and the sleeve, along y2
            ("cylinder", (0.09, 0.05), (0, -0.09, 0), _Y_AXIS, "rmfc_orange", True),
            # sleeve in which the boom slides
            ("box", (0.13, 0.13, 0.40), (0, 0, 0), _NONE, "rmfc_orange", True),
            # boom drive housing on the outer side
            ("box", (0.10, 0.06, 0.16), (0, 0.095, -0.05), _NONE, "rmfc_dark_grey", False),
        ],
        # DH frame 3 at the boom tip (wrist centre); the boom extends along -z3.
        "link3": [
            ("box", (0.08, 0.08, boom_len), (0, 0, -boom_len / 2), _NONE, "rmfc_orange", True),
        ],
        # DH frame 4 at the wrist centre; joint-4 axis is -y4 (the boom axis).
        "link4": [
            ("cylinder", (0.06, 0.06), (0, 0.03, 0), _Y_AXIS, "rmfc_orange", True),
        ],
        # DH frame 5; joint-5 axis is y5; z5 points along the tool.
        "link5": [
            ("sphere", (0.055,), (0, 0, 0), _NONE, "rmfc_orange", True),
            ("cylinder", (0.025, 0.14), (0, 0, 0), _Y_AXIS, "rmfc_dark_grey", False),
        ],
        # DH frame 6; z6 is the tool axis; the flange E is at z6 = 0.263.
        "link6": [
            ("cylinder", (0.03, 0.21), (0, 0, 0.145), _NONE, "rmfc_orange", True),
            ("cylinder", (0.05, 0.013), (0, 0, FLANGE_OFFSET - 0.0065), _NONE, "rmfc_steel",
             True),
        ],
    }


_HEADER = """\
<?xml version="1.0"?>
<!--
  Stanford arm (JPL / Scheinman), standard DH, SI units.
  GENERATED by models/generate_stanford_arm.py - edit that file, then run
      python -m rmfc.models.generate_stanford_arm

  Frames:
  * Every link frame is the corresponding DH frame: `base` = DH frame 0 (the task
    frame W, at the foot of the {h} m pedestal), `link<i>` = DH frame i (i = 1..6).
    The URDF joint origins are Rz(theta_offset) Tz(d) Tx(a) Rx(alpha) and the joint
    axes are Rx(-alpha) z in the child frame, so that
    X_{{i-1,i}}(q) = Rz(theta_i) Tz(d_i) Tx(a_i) Rx(alpha_i) exactly.
  * `hand` is welded to `link6` by the fixed joint `wrist_sensor_weld`; the hand link
    frame is the tool flange E = DH frame 6 translated {e} m along its z, with E's
    orientation. It is also the wrist force-sensor frame S (the weld is the sensor).
  * The URDF does not weld `base` to the world: the loader welds the `base` frame to
    the world frame (X_WBase = identity, so W = world).
  Inertial data: COM in the DH link frame, inertia about the COM with the DH frame's
  axes (the DH table). Reflected rotor inertias via drake:rotor_inertia (gear ratio 1;
  kg for the prismatic joint 3). The hand is a {hm} kg solid box {hx} x {hy} x {hz} m
  on the flange axis, spanning z = 0 .. {hz} in E.
-->
<robot name="stanford_arm" xmlns:drake="http://drake.mit.edu">"""


def urdf_text() -> str:
    """The Stanford arm URDF, generated from ``DH_TABLE``."""
    parts = [_HEADER.format(h=_f(PEDESTAL_HEIGHT), e=_f(FLANGE_OFFSET), hm=_f(HAND_MASS),
                            hx=_f(HAND_SIZE[0]), hy=_f(HAND_SIZE[1]), hz=_f(HAND_SIZE[2]))]
    parts += materials_xml()
    shapes = _shapes()

    # Pedestal: nominal solid cylinder inertia (irrelevant: welded to the world).
    r, ln = 0.09, PEDESTAL_HEIGHT
    i_xy = BASE_MASS * (3 * r * r + ln * ln) / 12
    parts.append("  <!-- base = DH frame 0 = task frame W (foot of the pedestal) -->")
    parts.append(link_xml("base", BASE_MASS, (0.0, 0.0, ln / 2),
                          (i_xy, i_xy, BASE_MASS * r * r / 2), shapes["base"]))
    parent = "base"
    for j, actuator in zip(DH_TABLE, ACTUATOR_NAMES):
        parts.append(dh_joint_xml(j, parent))
        parts.append(link_xml(j.link, j.mass, j.com, j.inertia, shapes[j.link]))
        parent = j.link

    parts.append(
        f"  <!-- {HAND_JOINT_NAME}: hand frame = flange E = DH frame 6 * Tz({_f(FLANGE_OFFSET)}),"
        " also the wrist-sensor frame S -->")
    parts.append(hand_xml(parent, FLANGE_OFFSET))

    for j, actuator in zip(DH_TABLE, ACTUATOR_NAMES):
        parts.append(transmission_xml(j.name, actuator, j.rotor_inertia, j.is_prismatic))

    # Self-collision between the arm's own bodies is never wanted (the boom slides
    # through the sleeve, the wrist nests in the boom tip).
    parts.append(collision_filter_xml("stanford_arm_self", LINK_NAMES))
    parts.append("</robot>")
    return "\n".join(parts) + "\n"


def main(argv: list[str] | None = None) -> int:
    return write_main(__doc__.splitlines()[0], urdf_text, URDF_PATH, argv)


if __name__ == "__main__":
    raise SystemExit(main())
