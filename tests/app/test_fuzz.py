"""Property-based fuzzing of the scenario and sweep schemas and of model structure.

Every generated input either builds its diagram (``rmfc check``) or exits 2 with one line
``rmfc: error: <file>: <key>: <what>``: never a traceback, a C++ assertion or exit 1, and
nothing written. Derandomized, so CI sees the same cases every run.
"""

import collections
import contextlib
import copy
import io
import math
import re
from pathlib import Path

import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from pydrake.common.yaml import yaml_dump

from rmfc.app.cli import main
from rmfc.models import MODELS_DIR
from rmfc.scenario import Scenario
from rmfc.schema import TAG, record

FUZZ = settings(
    derandomize=True, database=None, deadline=None, print_blob=True,
    suppress_health_check=[HealthCheck.too_slow],
)
ERROR_LINE = re.compile(r"^rmfc: error: (?P<file>\S+): (?P<key>[^:]+): (?P<what>.+)$")


def _base() -> dict:
    """The paper's scenario as YAML data, on a short path (2 s, within the joints' speed limits) so that builds are quick."""
    data = record(Scenario(), TAG)  # each section chosen by tag carries it as Drake's data does
    data["trajectory"].update(segment_time=0.6, transition_time=0.1, settle_time=0.0)
    return data


BASE = _base()


def _leaves(node, path=()):
    """Every key path of the nested mapping, down to scalars and lists."""
    if isinstance(node, dict):
        for key, value in node.items():
            if key != TAG:
                yield path + (key,)
                yield from _leaves(value, path + (key,))
    elif isinstance(node, list) and node and isinstance(node[0], dict):
        for i, item in enumerate(node):
            yield from _leaves(item, path + (i,))


PATHS = sorted(set(_leaves(BASE)), key=str)
SPECIAL = [0, 0.0, -1, -1.0, -1e-9, 1e-300, 1e300, -1e300, math.nan, math.inf, -math.inf, 1, 2, 3, 2.0, 1.999]
VALUES = st.one_of(
    st.sampled_from(SPECIAL),
    st.integers(-5, 100),
    st.floats(allow_nan=True, allow_infinity=True, width=32),
    st.text(max_size=4),
    st.booleans(),
    st.none(),
    st.builds(dict),  # a fresh {} each time: the edits mutate what they draw
    st.lists(st.sampled_from([0.0, 1.0, -1.0, 0.5, math.nan]), max_size=7),
    st.lists(st.lists(st.sampled_from([0.0, 1.0, 0.6, 0.8, 30.0]), max_size=5), max_size=4),
)




def _node(data, path):
    for key in path:
        data = data[key]
    return data


@st.composite
def mutations(draw):
    """The base scenario with one to three edits: a key set, removed or added, the set
    points emptied or made degenerate, or the controller tagged as another kind."""
    data = copy.deepcopy(BASE)
    for _ in range(draw(st.integers(1, 3))):
        path = draw(st.sampled_from(PATHS))
        *parents, leaf = path
        try:
            parent = _node(data, parents)
        except (KeyError, IndexError, TypeError):
            continue
        if isinstance(parent, list) and not (isinstance(leaf, int) and leaf < len(parent)):
            continue
        if not isinstance(parent, (dict, list)):
            continue
        edit = draw(st.sampled_from(["set", "set", "set", "delete", "extra", "points", "tag"]))
        if edit == "set":
            parent[leaf] = draw(VALUES)
        elif edit == "delete" and isinstance(parent, dict):
            parent.pop(leaf, None)
        elif edit == "extra" and isinstance(parent, dict):
            parent[draw(st.sampled_from(["bogus", "Name", "n", "kind"]))] = draw(VALUES)
        elif edit == "points":
            points = data["trajectory"].get("set_points") if isinstance(data.get("trajectory"), dict) else None
            if isinstance(points, list) and points and isinstance(points[0], dict):
                choice = draw(st.sampled_from(["empty", "one", "same", "far", "flip"]))
                data["trajectory"]["set_points"] = {
                    "empty": [], "one": points[:1], "same": [points[0], copy.deepcopy(points[0])],
                    "far": [points[0], {"name": "F", "rows": [[0, 1, 0, 300], [0.6, 0, 0.8, 10], [0.8, 0, -0.6, 2]]}],
                    "flip": [points[0], {"name": "X", "rows": [[0, 1, 0, 30], [0.6, 0, -0.8, 10], [0.8, 0, 0.6, 2]]}],
                }[choice]
        elif edit == "tag" and isinstance(data.get("controller"), dict):
            tag = draw(st.sampled_from(["!Rmfc", "!Osc", "!JtGravity", "!JointInverseDynamics", "!Pid"]))
            data["controller"] = {**data["controller"], TAG: tag}
        elif edit == "tag" and isinstance(parent, dict) and isinstance(parent.get(leaf), dict):
            # a section retagged: another block for its slot, or a tag that is none
            tag = draw(st.sampled_from(["!Pid", "!LoadMatched", "!Weigh", "!CappedZeta", "!DynamicNullSpace", "!Osc"]))
            parent[leaf] = {**parent[leaf], TAG: tag}
    return data


