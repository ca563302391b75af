"""The benchmark scripts run (in their --quick mode) and print and write their tables.

The figures themselves are not checked: timings are not tests.
"""

import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from helpers import REPO

BENCHMARKS = REPO / "benchmarks"


def _run(script: str, results: Path) -> str:
    command = [sys.executable, str(BENCHMARKS / script), "--quick", "--results", str(results)]
    done = subprocess.run(command, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    return done.stdout


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """Both scripts into one results file, diagram_speed twice: (stdouts, the file)."""
    results = tmp_path_factory.mktemp("benchmarks") / "results.md"
    _run("diagram_speed.py", results)
    out = {script: _run(script, results) for script in ("diagram_speed.py", "controller_cost.py")}
    return out, results.read_text()


def test_controller_cost_prints_a_row_per_n_and_both_exponents(runs):
    out = runs[0]["controller_cost.py"]
    rows = re.findall(r"^\| ([^|]+?) \|(.*)$", out, flags=re.MULTILINE)
    assert [first for first, _ in rows[1:]] == [
        "6", "7", "12", "24", "48", "exponent, all n", "exponent, n >= 12"
    ]
    for first, rest in rows[1:]:  # 5 stages, rmfc and osc (and osc / rmfc for an n)
        assert len(re.findall(r"\| -?\d+\.\d+ ", rest + " ")) >= 7, first


def test_diagram_speed_prints_each_ticks_rate_the_floors_and_their_ratios_for_each_load(runs):
    out = runs[0]["diagram_speed.py"]
    rows = re.findall(r"^\| (no load|8 kg) \|" + r" (\d+\.\d+) \|" * 5 + "$", out, flags=re.MULTILINE)
    assert [row[0] for row in rows] == ["no load", "8 kg"]
    for _, stages, fused, floor, stages_ratio, fused_ratio in rows:
        np.testing.assert_allclose(float(stages_ratio), float(floor) / float(stages), rtol=1e-2, atol=0.006)
        np.testing.assert_allclose(float(fused_ratio), float(floor) / float(fused), rtol=1e-2, atol=0.006)


def test_each_script_keeps_one_section_of_the_results_file_with_its_command(runs):
    text = runs[1]
    for script in ("diagram_speed", "controller_cost"):
        assert text.count(f"<!-- begin {script} -->") == 1
        assert f"`python {BENCHMARKS / script}.py --quick --results" in text
    assert text.index("begin diagram_speed") < text.index("begin controller_cost")


def test_sweep_speedup_prints_both_timings_and_their_ratio(tmp_path):
    out = _run("sweep_speedup.py", tmp_path / "results.md")
    one, two, ratio = re.search(r"\| 1 \| (\S+) \|\n\| 2 \| (\S+) \|\n\| speed-up \| (\S+)x", out).groups()
    np.testing.assert_allclose(float(ratio), float(one) / float(two), rtol=0.02)


def test_contact_cost_prints_both_rates_and_their_ratio(tmp_path):
    out = _run("contact_cost.py", tmp_path / "results.md")
    contact, free, ratio = re.search(
        r"\| contact \| (\S+) \|\n\| free space \| (\S+) \|\n\| contact costs \| (\S+)x", out).groups()
    np.testing.assert_allclose(float(ratio), float(free) / float(contact), rtol=0.02)


def test_profile_charges_every_microsecond_of_a_tick_to_one_place():
    done = subprocess.run(
        [sys.executable, str(BENCHMARKS / "profile.py"), "--seconds", "0.05"],
        capture_output=True, text=True, timeout=600,
    )
    assert done.returncode == 0, done.stderr
    rows = dict(re.findall(r"^\| ([^|]+?) \| (\d+\.\d+) \| \d+% \|$", done.stdout, flags=re.MULTILINE))
    total = float(rows.pop("total (profiled)"))
    assert {"C++: plant, framework, loggers", "systems/stages/mass_centre_error.py", "systems/stages/force_convergent_estimator.py"} <= set(rows)
    # Each row is printed to 0.1 us: their sum is the total to within that rounding.
    np.testing.assert_allclose(sum(map(float, rows.values())), total, atol=0.05 * len(rows) + 1e-9)


def _half_digit(figure: str) -> float:
    """Half a unit of a printed figure's last digit: how far rounding may have moved it."""
    decimals = len(figure.split(".")[1]) if "." in figure else 0
    return 0.5 * 10.0 ** -decimals


@pytest.mark.slow
@pytest.mark.serial  # two LCM processes against the wall clock
def test_lcm_faults_prints_the_fault_free_row_and_each_fault_against_it(tmp_path):
    # Real time on a loaded machine may end either run in a stop: the table is checked for
    # its arithmetic and its verdicts, not for the outcomes.
    out = _run("lcm_faults.py", tmp_path / "results.md")
    rows = re.findall(
        r"^\| (none \(LCM\)|command loss) \| [^|]* \| ([^|]+) \| (\S+) \| (\S+) \| (\S+) \| (\S+) \| (\S+) \|.*\| (\S+): (.+) \|$",
        out, flags=re.MULTILINE,
    )
    assert [row[0] for row in rows[:2]] == ["none (LCM)", "command loss"], out
    for label, outcome, peak, final, ratio, final_ratio, drift, kind, met in rows[:2]:
        assert outcome == "completed" or outcome.startswith(("stopped: ", "held: ")), outcome
        farthest = max(float(peak), float(drift))
        within = float(ratio) <= 2.0 and (float(final_ratio) <= 2.0 or float(final) <= 0.1)
        expected = "no: beyond 25 mm" if farthest > 25.0 else ("yes" if outcome == "completed" and within else "no")
        # the verdict is of the exact figures; the printed ones are rounded
        near = min(abs(float(ratio) - 2.0), abs(float(final_ratio) - 2.0), abs(farthest - 25.0)) < 0.01
        assert kind == "tracked" and (near or met == expected), (label, outcome, met)
    (_, _, peak0, final0, one, one_final, *_), (_, _, peak, final, ratio, final_ratio, *_) = rows[:2]
    assert (one, one_final) == ("1.00", "1.00")
    for shown, numerator, denominator in ((ratio, peak, peak0), (final_ratio, final, final0)):
        # each printed figure is rounded: the quotient of two of them is off the exact ratio
        # by up to its relative roundings, and the printed ratio by half its last digit
        quotient = float(numerator) / float(denominator)
        bound = quotient * (_half_digit(numerator) / float(numerator) + _half_digit(denominator) / float(denominator))
        np.testing.assert_allclose(float(shown), quotient, atol=bound + _half_digit(shown) + 1e-12)
    assert "<!-- begin lcm_faults -->" in (tmp_path / "results.md").read_text()


@pytest.mark.slow
@pytest.mark.serial  # two LCM processes against the wall clock
def test_realtime_budget_prints_each_figure_against_its_target(tmp_path):
    out = _run("realtime_budget.py", tmp_path / "results.md")
    rows = dict(re.findall(r"^\| ([a-z][^|]+?) \| (\d+\.\d+) \| [^|]+ \| [^|]+ \| (?:yes|no|-) \|$", out, flags=re.MULTILINE))
    assert len(rows) == 10, out
    # farthest = max(peak, drift after a stop) >= peak = ratio x the one-process peak
    base = float(re.search(r"in one process \(`rmfc run`\) the peak is (\d+\.\d+) mm", out).group(1))
    peak = float(rows["peak error / one process's"]) * base
    assert float(rows["farthest from the path or the stop point (mm)"]) >= peak - 0.0005 * (1 + base), out
    share = float(rows["commands within their slot (%)"])
    assert 0.0 <= share <= 100.0 and 0.0 <= float(rows["missed robot deadlines (%)"]) <= 100.0
    for figure in ("controller compute per tick", "robot work per tick", "status-to-command round trip"):
        assert float(rows[f"{figure}, p50 (ms)"]) <= float(rows[f"{figure}, p99 (ms)"]), out
    assert "<!-- begin realtime_budget -->" in (tmp_path / "results.md").read_text()


@pytest.mark.slow
def test_diagram_instructions_prints_both_counts_and_their_ratio_for_each_load(tmp_path):
    out = _run("diagram_instructions.py", tmp_path / "results.md")
    rows = re.findall(r"^\| (no load|8 kg) \| ([\d,]+) \| ([\d,]+) \| (\d+\.\d+) \|$", out, flags=re.MULTILINE)
    assert [row[0] for row in rows] == ["no load", "8 kg"]
    for _, rmfc, floor, ratio in rows:
        rmfc, floor = (float(count.replace(",", "")) for count in (rmfc, floor))
        np.testing.assert_allclose(float(ratio), rmfc / floor, atol=0.006)
        assert rmfc > floor  # the controller, samplers and loggers add to the plant's work
    assert "<!-- begin diagram_instructions -->" in (tmp_path / "results.md").read_text()


def _script(script: str, *args: str) -> str:
    done = subprocess.run([sys.executable, str(BENCHMARKS / script), *args], capture_output=True, text=True,
                          timeout=600, cwd=BENCHMARKS)
    assert done.returncode == 0, done.stderr
    return done.stdout


@pytest.mark.parametrize("script", ["control_loop_cost.py", "robot_loop_cost.py"])
def test_each_loop_cost_prints_both_loops_and_their_ratio(script):
    """The direct loop and the Simulator's, p50 and p99, and the printed ratios their quotients."""
    out = _script(script, "--ticks", "60")
    rows = {name: (float(a), float(b))
            for name, a, b in re.findall(r"^\| (direct|simulator) \| (\S+) \| (\S+) \|$", out, flags=re.MULTILINE)}
    assert set(rows) == {"direct", "simulator"}, out
    p50, p99 = re.search(r"^\| simulator / direct \| (\S+)x \| (\S+)x \|$", out, flags=re.MULTILINE).groups()
    for printed, column in ((p50, 0), (p99, 1)):  # each figure printed to 3 decimals, the ratio to 2
        np.testing.assert_allclose(float(printed), rows["simulator"][column] / rows["direct"][column], rtol=0.02, atol=0.051)


def test_contact_stiffness_quick_prints_each_run_with_the_verdict_its_figures_give(tmp_path):
    """--quick: RMFC at 10 N on 2e4 and 1e6 N/m. A run misses exactly when contact is lost
    for longer than contact.max_lost_ms (20) after the ramp or the force RMS exceeds
    contact.tolerance_N (1 N); the figures here are after 50 ms of contact, so a row that
    misses has one of them over its bound or lost time before that."""
    out = _script("contact_stiffness.py", "--quick", "--results", str(tmp_path / "results.md"))
    rows = re.findall(r"^\| RMFC \| (\S+) \| 10 \| (\S+) \| (\S+) \| (\S+) \| (\S+) \| (\w+) \|$", out, flags=re.MULTILINE)
    assert [float(k) for k, *_ in rows] == [2e4, 1e6], out
    for _, lost, rms, _, _, verdict in rows:
        if float(lost) > 20 or float(rms) > 1.0:
            assert verdict == "missed", out
    assert "<!-- begin contact_stiffness_quick -->" in (tmp_path / "results.md").read_text()
