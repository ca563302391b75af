"""URDF text shared by rmfc's model generators (Stanford arm, iiwa-like arm, chains).

Every generated arm follows the same conventions, which live here once: numbers written
as their shortest round-trip text, links with an inertial block and visual/collision
shapes, revolute/prismatic joints with generous effort limits, the reflected rotor
inertia as a ``drake:rotor_inertia`` transmission (gear ratio 1), the 0.5 kg hand welded
at the flange (its link frame is the flange E = the wrist-sensor frame S), the shared
colours, and one collision filter group holding every link of the arm.

A shape is ``(kind, dims, xyz, rpy, material, collide)`` in its link frame:
``box`` dims = (x, y, z); ``cylinder`` dims = (radius, length), axis along z of its
origin frame; ``sphere`` dims = (radius,).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

DEG = math.pi / 180.0

#: URDF effort limit (N m or N) of every joint; large so that it never saturates.
EFFORT_LIMIT = 1.0e4

#: The hand (docs/algorithm.md, section 10; open in the paper): solid box on the flange axis.
HAND_MASS = 0.5
HAND_SIZE = (0.05, 0.05, 0.06)  # m, along x, y, z of E
HAND_COM = (0.0, 0.0, HAND_SIZE[2] / 2)  # in E: the box spans z = 0 .. 0.06
HAND_INERTIA = (  # solid box about its centre, axes of E
    HAND_MASS * (HAND_SIZE[1] ** 2 + HAND_SIZE[2] ** 2) / 12,
    HAND_MASS * (HAND_SIZE[0] ** 2 + HAND_SIZE[2] ** 2) / 12,
    HAND_MASS * (HAND_SIZE[0] ** 2 + HAND_SIZE[1] ** 2) / 12,
)
#: Name of the fixed joint between the last link and the hand: the wrist sensor.
HAND_JOINT_NAME = "wrist_sensor_weld"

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

Y_AXIS = (math.pi / 2, 0.0, 0.0)  # rpy that turns a cylinder's axis onto the y axis
NO_ROTATION = (0.0, 0.0, 0.0)


@dataclass(frozen=True)
class DHJoint:
    """One row of a standard-DH table (joint i, link i)."""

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


def solid_cylinder_inertia(mass: float, radius: float, length: float, axis: int):
    """(Ixx, Iyy, Izz) (kg m^2) of a solid cylinder about its centre; ``axis`` 0, 1 or 2
    is the coordinate axis it lies along."""
    across = mass * (3 * radius**2 + length**2) / 12
    return tuple(mass * radius**2 / 2 if k == axis else across for k in range(3))


def fmt(x: float) -> str:
    """Shortest round-trip text of a float (exact after parsing)."""
    if abs(x) < 1e-15:
        x = 0.0
    return repr(float(x))


def vec(xs) -> str:
    return " ".join(fmt(x) for x in xs)


def _angle_text(x: float) -> str:
    for k, txt in ((0.0, "0"), (0.5, "pi/2"), (-0.5, "-pi/2"), (1.0, "pi"), (-1.0, "-pi")):
        if x == k * math.pi:
            return txt
    return f"{fmt(x)} rad"


def _offset_text(x: float, unit: str) -> str:
    if x == 0.0:
        return ""
    txt = _angle_text(x) if unit == "rad" else f"{fmt(x)} m"
    return f" - {txt[1:]}" if txt.startswith("-") else f" + {txt}"


def materials_xml() -> list[str]:
    return [f'  <material name="{name}"><color rgba="{vec(rgba)}"/></material>'
            for name, rgba in MATERIALS.items()]


def _geometry_xml(kind: str, dims) -> str:
    if kind == "box":
        return f'<box size="{vec(dims)}"/>'
    if kind == "cylinder":
        return f'<cylinder radius="{fmt(dims[0])}" length="{fmt(dims[1])}"/>'
    if kind == "sphere":
        return f'<sphere radius="{fmt(dims[0])}"/>'
    raise ValueError(kind)


def link_xml(name: str, mass: float, com, inertia, shapes) -> str:
    """A link with its mass, COM and principal inertia (about the COM, link axes)."""
    ixx, iyy, izz = inertia
    out = [f'  <link name="{name}">',
           "    <inertial>",
           f'      <origin xyz="{vec(com)}" rpy="0 0 0"/>',
           f'      <mass value="{fmt(mass)}"/>',
           f'      <inertia ixx="{fmt(ixx)}" ixy="0" ixz="0" iyy="{fmt(iyy)}" iyz="0"'
           f' izz="{fmt(izz)}"/>',
           "    </inertial>"]
    for k, (kind, dims, xyz, rpy, material, collide) in enumerate(shapes):
        geom = _geometry_xml(kind, [round(x, 9) for x in dims])
        xyz = [round(x, 9) for x in xyz]
        origin = f'<origin xyz="{vec(xyz)}" rpy="{vec(rpy)}"/>'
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


def joint_xml(name: str, kind: str, parent: str, child: str, xyz, rpy, axis,
              lower: float, upper: float, velocity: float) -> str:
    """A revolute or prismatic joint; ``axis`` is in the child (= joint) frame."""
    return "\n".join([
        f'  <joint name="{name}" type="{kind}">',
        f'    <parent link="{parent}"/>',
        f'    <child link="{child}"/>',
        f'    <origin xyz="{vec(xyz)}" rpy="{vec(rpy)}"/>',
        f'    <axis xyz="{vec(axis)}"/>',
        f'    <limit lower="{fmt(lower)}" upper="{fmt(upper)}" effort="{fmt(EFFORT_LIMIT)}"'
        f' velocity="{fmt(velocity)}"/>',
        "  </joint>",
    ])


def dh_joint_xml(j: DHJoint, parent: str) -> str:
    """Joint i of a standard-DH table, whose child link frame is DH frame i.

    With ``a_i = 0`` a revolute joint's ``Rz(q_i)`` commutes with ``Tz(d_i)``, so
    ``T_{i-1,i}(q) = [Rz(off) Tz(d) Tx(a) Rx(alpha)] * Rot(u, q)``, u = Rx(-alpha) z:
    a fixed origin (xyz, rpy = (alpha, 0, off)) and the axis u in the child frame.
    A prismatic joint's translation commutes with any fixed translation.
    """
    if j.type not in ("R", "P"):
        raise ValueError(f"{j.name}: type must be 'R' or 'P', got {j.type!r}")
    if j.type == "R" and j.a != 0.0:
        # Rz(q) would then not commute with Tx(a): the link frame could not be the DH frame.
        raise NotImplementedError(f"{j.name}: revolute joint with a != 0")
    c, s = math.cos(j.theta_offset), math.sin(j.theta_offset)
    xyz = (j.a * c, j.a * s, j.d)  # Rz(off) Tz(d) Tx(a)
    rpy = (j.alpha, 0.0, j.theta_offset)  # Rz(off) Rx(alpha)
    axis = (0.0, math.sin(j.alpha), math.cos(j.alpha))  # Rx(-alpha) z, in the child frame
    if j.is_prismatic:
        var = f"d = q{_offset_text(j.d, 'm')} (m), theta = {_angle_text(j.theta_offset)}"
    else:
        var = f"theta = q{_offset_text(j.theta_offset, 'rad')} (rad), d = {fmt(j.d)} m"
    comment = (f"  <!-- {j.name}: {var}, a = {fmt(j.a)} m, alpha = {_angle_text(j.alpha)};"
               f" child frame = DH frame {j.name.removeprefix('joint')} -->")
    kind = "prismatic" if j.is_prismatic else "revolute"
    return "\n".join([comment, joint_xml(j.name, kind, parent, j.link, xyz, rpy, axis,
                                         j.lower, j.upper, j.velocity_limit)])


def transmission_xml(joint: str, actuator: str, rotor_inertia: float,
                     prismatic: bool = False) -> str:
    """The actuator of ``joint`` with its reflected rotor inertia (gear ratio 1)."""
    return "\n".join([
        f'  <transmission name="{joint}_transmission">',
        "    <type>transmission_interface/SimpleTransmission</type>",
        f'    <joint name="{joint}">',
        "      <hardwareInterface>EffortJointInterface</hardwareInterface>",
        "    </joint>",
        f'    <actuator name="{actuator}">',
        f"      <!-- reflected rotor inertia, {'kg' if prismatic else 'kg m^2'} -->",
        f'      <drake:rotor_inertia value="{fmt(rotor_inertia)}"/>',
        '      <drake:gear_ratio value="1"/>',
        "    </actuator>",
        "  </transmission>",
    ])


def hand_xml(parent: str, flange_offset: float) -> str:
    """The hand link welded to ``parent`` by ``HAND_JOINT_NAME``: its frame is the
    flange E, ``parent``'s frame translated ``flange_offset`` (m) along its z."""
    weld = "\n".join([
        f'  <joint name="{HAND_JOINT_NAME}" type="fixed">',
        f'    <parent link="{parent}"/>',
        '    <child link="hand"/>',
        f'    <origin xyz="0 0 {fmt(flange_offset)}" rpy="0 0 0"/>',
        "  </joint>",
    ])
    box = [("box", HAND_SIZE, HAND_COM, NO_ROTATION, "rmfc_blue", True)]
    return "\n".join([weld, link_xml("hand", HAND_MASS, HAND_COM, HAND_INERTIA, box)])


def collision_filter_xml(group: str, links) -> str:
    """One group of all ``links`` that ignores itself: no self-collision in the arm."""
    return "\n".join([
        f'  <drake:collision_filter_group name="{group}">',
        *[f'    <drake:member link="{name}"/>' for name in links],
        f'    <drake:ignored_collision_filter_group name="{group}"/>',
        "  </drake:collision_filter_group>",
    ])


def write_main(description: str, urdf_text, default_path, argv=None) -> int:
    """The command line of a model generator: write ``urdf_text()`` to a file."""
    import argparse
    from pathlib import Path

    ap = argparse.ArgumentParser(description=description)
    ap.add_argument("-o", "--output", type=Path, default=default_path,
                    help=f"output URDF (default: {default_path})")
    args = ap.parse_args(argv)
    args.output.write_text(urdf_text())
    print(f"wrote {args.output}")
    return 0
