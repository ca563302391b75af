"""``rmfc run`` and ``rmfc paper``: simulate, live in Meshcat or not, then report and
record what ran."""

from __future__ import annotations

import time
from functools import partial
from pathlib import Path

from rmfc.app.arguments import checked, default_out, record_of_set, scenario_of, with_set, workers
from rmfc.app.contact import contact_summary, verdict
from rmfc.app.exit_codes import diverged, missed_task
from rmfc.app.files import claimed_folder
from rmfc.app.provenance import write_provenance, write_sweep_provenance
from rmfc.app.report import write_report
from rmfc.app.report_sweep import write_sweep_report
from rmfc.app.simulate import simulate
from rmfc.app.sweep import execute, load_result, result_path, resumed_files
from rmfc.app.sweep_file import load_sweep
from rmfc.app.viewer import RunControls, SimulateRecording, hold, replay_name, start_meshcat, write_replay
from rmfc.scenario import Scenario, ScenarioError, load_scenario


def _live_meshcat(args):
    """With --meshcat: Meshcat on localhost (URL printed) and its pause/stop buttons.
    The options that only a live Meshcat reads are refused without it."""
    if not args.meshcat:
        given = [f"--{name}" for name in ("realtime", "hold") if getattr(args, name) is not None]
        if given:
            raise ScenarioError(f"{', '.join(given)}: only with --meshcat (they pace and hold the live page)")
        return None, None
    meshcat = start_meshcat(args.port, say=partial(print, flush=True))
    print(f"rmfc: Meshcat at {meshcat.web_url()} (Space pauses, Escape stops)", flush=True)
    return meshcat, RunControls(meshcat)


def _rate(args) -> float:
    return 1.0 if args.realtime is None else args.realtime


def _paper_replays(args, scenarios) -> dict:
    """Replay files of the grid: the no-load runs always, every run with --record."""
    replays = {s.name: [args.out / replay_name(s)] if s.payload.mass == 0 else [] for s in scenarios}
    if args.record:
        stem = args.record.with_suffix("")
        for s in scenarios:
            replays[s.name].append(stem.parent / replay_name(s, stem.name))
    return {name: paths for name, paths in replays.items() if paths}


def _inside(out: Path, paths) -> frozenset:
    """Those of ``paths`` that lie in ``out``, relative to it."""
    return frozenset(p.relative_to(out).as_posix() for p in paths if out in p.parents)


def _paper_live(scenarios, replays, meshcat, controls, rate):
    """Runs the grid one by one through one Meshcat; stops early on its Stop button."""
    results = []
    for i, s in enumerate(scenarios):
        if controls.stop_requested():
            break
        print(f"rmfc: run {i + 1}/{len(scenarios)}: {s.name}", flush=True)
        paths = replays.get(s.name, [])
        results.append(simulate(s, meshcat, realtime_rate=rate, controls=controls, record=bool(paths)))
        for path in paths:
            write_replay(meshcat, path)
    return results


def _paper_sweep(sweep, out: Path, replays, requested: int):
    """The grid as a resumable sweep (runs/ in ``out``), the no-load runs recorded."""
    records = execute(sweep, out, workers(requested), simulate_fn=SimulateRecording(replays))
    write_sweep_report(records, out)
    failed = [r for r in records if "error" in r]
    if failed:
        raise RuntimeError(f"{len(failed)} paper run(s) failed: {failed[0]['error']}")
    return [load_result(sweep.base, o, result_path(out, sweep.base, o)) for o in sweep.runs]


def paper(args) -> int:
    base = load_scenario(args.scenario) if args.scenario else Scenario()
    sweep = load_sweep("paper", base=with_set(base, args, args.scenario or "paper"))  # scenarios/sweeps/paper.yaml
    scenarios = [checked(sweep.base.with_(**o), args.scenario or "paper grid") for o in sweep.runs]
    replays = _paper_replays(args, scenarios)
    meshcat, controls = _live_meshcat(args)
    # A resumed grid reuses its finished runs and their replays (the others are rewritten).
    keep = resumed_files(sweep) | _inside(args.out, [p for paths in replays.values() for p in paths])
    with claimed_folder(args.out, "rmfc paper", args.force, keep):
        start = time.perf_counter()
        if meshcat is None:
            results = _paper_sweep(sweep, args.out, replays, args.workers)
        else:
            results = _paper_live(scenarios, replays, meshcat, controls, _rate(args))
        wall = time.perf_counter() - start
    write_report(results, args.out, {"command": "rmfc paper", "wall_s_total": wall, **record_of_set(args)})
    write_sweep_provenance(args.out, args.argv, sweep, "paper")
    n_replays = sum(len(paths) for paths in replays.values())
    print(f"rmfc: wrote {args.out}/ ({len(results)} runs, {n_replays} replays, {wall:.1f} s)", flush=True)
    if meshcat is not None:
        hold(meshcat, args.hold, controls, say=partial(print, flush=True))
    return diverged(results)


def _simulate_one(scenario, args, meshcat, controls) -> list:
    """The run, live in ``meshcat`` if given, recorded with --record."""
    if meshcat is None and not args.record:
        return [simulate(scenario)]
    live = meshcat is not None
    meshcat = meshcat or start_meshcat(0, quiet=True)  # headless, for --record only
    results = [
        simulate(scenario, meshcat, realtime_rate=_rate(args) if live else 0.0,
                 controls=controls, record=bool(args.record))
    ]
    if args.record:
        size = write_replay(meshcat, args.record)
        print(f"rmfc: wrote {args.record} ({size / 1e6:.1f} MB replay)", flush=True)
    return results


def _result_line(m: dict, out: Path) -> str:
    """A run's result in one line, from its metrics.json record ``m``: peak and final
    error, and whether it diverged or its force task missed."""
    contact = f"{contact_summary(m['contact'])}; " if "contact" in m else ""
    return (f"rmfc: {m['name']}: peak {m['peak_error_mm']['norm']:.3f} mm, final {m['final_error_mm']:.3f} mm, "
            f"{contact}{verdict(m)}; table in {out / 'table.md'}")


def run(args) -> int:
    scenario = scenario_of(args)
    out = args.out or default_out("run", args.scenario, scenario.name)
    meshcat, controls = _live_meshcat(args)
    with claimed_folder(out, f"rmfc run {scenario.name}", args.force):
        start = time.perf_counter()
        results = _simulate_one(scenario, args, meshcat, controls)
        wall = time.perf_counter() - start
    records = write_report(results, out, {"command": f"rmfc run {args.scenario}", "wall_s_total": wall,
                                          **record_of_set(args)})
    print(_result_line(records[0], out), flush=True)
    write_provenance(out, args.argv, scenario)
    print(f"rmfc: wrote {out}/ ({wall:.1f} s)", flush=True)
    if controls is not None:
        hold(meshcat, args.hold, controls, say=partial(print, flush=True))
    return diverged(results) or missed_task(records)
