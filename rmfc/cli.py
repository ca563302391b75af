"""The ``rmfc`` command: the paper's grid, or one scenario."""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from rmfc.scenario import Scenario, ScenarioError, load_scenario, validate


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="rmfc", description="Resolved motion force control on a Drake Stanford arm."
    )
    parser.add_argument("--debug", action="store_true", help="show tracebacks")
    commands = parser.add_subparsers(dest="command", required=True)
    paper = commands.add_parser(
        "paper", help="the paper's grid: loads {none, 1, 3, 8 kg} x N {1, 2}"
    )
    paper.add_argument("--out", type=Path, default=Path("out/paper"))
    paper.add_argument("--scenario", type=Path, help="base scenario (default: built-in paper)")
    paper.add_argument("--workers", type=int, default=0, help="processes (default: cores)")
    run = commands.add_parser("run", help="one scenario from a YAML file")
    run.add_argument("scenario", type=Path)
    run.add_argument("--out", type=Path, help="default: out/<scenario name>")
    graph = commands.add_parser("diagram", help="write the block diagram as Graphviz dot")
    graph.add_argument("--scenario", type=Path, help="default: built-in paper")
    graph.add_argument("--out", type=Path, default=Path("out/diagram.dot"))
    return parser


def _paper(args) -> None:
    from rmfc.grid import paper_grid, run_all
    from rmfc.report import write_report

    base = load_scenario(args.scenario) if args.scenario else Scenario()
    validate(base)
    scenarios = paper_grid(base)
    start = time.perf_counter()
    results = run_all(scenarios, args.workers)
    wall = time.perf_counter() - start
    write_report(results, args.out, {"command": "rmfc paper", "wall_s_total": wall})
    print(f"rmfc: wrote {args.out}/ ({len(results)} runs, {wall:.1f} s)")


def _run(args) -> None:
    from rmfc.grid import run_all
    from rmfc.report import write_report

    scenario = load_scenario(args.scenario)
    out = args.out or Path("out") / scenario.name
    start = time.perf_counter()
    results = run_all([scenario], workers=1)
    wall = time.perf_counter() - start
    write_report(results, out, {"command": f"rmfc run {args.scenario}", "wall_s_total": wall})
    print(f"rmfc: wrote {out}/ ({wall:.1f} s)")


def _diagram(args) -> None:
    from rmfc.diagrams.rmfc_diagram import MakeRmfcDiagram
    from rmfc.report import write_atomically

    scenario = load_scenario(args.scenario) if args.scenario else Scenario()
    dot = MakeRmfcDiagram(scenario).GetGraphvizString(max_depth=1)
    write_atomically(args.out, dot.encode())
    print(f"rmfc: wrote {args.out} (render: dot -Tpng {args.out} -o diagram.png)")


def main(argv=None) -> int:
    args = _parser().parse_args(argv)
    try:
        {"paper": _paper, "run": _run, "diagram": _diagram}[args.command](args)
    except ScenarioError as e:
        if args.debug:
            raise
        print(f"rmfc: error: {e}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
