"""How far each fault level on the LCM link degrades tracking, against the fault-free run.

    python benchmarks/lcm_faults.py [--scenario paper_8kg] [--quick] [--results FILE]

Each row runs `rmfc robot` and `rmfc control` as two real-time processes with one fault
(`--faults`, on the sending side of the channel) and compares the robot's peak and
final control-point errors with the fault-free LCM run and with `rmfc run`.
"""

import argparse
import os
import tempfile
from pathlib import Path

from results_md import RESULTS, write_section

from rmfc.app.lcm_pair import run_pair
from rmfc.app.simulate import metrics, simulate
from rmfc.scenario import load_scenario, resolve_file

# (channel, field, levels): loss as a probability, delay in ms.
FAULTS = [
    ("command", "loss", (0.1, 0.3, 0.6)),
    ("status", "loss", (0.1, 0.3, 0.6)),
    ("wrench", "loss", (0.1, 0.5, 0.9)),
    ("command", "delay_ms", (1.0, 3.0, 6.0)),
    ("status", "delay_ms", (1.0, 3.0)),
    ("wrench", "delay_ms", (2.0, 10.0)),
]
QUICK = [("command", "loss", (0.3,))]


def _url(index: int) -> str:
    return f"udpm://239.241.129.92:{22000 + (os.getpid() % 500) * 40 + index}?ttl=0"


def _row(label, level, run, base) -> str:
    record, lcm = run.robot["runs"][0], run.robot["lcm"]
    peak, final = record["peak_error_mm"]["norm"], record["final_error_mm"]
    return (
        f"| {label} | {level} | {peak:.3f} | {final:.4f} | {peak / base[0]:.2f} | {final / base[1]:.2f} | "
        f"{lcm['commands_lost']} / {lcm['ticks_after_start']} | {lcm['timeout_events']} | "
        f"{'yes' if lcm['holding_at_end'] else 'no'} |"
    )


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default="paper_8kg", help="a scenario file or shipped name")
    parser.add_argument("--results", type=Path, default=RESULTS, help="markdown file to write into")
    parser.add_argument("--quick", action="store_true", help="a short path and one fault, to prove it works")
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory() as folder:
        folder = Path(folder)
        scenario = folder / "scenario.yaml"
        text = resolve_file(args.scenario).read_text()
        if args.quick:  # the same scenario on a 0.7 s path
            text += "\ntrajectory:\n  segment_time: 0.2\n  transition_time: 0.05\n  settle_time: 0.1\n"
        scenario.write_text(text)
        in_process = metrics(simulate(load_scenario(scenario)))
        runs = [("none (LCM)", "", {})] + [
            (f"{channel} {field.replace('_ms', '')}", f"{level:g}{' ms' if field == 'delay_ms' else ''}",
             {channel: {field: level}})
            for channel, field, levels in (QUICK if args.quick else FAULTS) for level in levels
        ]
        rows, base = [], None
        for index, (label, level, faults) in enumerate(runs):
            (folder / "faults.yaml").write_text(
                "seed: 0\n" + "".join(f"{c}:\n  {k}: {v}\n" for c, f in faults.items() for k, v in f.items())
            )
            run = run_pair(scenario, _url(index), folder, ("--faults", "faults.yaml"), ("--faults", "faults.yaml"))
            record = run.robot["runs"][0]
            base = base or (record["peak_error_mm"]["norm"], record["final_error_mm"])
            rows.append(_row(label, level, run, base))
            print(rows[-1], flush=True)
    body = (
        f"`{args.scenario}`{' (quick: a 0.7 s path)' if args.quick else ''}; in one process (`rmfc run`): peak "
        f"{in_process['peak_error_mm']['norm']:.3f} mm, final {in_process['final_error_mm']:.4f} mm. "
        "Ratios are to the fault-free LCM run (first row).\n\n"
        "| fault | level | peak (mm) | final (mm) | peak / no fault | final / no fault | commands lost "
        "| timeouts | held at end |\n|---|---|---|---|---|---|---|---|---|\n" + "\n".join(rows) + "\n"
    )
    print(body)
    write_section(args.results, "lcm_faults", body)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
