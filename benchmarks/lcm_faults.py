"""How each fault level on the LCM link ends a run, against the fault-free LCM run.

    python benchmarks/lcm_faults.py [--scenario link_8kg] [--rate 1.0] [--quick] [--results FILE]

Each row runs `rmfc robot` and `rmfc control` as two real-time processes with one fault
(`--faults`, on the sending side of the channel) and reports the robot's outcome
(completed, held or stopped by a reflex), its peak and final control-point errors over
what it tracked, and how far the arm moved after a stop. The targets (issue "Safe on a
real link"): up to command delay 3 ms, status delay 3 ms, wrench delay 2 ms and loss
0.3 on any channel, a completed run within 2x the fault-free peak and final (or 0.1 mm
final); beyond that, completed or stopped; in every row nothing beyond 25 mm.

``--rate 0.5`` runs the robot at half the wall-clock pace (`rmfc robot --rate`), for a
machine on which the two processes cannot each do a tick's work within 1 ms; the faults'
delays are then scaled so that they last as many ticks as the level says.
"""

import argparse
import os
import tempfile
from pathlib import Path

from pair_bench import scenario_file, section
from results_md import RESULTS, write_section

from lcm_pair import run_pair
from rmfc.app.simulate import metrics, simulate
from rmfc.scenario import load_scenario

# (channel, field, levels within the tracked targets, levels beyond): loss as a
# probability, delay in ms.
FAULTS = [
    ("command", "loss", (0.1, 0.3), (0.6,)),
    ("status", "loss", (0.1, 0.3), (0.6,)),
    ("wrench", "loss", (0.1, 0.3), (0.6, 0.9)),
    ("command", "delay_ms", (1.0, 3.0), (6.0,)),
    ("status", "delay_ms", (1.0, 3.0), ()),
    ("wrench", "delay_ms", (2.0,), (10.0,)),
]
QUICK = [("command", "loss", (0.3,), ())]
BOUND_MM = 25.0  # from the path while tracking, and from the stop point after


def _verdict(tracked: bool, outcome: str, peak, final, base, farthest) -> str:
    if farthest > BOUND_MM:
        return "no: beyond 25 mm"
    if not tracked:
        return "yes" if outcome == "completed" or outcome.startswith("stopped") else "no"
    within = outcome == "completed" and peak <= 2 * base[0] and (final <= 2 * base[1] or final <= 0.1)
    return "yes" if within else "no"


def _row(label, level, tracked, run, base) -> str:
    record, lcm, outcome = run.robot["runs"][0], run.robot["lcm"], run.robot["outcome"]
    peak, final = record["peak_error_mm"]["norm"], record["final_error_mm"]
    drift = lcm.get("drift_after_mm", 0.0)
    met = _verdict(tracked, outcome, peak, final, base, max(peak, drift))
    return (
        f"| {label} | {level} | {outcome} | {peak:.3f} | {final:.4f} | {peak / base[0]:.2f} | "
        f"{final / base[1]:.2f} | {drift:.1f} | {lcm['commands_lost']} / {lcm['ticks_after_start']} | "
        f"{lcm['timeout_events']} | {'tracked' if tracked else 'tracked or stopped'}: {met} |"
    )


def _url(index: int) -> str:
    return f"udpm://239.241.129.92:{22000 + (os.getpid() % 500) * 40 + index}?ttl=0"


def _runs(faults, rate: float):
    """(label, level, within the tracked targets, the faults file's faults) per row."""
    yield "none (LCM)", "", True, {}
    for channel, field, tracked, beyond in faults:
        for levels, within in ((tracked, True), (beyond, False)):
            for level in levels:
                label = f"{channel} {field.replace('_ms', '')}"
                wall = level / rate if field == "delay_ms" else level  # a delay of level ms of robot time
                yield label, f"{level:g}{' ms' if field == 'delay_ms' else ''}", within, {channel: {field: wall}}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default="link_8kg", help="a scenario file or shipped name")
    parser.add_argument("--results", type=Path, default=RESULTS, help="markdown file to write into")
    parser.add_argument("--rate", type=float, default=1.0, help="the robot's wall-clock pace (rmfc robot --rate)")
    parser.add_argument("--quick", action="store_true", help="a short path and one fault, to prove it works")
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory() as folder:
        folder = Path(folder)
        scenario = scenario_file(folder, args.scenario, args.quick)
        in_process = metrics(simulate(load_scenario(scenario)))
        rows, base = [], None
        for index, (label, level, tracked, faults) in enumerate(_runs(QUICK if args.quick else FAULTS, args.rate)):
            (folder / "faults.yaml").write_text(
                "seed: 0\n" + "".join(f"{c}:\n  {k}: {v}\n" for c, f in faults.items() for k, v in f.items())
            )
            run = run_pair(scenario, _url(index), folder, ("--faults", "faults.yaml", "--rate", args.rate),
                           ("--faults", "faults.yaml"))
            record = run.robot["runs"][0]
            base = base or (record["peak_error_mm"]["norm"], record["final_error_mm"])
            rows.append(_row(label, level, tracked, run, base))
            print(rows[-1], flush=True)
    pace = "" if args.rate == 1.0 else f", the robot at {args.rate:g} of real time (delays in robot time)"
    body = (
        f"`{args.scenario}`{' (quick: a 0.7 s path)' if args.quick else ''}{pace}; in one process (`rmfc run`): peak "
        f"{in_process['peak_error_mm']['norm']:.3f} mm, final {in_process['final_error_mm']:.4f} mm. "
        "Ratios are to the fault-free LCM run (first row); errors are over what the robot tracked (up to a "
        "stop), and the drift is how far the arm moved after it stopped.\n\n"
        "| fault | level | outcome | peak (mm) | final (mm) | peak / no fault | final / no fault "
        "| drift after stop (mm) | commands lost | timeouts | target met |\n"
        "|---|---|---|---|---|---|---|---|---|---|---|\n" + "\n".join(rows) + "\n"
    )
    print(body)
    write_section(args.results, section("lcm_faults", args.rate), body)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
