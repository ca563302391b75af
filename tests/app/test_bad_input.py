"""Bad input: one line `rmfc: error: <where>: <what>`, exit 2, nothing written."""

import re

import pytest

from rmfc.app.cli import main
from helpers import REPO
from rmfc.models import MODELS_DIR

TILTED = "[[0.0, 1.0, 0.0, 30], [0.6, 0.0, 0.8, 10], [0.8, 0.0, -0.6, 2]]"  # POSC1


def _two_points(second: str, segment_time: float = 1.0) -> str:
    return (f"trajectory:\n  segment_time: {segment_time}\n  set_points:\n    - {{name: A, rows: {TILTED}}}\n"
            f"    - {{name: B, rows: {second}}}\n")


# POSC1 turned 70 deg about its own x: the wrist would need more than 135 deg.
TURNED = (
    "[[0, 0.342020143, -0.939692621, 30], [0.6, 0.751754097, 0.273616115, 10],"
    " [0.8, -0.563815572, -0.205212086, 2]]"
)

CASES = {
    "unknown key": ("controller:\n  wm: 10\n", "controller.wm: unknown key"),
    "wrong type": ("controller:\n  N: two\n", "controller.N: expected int, got 'two'"),
    "missing field": ("trajectory:\n  set_points:\n    - {name: A}\n    - {name: B}\n", "trajectory.set_points[0] (A).rows: missing required field"),
    "seed POSC3": (_two_points("[[0, 1, 0, 30], [-0.8, 0, -0.6, -10], [-0.6, 0, -0.8, 4]]"), "trajectory.set_points[1] (B): rotation is not a rotation"),
    "det -1": (_two_points("[[0, 1, 0, 30], [1, 0, 0, 10], [0, 0, 1, 2]]"), "(B): rotation is not a rotation (max |R R^T - I| = 0, det = -1)"),
    "out of reach": (_two_points("[[0, 1, 0, 90], [0.6, 0, 0.8, 10], [0.8, 0, -0.6, 2]]", 3.0), "trajectory: between A and B, t = 1.25 s: joint3 passes its limit by 0.0010 m"),
    "too fast": (_two_points("[[0, 1, 0, 90], [0.6, 0, 0.8, 10], [0.8, 0, -0.6, 2]]"), "trajectory: between A and B, t = 0.25 s: joint3 speed 1.013 m/s passes its limit 1.000 m/s"),
    "joint limit on the path": (_two_points(TURNED), "trajectory: between A and B, t = 0.86 s: joint5 passes its limit by 0.22 deg"),
    "negative mass": ("payload:\n  mass: -1.0\n", "payload.mass: must be in [0, 1000] kg, got -1"),
    "invalid inertia": ("payload:\n  mass: 3.0\n  inertia: [0.001, 0.001, 0.01]\n", "payload.inertia: [0.001, 0.001, 0.01] is not physically valid"),
    "inertia without a mass": ("payload:\n  inertia: [0.01, 0.01, 0.01]\n", "payload.inertia: given for a payload of mass 0"),
    "wn <= 0": ("controller:\n  wn: 0.0\n", "controller.wn: must be in (0, 10000] rad/s, got 0"),
    "NaN": ("payload:\n  mass: .nan\n", "payload.mass: must be a finite number"),
    "infinite list item": ("controller:\n  p_SC: [0.0, .inf, 0.1]\n", "controller.p_SC[1]: must be a finite number"),
    "scalar for a list": ("controller:\n  p_SC: 0.1\n", "controller.p_SC: expected a list, got 0.1"),
    "duplicate key": ("payload:\n  mass: 1.0\n  mass: 2.0\n", "payload.mass: duplicate key (lines 2 and 3)"),
    "duplicate key in a list": ("trajectory:\n  set_points:\n  - {name: A, name: B}\n", "trajectory.set_points[0].name: duplicate key (lines 3 and 3)"),
    "key of another kind": ("controller: !Osc\n  N: 2\n", "controller.N: unknown key for Osc"),
    "a float for an int": ("controller:\n  N: 2.0\n", "controller.N: expected int, got 2.0"),
    "a tag without a mapping": ("controller:\n  servo: !Pid\n", "controller.servo: !Pid needs a mapping after it: !Pid {}"),
    "a tag against its mapping": ("controller:\n  servo: !Pid{integral_time: 0.5}\n", "a tag needs a space before '{': `!Pid {`"),
    "an old key": ("controller:\n  loop_gain: fixed\n", "controller.loop_gain: an old key; now controller.estimator"),
    "huge segment": ("trajectory:\n  segment_time: 1.0e+300\n", "trajectory.segment_time: must be in [0, 600] s, got 1e+300"),
    "N too big": ("controller:\n  N: 3\n", "controller.N: must be in 1..2, got 3"),
    "periods": ("controller:\n  servo_period: 0.0025\n", "controller.servo_period: 0.0025 s is not a multiple of sensor.period (0.001 s)"),
    "short segment": ("trajectory:\n  segment_time: 0.3\n", "trajectory.segment_time: 0.3 s is shorter than twice the transition time (0.2 s)"),
    "no model file": ("plant:\n  model: nope.urdf\n", "plant.model: nope.urdf: no such file"),
    "no frame": ("plant:\n  hand_body: gripper\n", "plant.hand_body: no body or frame named 'gripper' in the model"),
    "broken URDF": ("plant:\n  model: broken.urdf\n", "broken.urdf: mismatched tag: line 1, column 40"),
    "no transmissions": ("plant:\n  model: bare.urdf\n", "bare.urdf: joint(s) without an actuator: joint1, joint2, joint3, joint4, joint5, joint6"),
    "no effort limits": ("plant:\n  model: unlimited.urdf\n", "unlimited.urdf: no effort limit on joint1, joint2"),
    "initial_q length": ("plant:\n  initial_q: [0.0, 1.0]\n", "plant.initial_q: needs 6 numbers (the model's joints), got 2"),
}
ARM = (MODELS_DIR / "stanford_arm.urdf").read_text()
CONTACT = (REPO / "scenarios" / "contact.yaml").read_text()


