"""Generate ``stanford_arm.urdf`` from the standard-DH table of the Stanford arm.

This module is the single source of the Stanford arm's numbers (spec section
"The Stanford arm (JPL / Scheinman)"). Run it to (re)write the URDF next to it::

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

import argparse
import math
from dataclasses import dataclass
from pathlib import Path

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

DEG = math.pi / 180.0


@dataclass(frozen=True)
class DHJoint:
    """One row of the standard-DH table (joint i, link i)."""

    name: str
    link: str
    type: str  # "R" revolute or "P" prismatic
    d: float  # m; fixed part of d_i (joint variable added for "P")
    a: float  # m
    alpha: float  # rad
    theta_offset: float  # rad; fixed part of theta_i (joint variable added for "R")
    lower: float  # rad or m (joint-variable limits)
    upper: float  # rad or m
    velocity_limit: float  # rad/s or m/s (nominal, not enforced by Drake's sim)
    mass: float  # kg
    com: tuple[float, float, float]  # m, COM in DH frame i
    inertia: tuple[float, float, float]  # kg m^2, (Ixx, Iyy, Izz) about COM, axes of frame i
    rotor_inertia: float  # reflected rotor inertia: kg m^2 (R) or kg (P), gear ratio 1

    @property
    def is_prismatic(self) -> bool:
        return self.type == "P"


# The spec's table. Joint 5 allows +-135 deg (the paper's set points need ~100 deg).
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

#: Hand (spec "The paper's scenario", open in the seed): solid box on the flange axis.
HAND_MASS = 0.5
HAND_SIZE = (0.05, 0.05, 0.06)  # m, along x, y, z of E
HAND_COM = (0.0, 0.0, HAND_SIZE[2] / 2)  # in E: the box spans z = 0 .. 0.06
HAND_INERTIA = (  # solid box about its centre, axes of E
    HAND_MASS * (HAND_SIZE[1] ** 2 + HAND_SIZE[2] ** 2) / 12,
    HAND_MASS * (HAND_SIZE[0] ** 2 + HAND_SIZE[2] ** 2) / 12,
    HAND_MASS * (HAND_SIZE[0] ** 2 + HAND_SIZE[1] ** 2) / 12,
)

#: Pedestal mass: not in the spec; irrelevant because the base is welded to the world.
BASE_MASS = 20.0
#: URDF effort limit (N m or N) of every joint; large so that it never saturates.
EFFORT_LIMIT = 1.0e4

LINK_NAMES: tuple[str, ...] = ("base",) + tuple(j.link for j in DH_TABLE) + ("hand",)
JOINT_NAMES: tuple[str, ...] = tuple(j.name for j in DH_TABLE)
ACTUATOR_NAMES: tuple[str, ...] = tuple(f"{j.name}_actuator" for j in DH_TABLE)
HAND_JOINT_NAME = "wrist_sensor_weld"

URDF_PATH = Path(__file__).resolve().parent / "stanford_arm.urdf"

# Colours (rgba).
ORANGE = (0.95, 0.45, 0.05, 1.0)
DARK_GREY = (0.22, 0.22, 0.24, 1.0)
STEEL = (0.75, 0.76, 0.78, 1.0)
BLUE = (0.15, 0.35, 0.85, 1.0)
MATERIALS = {
    "rmfc_orange": ORANGE,
    "rmfc_dark_grey": DARK_GREY,
    "rmfc_steel": STEEL,
    "rmfc_blue": BLUE,
}


def _f(x: float) -> str:
    """Shortest round-trip text of a float (exact after parsing)."""
    if abs(x) < 1e-15:
        x = 0.0
    return repr(float(x))


def _v(xs) -> str:
    return " ".join(_f(x) for x in xs)


def _angle_text(x: float) -> str:
    for k, txt in ((0.0, "0"), (0.5, "pi/2"), (-0.5, "-pi/2"), (1.0, "pi"), (-1.0, "-pi")):
        if x == k * math.pi:
            return txt
    return f"{_f(x)} rad"


def _offset_text(x: float, unit: str) -> str:
    if x == 0.0:
        return ""
    txt = _angle_text(x) if unit == "rad" else f"{_f(x)} m"
    return f" - {txt[1:]}" if txt.startswith("-") else f" + {txt}"


# ---------------------------------------------------------------------------
# Visual / collision shapes, each in its link frame (= DH frame).
# A shape is (kind, dims, xyz, rpy, material, collide).
#   box: dims = (x, y, z); cylinder: dims = (radius, length), axis along z of its
#   origin frame; sphere: dims = (radius,).
# ---------------------------------------------------------------------------
_Y_AXIS = (math.pi / 2, 0.0, 0.0)  # rotates a cylinder's axis onto the y axis
_NONE = (0.0, 0.0, 0.0)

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
        # Frame E (= S), the hand box spans z = 0 .. 0.06.
        "hand": [
            ("box", HAND_SIZE, HAND_COM, _NONE, "rmfc_blue", True),
        ],
    }


def _geometry_xml(kind: str, dims) -> str:
    if kind == "box":
        return f'<box size="{_v(dims)}"/>'
    if kind == "cylinder":
        return f'<cylinder radius="{_f(dims[0])}" length="{_f(dims[1])}"/>'
    if kind == "sphere":
        return f'<sphere radius="{_f(dims[0])}"/>'
    raise ValueError(kind)


def _link_xml(name: str, mass: float, com, inertia, shapes) -> str:
    ixx, iyy, izz = inertia
    out = [f'  <link name="{name}">',
           "    <inertial>",
           f'      <origin xyz="{_v(com)}" rpy="0 0 0"/>',
           f'      <mass value="{_f(mass)}"/>',
           f'      <inertia ixx="{_f(ixx)}" ixy="0" ixz="0" iyy="{_f(iyy)}" iyz="0"'
           f' izz="{_f(izz)}"/>',
           "    </inertial>"]
    for k, (kind, dims, xyz, rpy, material, collide) in enumerate(shapes):
        geom = _geometry_xml(kind, [round(x, 9) for x in dims])
        xyz = [round(x, 9) for x in xyz]
        origin = f'<origin xyz="{_v(xyz)}" rpy="{_v(rpy)}"/>'
        out += [f'    <visual name="{name}_visual{k}">',
                f"      {origin}",
                f"      <geometry>{geom}</geometry>",
                f'      <material name="{material}"/>',
                "    </visual>"]
        if collide:
            out += [f'    <collision name="{name}_collision{k}">',
                    f"      {origin}",
                    f"      <geometry>{geom}</geometry>",
                    "    </collision>"]
    out.append("  </link>")
    return "\n".join(out)


def _joint_xml(j: DHJoint, parent: str) -> str:
    if j.type not in ("R", "P"):
        raise ValueError(f"{j.name}: type must be 'R' or 'P', got {j.type!r}")
    if j.type == "R" and j.a != 0.0:
        # Rz(q) would then not commute with Tx(a): the URDF link frame could not be the
        # DH frame. Not needed for the Stanford arm.
        raise NotImplementedError(f"{j.name}: revolute joint with a != 0")
    c, s = math.cos(j.theta_offset), math.sin(j.theta_offset)
    xyz = (j.a * c, j.a * s, j.d)  # Rz(off) Tz(d) Tx(a)
    rpy = (j.alpha, 0.0, j.theta_offset)  # Rz(off) Rx(alpha)
    axis = (0.0, math.sin(j.alpha), math.cos(j.alpha))  # Rx(-alpha) z, in the child frame
    kind = "prismatic" if j.is_prismatic else "revolute"
    if j.is_prismatic:
        var = f"d = q{_offset_text(j.d, 'm')} (m), theta = {_angle_text(j.theta_offset)}"
    else:
        var = f"theta = q{_offset_text(j.theta_offset, 'rad')} (rad), d = {_f(j.d)} m"
    return "\n".join([
        f"  <!-- {j.name}: {var}, a = {_f(j.a)} m, alpha = {_angle_text(j.alpha)};"
        f" child frame = DH frame {j.name.removeprefix('joint')} -->",
        f'  <joint name="{j.name}" type="{kind}">',
        f'    <parent link="{parent}"/>',
        f'    <child link="{j.link}"/>',
        f'    <origin xyz="{_v(xyz)}" rpy="{_v(rpy)}"/>',
        f'    <axis xyz="{_v(axis)}"/>',
        f'    <limit lower="{_f(j.lower)}" upper="{_f(j.upper)}" effort="{_f(EFFORT_LIMIT)}"'
        f' velocity="{_f(j.velocity_limit)}"/>',
        "  </joint>",
    ])


def _transmission_xml(j: DHJoint, actuator: str) -> str:
    return "\n".join([
        f'  <transmission name="{j.name}_transmission">',
        "    <type>transmission_interface/SimpleTransmission</type>",
        f'    <joint name="{j.name}">',
        "      <hardwareInterface>EffortJointInterface</hardwareInterface>",
        "    </joint>",
        f'    <actuator name="{actuator}">',
        f"      <!-- reflected rotor inertia, {'kg' if j.is_prismatic else 'kg m^2'} -->",
        f'      <drake:rotor_inertia value="{_f(j.rotor_inertia)}"/>',
        '      <drake:gear_ratio value="1"/>',
        "    </actuator>",
        "  </transmission>",
    ])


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
  axes (spec table). Reflected rotor inertias via drake:rotor_inertia (gear ratio 1;
  kg for the prismatic joint 3). The hand is a {hm} kg solid box {hx} x {hy} x {hz} m
  on the flange axis, spanning z = 0 .. {hz} in E.
-->
<robot name="stanford_arm" xmlns:drake="http://drake.mit.edu">"""