def _check(path: Path, cwd: Path, monkeypatch, *flags):
    """(exit code, stdout, stderr) of ``rmfc check path`` in this process."""
    monkeypatch.chdir(cwd)
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main(["check", str(path), *flags])
    return code, out.getvalue(), err.getvalue()


def _assert_runs_or_refuses(path: Path, monkeypatch, *flags) -> int:
    before = sorted(path.parent.iterdir())
    code, out, err = _check(path, path.parent, monkeypatch, *flags)
    assert sorted(path.parent.iterdir()) == before, "rmfc check wrote something"
    if code == 0:
        assert out.startswith(f"rmfc: {path}: ok ("), out
        return 0
    lines = [line for line in err.splitlines() if not line.startswith("WARNING:drake:")]
    assert code == 2 and len(lines) == 1, (code, err)
    match = ERROR_LINE.match(lines[0])
    assert match and match["file"] == str(path), lines[0]
    return 2


def _fuzz(strategy, max_examples: int, one_case) -> collections.Counter:
    """Runs ``one_case(example)`` on ``max_examples`` derandomized examples; counts the
    exit codes it returns."""
    counts = collections.Counter()

    @settings(FUZZ, max_examples=max_examples)
    @given(example=strategy)
    def case(example):
        counts[one_case(example)] += 1

    case()
    return counts


def test_every_scenario_builds_or_is_refused_in_one_line(tmp_path, monkeypatch):
    path = tmp_path / "s.yaml"

    def one_case(data):
        path.write_text(yaml_dump(data))
        return _assert_runs_or_refuses(path, monkeypatch)

    counts = _fuzz(mutations(), SCENARIO_CASES, one_case)
    print(f"scenario fuzz: {sum(counts.values())} cases, {counts[0]} built, {counts[2]} refused")
    assert sum(counts.values()) >= SCENARIO_CASES * 0.95  # hypothesis may skip a few duplicates
    assert counts[0] >= 0.05 * SCENARIO_CASES and counts[2] >= 0.5 * SCENARIO_CASES, counts


SCENARIO_CASES = 1600


OVERRIDE_KEYS = [".".join(map(str, p)) for p in PATHS if not any(isinstance(k, int) for k in p)]
OVERRIDE_KEYS += ["controller.kind", "controler.N", "payload", "name"]


VALID_AXES = {
    "payload.mass": [0.0, 1.0, 3.0], "controller.N": [1, 2], "sensor.model": ["physical", "paper"],
    "controller.wn": [5.0, 10.0], "sensor.dropout_probability": [0.0, 0.5],
}


@st.composite
def sweeps(draw):
    """A valid sweep on the short base, then (mostly) one to three wild edits of it: keys
    and values from anywhere, a missing or scalar list, an unknown key, a bad run name."""
    def overrides(size):
        keys = draw(st.lists(st.sampled_from(OVERRIDE_KEYS), min_size=1, max_size=size, unique=True))
        return {k: draw(st.one_of(VALUES, st.sampled_from(["osc", "rmfc", "jt_gravity", 1.0, 2]))) for k in keys}

    axes = draw(st.lists(st.sampled_from(sorted(VALID_AXES)), max_size=2, unique=True))
    data = {"name": "f", "base": "base.yaml", "grid": {k: VALID_AXES[k] for k in axes}}
    data["variants"] = draw(st.sampled_from([[], [{"controller.kind": "osc"}], [{"controller.N": 1}, {}]]))
    for _ in range(draw(st.integers(0, 3))):
        edit = draw(st.sampled_from(["name", "grid", "grid value", "variants", "run_name", "extra"]))
        if edit == "name":
            data["name"] = draw(st.sampled_from(["", 3, None, "a/b"]))
        elif edit == "grid":
            data["grid"].update({k: [v] for k, v in overrides(2).items()})
        elif edit == "grid value" and data["grid"]:
            data["grid"][draw(st.sampled_from(sorted(data["grid"])))] = draw(st.one_of(VALUES, st.builds(list)))
        elif edit == "variants":
            data["variants"] = draw(st.one_of(st.lists(st.builds(lambda: overrides(2)), max_size=2), VALUES))
        elif edit == "run_name":
            data["run_name"] = draw(st.sampled_from(["{s.name}_{s.payload.mass:g}", "{s.nope}", "{0}", "{s.name:d}", "{"]))
        else:
            data[draw(st.sampled_from(["gird", "runs", "base"]))] = draw(VALUES)
    return data