def _contact(text: str = CONTACT, **changes) -> str:
    """The shipped contact task with ``changes`` to its contact section (YAML flow values)."""
    for key, value in changes.items():
        text, found = re.subn(rf"^  {key}: .*$", f"  {key}: {value}", text, flags=re.M)
        text = text if found else text + f"  {key}: {value}\n"
    return text


CASES.update({
    "a face out of reach": (_contact(position="[0.75, 0.25, -2.0]"), "trajectory: contact phase approach, t = "),
    "a probe inside the face": (_contact(position="[0.75, 0.25, 0.025]"), "contact: the probe starts inside the face: its surface is 5.0 mm below"),
    "a slide off the face": (_contact(slide="[0.3, 0.0]"), "contact.slide: the slide's end is off the face"),
    "a force beyond the sensor's range": (_contact(force="500.0", stiffness="1.0e5"), "contact.force: 500 N with the load's weight (4.9 N) is beyond the wrist sensor's range, 400 N"),
    "a force beyond the torque limits": (
        "plant:\n  torque_limits: [1000, 150, 1000, 1000, 1000, 1000]\nreflexes:\n  max_force: 1000.0\n" + _contact(force="300.0", stiffness="1.0e5"),
        "contact.force: 300 N at the nominal contact needs 191.7 N m (N) on joint2, beyond its torque limit 150"),
    "a force that presses the probe deeper than its radius": (_contact(force="300.0", stiffness="2.0e+4"), (
        "contact.force: 300 N on a face of 20000 N/m (contact.stiffness) presses the probe 15.0 mm in at rest, "
        "deeper than its radius (contact.probe_radius 10 mm): its centre, the control point, would be inside the face")),
    "a damping time the servo period cannot sample": (_contact(damping_time="0.0009"), (
        "contact.damping_time: 0.0009 s: C's velocity is damped once per servo period (controller.servo_period "
        "0.002 s), and that damping grows the velocity unless servo_period < 2 damping_time")),
    "a contact task with the paper's sensor": ("sensor:\n  model: paper\n" + CONTACT,
                                                "sensor.model: paper: a contact task needs the physical sensor"),
    "a contact task for a controller without a force loop": (
        CONTACT[:CONTACT.index("controller:")] + "controller: !JtGravity\n  p_SC: [0.0, 0.0, 0.2]\n"
        + CONTACT[CONTACT.index("contact: !Surface"):],
        "contact.push_depth: 0: controller !JtGravity has no force loop"),
    "a payload that would touch the face before the probe": (
        "payload:\n  mass: 3.0\n  p_SP: [0.0, 0.0, 0.17]\n" + _contact(stiffness="2.0e+4"),  # a foam face: 0.5 mm
        "payload.p_SP: [0.0, 0.0, 0.17]: the cube (edge 0.1016 m) would touch the face: its "
        "lowest corner starts 9.2 mm above the face, the probe 20.0 mm, and the probe goes 0.5 mm in"),
    "a contact task with two set points": (CONTACT.replace(
        "      rows: [[0, 1, 0, 0.70], [1, 0, 0, 0.20], [0, 0, -1, 0.03]]\n",
        "      rows: [[0, 1, 0, 0.70], [1, 0, 0, 0.20], [0, 0, -1, 0.03]]\n    - {name: B, rows: [[0, 1, 0, 0.70], [1, 0, 0, 0.20], [0, 0, -1, 0.05]]}\n", 1),
        "trajectory.set_points: a contact task starts at one set point (its phases make the path), got 2"),
})


@pytest.mark.parametrize("case", CASES)
def test_bad_input_is_one_line_exit_2_and_nothing_written(case, tmp_path, monkeypatch, capsys):
    text, message = CASES[case]
    monkeypatch.chdir(tmp_path)
    (tmp_path / "broken.urdf").write_text("<robot name='x'><link name='a'><joint></robot>")
    (tmp_path / "bare.urdf").write_text(re.sub(r"<transmission.*?</transmission>", "", ARM, flags=re.S))
    (tmp_path / "unlimited.urdf").write_text(re.sub(r' effort="[^"]*"', "", ARM))
    (tmp_path / "bad.yaml").write_text(text)
    assert main(["run", "bad.yaml", "--out", "out"]) == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1, lines
    assert lines[0].startswith("rmfc: error: bad.yaml: "), lines[0]
    assert message in lines[0], lines[0]
    assert not (tmp_path / "out").exists()