def urdf_text() -> str:
    """The Stanford arm URDF, generated from ``DH_TABLE``."""
    parts = [_HEADER.format(h=_f(PEDESTAL_HEIGHT), e=_f(FLANGE_OFFSET), hm=_f(HAND_MASS),
                            hx=_f(HAND_SIZE[0]), hy=_f(HAND_SIZE[1]), hz=_f(HAND_SIZE[2]))]
    for name, rgba in MATERIALS.items():
        parts.append(f'  <material name="{name}"><color rgba="{_v(rgba)}"/></material>')
    shapes = _shapes()

    # Pedestal: nominal solid cylinder inertia (irrelevant: welded to the world).
    r, ln = 0.09, PEDESTAL_HEIGHT
    i_xy = BASE_MASS * (3 * r * r + ln * ln) / 12
    parts.append("  <!-- base = DH frame 0 = task frame W (foot of the pedestal) -->")
    parts.append(_link_xml("base", BASE_MASS, (0.0, 0.0, ln / 2),
                           (i_xy, i_xy, BASE_MASS * r * r / 2), shapes["base"]))
    parent = "base"
    for j, actuator in zip(DH_TABLE, ACTUATOR_NAMES):
        parts.append(_joint_xml(j, parent))
        parts.append(_link_xml(j.link, j.mass, j.com, j.inertia, shapes[j.link]))
        parent = j.link

    parts.append(
        f"  <!-- {HAND_JOINT_NAME}: hand frame = flange E = DH frame 6 * Tz({_f(FLANGE_OFFSET)}),"
        " also the wrist-sensor frame S -->")
    parts.append("\n".join([
        f'  <joint name="{HAND_JOINT_NAME}" type="fixed">',
        f'    <parent link="{parent}"/>',
        '    <child link="hand"/>',
        f'    <origin xyz="0 0 {_f(FLANGE_OFFSET)}" rpy="0 0 0"/>',
        "  </joint>",
    ]))
    parts.append(_link_xml("hand", HAND_MASS, HAND_COM, HAND_INERTIA, shapes["hand"]))

    for j, actuator in zip(DH_TABLE, ACTUATOR_NAMES):
        parts.append(_transmission_xml(j, actuator))

    # Self-collision between the arm's own bodies is never wanted (the boom slides
    # through the sleeve, the wrist nests in the boom tip).
    parts.append('  <drake:collision_filter_group name="stanford_arm_self">')
    parts += [f'    <drake:member link="{name}"/>' for name in LINK_NAMES]
    parts.append('    <drake:ignored_collision_filter_group name="stanford_arm_self"/>')
    parts.append("  </drake:collision_filter_group>")
    parts.append("</robot>")
    return "\n".join(parts) + "\n"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("-o", "--output", type=Path, default=URDF_PATH,
                    help=f"output URDF (default: {URDF_PATH})")
    args = ap.parse_args(argv)
    args.output.write_text(urdf_text())
    print(f"wrote {args.output}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