def test_every_sweep_loads_or_is_refused_in_one_line(tmp_path, monkeypatch):
    (tmp_path / "base.yaml").write_text(yaml_dump(BASE))
    path = tmp_path / "sweep.yaml"

    def one_case(data):
        path.write_text(yaml.safe_dump(data, sort_keys=False))
        return _assert_runs_or_refuses(path, monkeypatch, "--sweep")

    counts = _fuzz(sweeps(), SWEEP_CASES, one_case)
    print(f"sweep fuzz: {sum(counts.values())} cases, {counts[0]} loaded, {counts[2]} refused")
    assert counts[0] >= 0.05 * SWEEP_CASES and counts[2] >= 0.3 * SWEEP_CASES, counts


SWEEP_CASES = 250
ARM = (MODELS_DIR / "stanford_arm.urdf").read_text()


def _nth(pattern: str, text: str, n: int, replace) -> str:
    """``text`` with the n-th match of ``pattern`` (mod their count) replaced."""
    found = list(re.finditer(pattern, text, flags=re.S))
    if not found:
        return text
    m = found[n % len(found)]
    return text[: m.start()] + replace(m) + text[m.end():]


MODEL_EDITS = {
    "drop a transmission": lambda t, n, v: _nth(r"<transmission.*?</transmission>", t, n, lambda m: ""),
    "drop an effort limit": lambda t, n, v: _nth(r' effort="[^"]*"', t, n, lambda m: ""),
    "drop a limit": lambda t, n, v: _nth(r"<limit[^>]*/>", t, n, lambda m: ""),
    "set a mass": lambda t, n, v: _nth(r'<mass value="[^"]*"', t, n, lambda m: f'<mass value="{v}"'),
    "set an inertia": lambda t, n, v: _nth(r'ixx="[^"]*"', t, n, lambda m: f'ixx="{v}"'),
    "zero an axis": lambda t, n, v: _nth(r'<axis xyz="[^"]*"', t, n, lambda m: '<axis xyz="0 0 0"'),
    "fix a joint": lambda t, n, v: _nth(r'type="(revolute|prismatic)"', t, n, lambda m: 'type="fixed"'),
    "free a joint": lambda t, n, v: _nth(r'type="revolute"', t, n, lambda m: 'type="continuous"'),
    "rename the hand": lambda t, n, v: t.replace('name="hand"', 'name="gripper"'),
    "cut the file": lambda t, n, v: t[: len(t) * (n % 10 + 1) // 11],
}


@st.composite
def models(draw):
    text = ARM
    for _ in range(draw(st.integers(1, 3))):
        edit = draw(st.sampled_from(sorted(MODEL_EDITS)))
        value = draw(st.sampled_from(["0", "-1", "nan", "inf", "1e300", "1e-12", "abc", ""]))
        text = MODEL_EDITS[edit](text, draw(st.integers(0, 20)), value)
    return text


def test_every_model_builds_or_is_refused_in_one_line(tmp_path, monkeypatch):
    (tmp_path / "s.yaml").write_text(yaml_dump({**BASE, "plant": {**BASE["plant"], "model": "m.urdf"}}))

    def one_case(text):
        (tmp_path / "m.urdf").write_text(text)
        return _assert_runs_or_refuses(tmp_path / "s.yaml", monkeypatch)

    counts = _fuzz(models(), MODEL_CASES, one_case)
    print(f"model fuzz: {sum(counts.values())} cases, {counts[0]} built, {counts[2]} refused")
    assert counts[0] >= 0.05 * MODEL_CASES and counts[2] >= 0.3 * MODEL_CASES, counts


MODEL_CASES = 250
