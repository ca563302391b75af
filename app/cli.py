"""The ``rmfc`` command: the paper's grid, one run, sweeps, checks, payload identification."""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import sys
import time
import traceback
from contextlib import nullcontext
from pathlib import Path

from rmfc.app.contact import contact_summary, missed, verdict
from rmfc.app.control import TICK as CONTROL_TICK, ControlOptions, NoRobot, run_control
from rmfc.app.files import FolderTaken, claim_folder, claimed_folder, write_atomically
from rmfc.app.lcm_link import DEFAULT_URL, check_url, load_faults
from rmfc.app.provenance import write_provenance, write_sweep_provenance
from rmfc.app.robot import TIMINGS, exit_code, NoController, RobotOptions, run_robot
from rmfc.app.report import (
    identification_report,
    robustness_table,
    sweep_table,
    write_report,
    write_sweep_report,
)
from rmfc.app.simulate import simulate
from rmfc.app.teleop import run_teleop
from rmfc.app.sweep import (
    SweepBroken, check_scheduler, execute, load_result, load_sweep, result_path, resumed_files,
)
from rmfc.app.viewer import RunControls, SimulateRecording, hold, replay_name, start_meshcat, write_replay
from rmfc.diagrams.lcm_wire import COMMAND_TIMEOUT, PROTOCOLS, Channels, DefaultChannels
from rmfc.diagrams.payload_experiment import identify_payload
from rmfc.diagrams.rmfc_diagram import CheckScenario, MakeRmfcDiagram
from rmfc.scenario import Scenario, ScenarioError, load_scenario, read_yaml, require_free_space, validate


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="rmfc", description="Resolved motion force control on a Drake Stanford arm."
    )
    parser.add_argument("--debug", action="store_true", help="show tracebacks")
    # --debug is accepted after the command too; SUPPRESS keeps a subcommand from
    # resetting the value given before it.
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("--debug", action="store_true", default=argparse.SUPPRESS, help="show tracebacks")
    writes = argparse.ArgumentParser(add_help=False, parents=[common])
    writes.add_argument("--force", action="store_true",
                        help="write into a folder another command made, replacing the files rmfc wrote there")
    sets = argparse.ArgumentParser(add_help=False)
    sets.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                      help="override a scenario key, repeatable: a dotted key and a YAML value, e.g. "
                           "--set payload.mass=3 --set 'controller.estimator=!LoadMatched {ratio: 0.2}'")
    commands = parser.add_subparsers(dest="command", required=True)
    paper = commands.add_parser(
        "paper", help="the paper's grid: loads {none, 1, 3, 8 kg} x N {1, 2}", parents=[writes, sets]
    )
    paper.add_argument("--out", type=Path, default=Path("out/paper"))
    paper.add_argument("--scenario", type=Path, help="base scenario (default: built-in paper)")
    paper.add_argument("--workers", type=int, default=0, help="processes (default: cores)")
    _add_meshcat_flags(paper, "FILE.html: also record every run, as FILE_<load>_N<N>.html")
    run = commands.add_parser(
        "run", help="one scenario: a YAML file, or a shipped one by name (paper)", parents=[writes, sets]
    )
    run.add_argument("scenario", type=Path, help="a scenario file, or the name of a shipped one")
    run.add_argument("--out", type=Path, help="default: out/run/<scenario name>")
    _add_meshcat_flags(run, "write a self-contained HTML replay of the run (plays offline)")
    sweep = commands.add_parser(
        "sweep", help="the cross product of scenario overrides (YAML)", parents=[writes, sets]
    )
    sweep.add_argument("sweep", type=Path, help="a sweep file, or the name of a shipped one (baselines)")
    sweep.add_argument("--out", type=Path, help="default: out/sweep/<sweep name>")
    sweep.add_argument("--workers", type=int, default=0, help="local processes (default: cores)")
    sweep.add_argument("--scheduler", metavar="ADDRESS",
                       help="a Dask scheduler, e.g. tcp://127.0.0.1:8786 (start one with `dask scheduler`, "
                            "and workers with `dask worker tcp://127.0.0.1:8786`; make test installs dask)")
    sweep.add_argument("--base", type=Path, help="base scenario, instead of the sweep file's")
    robustness = commands.add_parser(
        "robustness", help="fault levels on the paper's scenario, RMFC N = 2 and OSC", parents=[writes]
    )
    robustness.add_argument("--out", type=Path, default=Path("out/robustness"))
    robustness.add_argument("--workers", type=int, default=0, help="local processes (default: cores)")
    identify = commands.add_parser(
        "identify", help="estimate the payload from the wrist sensor (static poses, optional motion)",
        parents=[writes],
    )
    identify.add_argument("scenario", type=Path)
    identify.add_argument("--out", type=Path, help="default: out/identify/<scenario name>")
    identify.add_argument("--dynamic", action="store_true", help="also an exciting motion: the inertia")
    check = commands.add_parser(
        "check", help="load a scenario, check its path and build its diagram; runs nothing", parents=[common, sets]
    )
    check.add_argument("scenario", type=Path, help="a scenario file, or the name of a shipped one")
    check.add_argument("--sweep", action="store_true", help="SCENARIO is a sweep: check every run of it")
    link = argparse.ArgumentParser(add_help=False)
    link.add_argument("scenario", type=Path, help="a scenario file, or the name of a shipped one")
    link.add_argument("--lcm", default=DEFAULT_URL, metavar="URL", help=f"LCM URL (default {DEFAULT_URL})")
    link.add_argument("--protocol", choices=PROTOCOLS, default="rmfc",
                      help="rmfc (the command echoes the status's stamp; default) or franka (Drake's Franka "
                           "driver's: wall-clock utime, robot_utime, torques without gravity; docs/lcm.md)")
    for name, default in dataclasses.asdict(Channels()).items():
        franka = getattr(DefaultChannels("franka"), name)
        also = f"; {franka} with --protocol franka" if franka != default else ""
        link.add_argument(f"--{name}-channel", help=f"default {default}{also}")
    link.add_argument("--faults", type=Path, metavar="FILE", help="YAML: loss and delay_ms per channel, seed")
    robot = commands.add_parser(
        "robot", help="the station alone, in real time, on LCM (a stand-in for hardware)",
        parents=[writes, link, sets],
    )
    robot.add_argument("--out", type=Path, help="default: out/robot/<scenario name>")
    robot.add_argument("--timeout", type=float, default=COMMAND_TIMEOUT * 1e3, metavar="MS",
                       help=f"oldest command followed; older ones make the arm hold (default {COMMAND_TIMEOUT * 1e3:g} ms); "
                            "with --protocol franka its wall-clock age, as the driver's --expire_sec")
    robot.add_argument("--wait", type=float, default=60.0, metavar="S", help="for the first command (default 60 s)")
    robot.add_argument("--rate", type=float, default=1.0, metavar="FACTOR",
                       help="wall-clock pace: 1 real time (default); 0.5 a 1 ms tick every 2 ms, for a machine "
                            "too slow for real time (the faults' delays stay in wall ms)")
    robot.add_argument("--lockstep", action="store_true",
                       help="each tick waits for the command answering its status: deterministic, not real time")
    robot.add_argument("--timing", choices=TIMINGS, default=TIMINGS[0],
                       help="driver (default): each tick publishes the status, polls once and follows the newest "
                            "command, as Drake's Franka driver; same-tick: follows the command answering a status "
                            "within its own tick, a tick sooner than a driver can")
    control = commands.add_parser(
        "control", help="the controller against a robot's LCM channels, in real time", parents=[writes, link, sets]
    )
    control.add_argument("--out", type=Path, help="also write control.json there")
    control.add_argument("--startup-timeout", type=float, default=3.0, metavar="S", help="for the robot's status (default 3 s)")
    teleop = commands.add_parser(
        "teleop", help="move the control point's target in Meshcat; the arm follows in real time",
        parents=[common, sets],
    )
    teleop.add_argument("scenario", type=Path, help="a scenario file, or the name of a shipped one")
    teleop.add_argument("--port", type=_port, default=7000, help="Meshcat port (default 7000; a busy one falls back to a free one)")
    teleop.add_argument("--duration", type=float, metavar="S", help="simulated seconds, then stop (default: until Escape or Ctrl-C)")
    graph = commands.add_parser("diagram", help="write the block diagram as Graphviz dot", parents=[common])
    graph.add_argument("--scenario", type=Path, help="default: built-in paper")
    graph.add_argument("--out", type=Path, default=Path("out/diagram.dot"))
    return parser


def _add_meshcat_flags(command, record_help: str) -> None:
    group = command.add_argument_group("Meshcat (Drake's browser viewer, on localhost only)")
    group.add_argument("--meshcat", action="store_true", help="watch the run live; prints the URL")
    group.add_argument("--port", type=_port, default=7000, help="Meshcat port, 1024-65535 or 0 = any; a busy one falls back to a free one (default 7000)")
    group.add_argument("--realtime", type=float, metavar="RATE", help="with --meshcat: target real-time rate, 0 = as fast as it goes (default 1.0)")
    group.add_argument("--hold", type=float, metavar="SECONDS", help="with --meshcat: keep serving this long after the run (default: until Ctrl-C)")
    group.add_argument("--record", type=Path, metavar="FILE.html", help=record_help)


def _port(text: str) -> int:
    port = int(text)
    if port != 0 and not 1024 <= port <= 65535:  # Meshcat aborts on the others
        raise argparse.ArgumentTypeError(f"{port} is not 0 or in 1024-65535")
    return port


def _live_meshcat(args):
    """With --meshcat: Meshcat on localhost (URL printed) and its pause/stop buttons.
    The options that only a live Meshcat reads are refused without it."""
    if not args.meshcat:
        given = [f"--{name}" for name in ("realtime", "hold") if getattr(args, name) is not None]
        if given:
            raise ScenarioError(f"{', '.join(given)}: only with --meshcat (they pace and hold the live page)")
        return None, None
    meshcat = start_meshcat(args.port, say=lambda line: print(line, flush=True))
    print(f"rmfc: Meshcat at {meshcat.web_url()} (Space pauses, Escape stops)", flush=True)
    return meshcat, RunControls(meshcat)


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


def _paper_sweep(sweep, out: Path, replays, workers: int):
    """The grid as a resumable sweep (runs/ in ``out``), the no-load runs recorded."""
    records = execute(sweep, out, _workers(workers), simulate_fn=SimulateRecording(replays))
    write_sweep_report(records, out)
    failed = [r for r in records if "error" in r]
    if failed:
        raise RuntimeError(f"{len(failed)} paper run(s) failed: {failed[0]['error']}")
    return [load_result(sweep.base, o, result_path(out, sweep.base, o)) for o in sweep.runs]


def _paper(args) -> int:
    base = load_scenario(args.scenario) if args.scenario else Scenario()
    sweep = load_sweep("paper", base=_with_set(base, args, args.scenario or "paper"))  # scenarios/sweeps/paper.yaml
    scenarios = [_checked(sweep.base.with_(**o), args.scenario or "paper grid") for o in sweep.runs]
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
    write_report(results, args.out, {"command": "rmfc paper", "wall_s_total": wall, **_record_of_set(args)})
    write_sweep_provenance(args.out, args.argv, sweep, "paper")
    n_replays = sum(len(paths) for paths in replays.values())
    print(f"rmfc: wrote {args.out}/ ({len(results)} runs, {n_replays} replays, {wall:.1f} s)", flush=True)
    if meshcat is not None:
        hold(meshcat, args.hold, controls, say=lambda line: print(line, flush=True))
    return _diverged(results)


def _run(args) -> int:
    scenario = _scenario(args)
    out = args.out or _default_out("run", args.scenario, scenario.name)
    meshcat, controls = _live_meshcat(args)
    with claimed_folder(out, f"rmfc run {scenario.name}", args.force):
        start = time.perf_counter()
        if meshcat is None and not args.record:
            results = [simulate(scenario)]
        else:
            live = meshcat is not None
            meshcat = meshcat or start_meshcat(0, quiet=True)  # headless, for --record only
            results = [
                simulate(scenario, meshcat, realtime_rate=_rate(args) if live else 0.0,
                         controls=controls, record=bool(args.record))
            ]
            if args.record:
                size = write_replay(meshcat, args.record)
                print(f"rmfc: wrote {args.record} ({size / 1e6:.1f} MB replay)", flush=True)
        wall = time.perf_counter() - start
    records = write_report(results, out, {"command": f"rmfc run {args.scenario}", "wall_s_total": wall,
                                          **_record_of_set(args)})
    print(_result_line(records[0], out), flush=True)
    write_provenance(out, args.argv, scenario)
    print(f"rmfc: wrote {out}/ ({wall:.1f} s)", flush=True)
    if controls is not None:
        hold(meshcat, args.hold, controls, say=lambda line: print(line, flush=True))
    return _diverged(results) or _missed(records)


def _channels(args) -> Channels:
    """The channels given, the protocol's for the others."""
    given = {name: getattr(args, f"{name}_channel") for name in dataclasses.asdict(Channels())}
    return dataclasses.replace(DefaultChannels(args.protocol), **{k: v for k, v in given.items() if v is not None})


def _robot(args) -> int:
    scenario = _scenario(args)
    require_free_space(scenario, "rmfc robot")
    if not 0 < args.timeout <= 1000 or not 0 < args.wait:
        raise ScenarioError(f"--timeout {args.timeout:g} ms, --wait {args.wait:g} s: need 0 < timeout <= 1000, wait > 0")
    if not 0.01 <= args.rate <= 1.0:
        raise ScenarioError(f"--rate {args.rate:g}: must be in [0.01, 1]")
    check_url(args.lcm)
    options = RobotOptions(args.lcm, _channels(args), args.timeout * 1e-3, args.wait, load_faults(args.faults),
                           args.lockstep, args.rate, args.protocol, args.timing)
    out = args.out or _default_out("robot", args.scenario, scenario.name)
    with claimed_folder(out, f"rmfc robot {scenario.name}", args.force):
        print(f"rmfc: robot: {scenario.name} on {args.lcm}, holding until a command on {options.channels.command}",
              flush=True)
        run = run_robot(scenario, options)
    extra = {"command": f"rmfc robot {args.scenario}", "lcm": run.lcm, "interrupted": run.interrupted,
             "outcome": run.outcome, **_record_of_set(args)}
    if run.result is None:
        write_atomically(out / "metrics.json", (json.dumps({**extra, "runs": []}, indent=2) + "\n").encode())
    else:
        write_report([run.result], out, {**extra, "wall_s_total": run.result.wall_s})
    write_provenance(out, args.argv, scenario)
    lcm = run.lcm
    print(
        f"rmfc: robot: {lcm['commands_answering_ticks_after_start']}/{lcm['ticks_after_start']} ticks answered, "
        f"latency p50 {_ms(lcm['latency_ms']['p50'])} p99 {_ms(lcm['latency_ms']['p99'])}, "
        f"{lcm['missed_deadlines_after_start']} missed deadlines, {lcm['timeout_events']} timeouts; "
        f"{run.outcome}; wrote {out}/",
        flush=True,
    )
    return run.exit_code or _diverged([run.result] if run.result else [])


def _control(args) -> int:
    scenario = _scenario(args, controller_tick=CONTROL_TICK)
    require_free_space(scenario, "rmfc control")
    if not args.startup_timeout > 0:
        raise ScenarioError(f"--startup-timeout: must be > 0 s, got {args.startup_timeout:g}")
    check_url(args.lcm)
    options = ControlOptions(args.lcm, _channels(args), args.startup_timeout, load_faults(args.faults), args.protocol)
    claim = claimed_folder(args.out, f"rmfc control {scenario.name}", args.force) if args.out else nullcontext()
    with claim:
        record = run_control(scenario, options)
    print(
        f"rmfc: control: {record['status_received']} statuses ({record['status_lost']} lost), "
        f"{record['commands_sent']} commands, compute p50 {_ms(record['compute_ms']['p50'])} "
        f"p99 {_ms(record['compute_ms']['p99'])}; {record['outcome']}",
        flush=True,
    )
    if args.out:
        record = {**record, **_record_of_set(args)}
        write_atomically(args.out / "control.json", (json.dumps(record, indent=2) + "\n").encode())
        write_provenance(args.out, args.argv, scenario)
    return exit_code(record["outcome"], record["interrupted"])


def _ms(value) -> str:
    return "-" if value is None else f"{value:.3f} ms"


def _default_out(command: str, where, name: str) -> Path:
    """out/<command>/<name>: each command's default folder is its own."""
    if not name or "/" in name or name in (".", ".."):
        raise ScenarioError(f"{where}: name: {name!r} cannot name the output folder; give --out")
    return Path("out") / command / name


def _overrides(args) -> dict:
    """``--set KEY=VALUE`` in order, each value read as YAML (a tag picks a section's config).
    A key given twice is refused, as a duplicate key in a file is: which one was meant?"""
    overrides, given = {}, {}
    for text in getattr(args, "set", None) or []:
        key, sep, value = text.partition("=")
        key = key.strip()
        if not sep or not key:
            raise ScenarioError(f"--set {text}: needs KEY=VALUE, e.g. --set payload.mass=3")
        if key in given:
            raise ScenarioError(f"--set {key}: duplicate key (--set {given[key]} and --set {text})")
        given[key] = text
        try:
            overrides[key] = read_yaml(value)
        except ScenarioError as e:
            raise ScenarioError(f"--set {text}: {e}") from None
    return overrides


def _with_set(scenario: Scenario, args, where) -> Scenario:
    """``scenario`` with the command's ``--set`` overrides, validated as a file is."""
    overrides = _overrides(args)
    if not overrides:
        return scenario
    try:
        scenario = scenario.with_(**overrides)
    except ScenarioError as e:
        raise ScenarioError(f"{where}: --set {str(e).removeprefix('override ')}") from None
    validate(scenario, where=f"{where} with --set")
    return scenario


def _record_of_set(args) -> dict:
    """What the run's record says was overridden: {"set": {key: YAML value as given}}."""
    given = dict(text.partition("=")[::2] for text in getattr(args, "set", None) or [])
    return {"set": {k.strip(): v for k, v in given.items()}} if given else {}


def _scenario(args, **defaults) -> Scenario:
    """The command's scenario with the command's ``defaults`` (dotted keys) and its --set
    overrides, checked before anything runs."""
    return _checked(_with_set(load_scenario(args.scenario).with_(**defaults), args, args.scenario), args.scenario)


def _rate(args) -> float:
    return 1.0 if args.realtime is None else args.realtime


def _result_line(m: dict, out: Path) -> str:
    """A run's result in one line, from its metrics.json record ``m``: peak and final
    error, and whether it diverged or its force task missed."""
    contact = f"{contact_summary(m['contact'])}; " if "contact" in m else ""
    return (f"rmfc: {m['name']}: peak {m['peak_error_mm']['norm']:.3f} mm, final {m['final_error_mm']:.3f} mm, "
            f"{contact}{verdict(m)}; table in {out / 'table.md'}")


def _workers(requested: int) -> int:
    return requested or min(os.cpu_count() or 1, 8)


def _execute(sweep, filename, out: Path, args, table=None) -> int:
    """Runs the sweep of file ``filename``, writes results.jsonl, table.md, plots and what
    reproduces each run; 3 if a run diverged, else 1 if one failed, else 6 if a force task
    missed."""
    scheduler = getattr(args, "scheduler", None)
    if scheduler:
        check_scheduler(scheduler)  # before anything is written
    with claimed_folder(out, f"rmfc sweep {sweep.name}", args.force, resumed_files(sweep)):
        records = execute(sweep, out, _workers(args.workers), scheduler)
    contact = [load_result(sweep.base, o, result_path(out, sweep.base, o))
               for o, record in zip(sweep.runs, records) if "contact" in record]  # the logs to plot side by side
    write_sweep_report(records, out, contact)
    write_atomically(out / "table.md", (table or sweep_table)(records).encode())
    write_sweep_provenance(out, args.argv, sweep, filename)
    failed = [r for r in records if "error" in r]
    diverged = [r for r in records if r.get("diverged")]
    misses = [r for r in records if missed(r) and not r.get("diverged")]
    print(f"rmfc: wrote {out}/ ({len(records)} runs, {len(failed)} failed, {len(diverged)} diverged, "
          f"{len(misses)} missed)")
    return 3 if diverged else (1 if failed else (MISSED if misses else 0))


def _sweep(args) -> int:
    sweep = _swept(args.sweep, args, base=args.base)
    return _execute(sweep, args.sweep, args.out or _default_out("sweep", args.sweep, sweep.name), args)


def _swept(filename, args, base=None):
    """The sweep, its base changed by ``--set``; a key the sweep varies is refused."""
    sweep = load_sweep(filename, base=base)
    overrides = _overrides(args)
    varied = sorted({key for run in sweep.runs for key in run} & set(overrides))
    if varied:
        raise ScenarioError(f"{filename}: --set {varied[0]}: the sweep varies it; change the sweep instead")
    return load_sweep(filename, base=_with_set(sweep.base, args, filename)) if overrides else sweep


def _robustness(args) -> int:
    sweep = load_sweep("robustness")  # scenarios/sweeps/robustness.yaml
    code = _execute(sweep, "robustness", args.out, args, table=robustness_table)
    return 0 if code == 3 else code  # a fault that makes a run diverge is a finding here


def _identify(args) -> int:
    scenario = load_scenario(args.scenario)
    try:
        q0 = CheckScenario(scenario)
        static, moving, truth = identify_payload(scenario, q0, dynamic=args.dynamic)
    except (ScenarioError, ValueError) as e:  # ValueError: an unobservable pose set
        raise ScenarioError(f"{args.scenario}: {e}") from None
    out = args.out or _default_out("identify", args.scenario, scenario.name)
    claim_folder(out, f"rmfc identify {scenario.name}", args.force)
    record, text = identification_report(static, moving, truth, scenario.sensor.bias or [0.0] * 6)
    write_atomically(out / "identification.json", (json.dumps(record, indent=2) + "\n").encode())
    write_atomically(out / "identification.md", text.encode())
    write_provenance(out, args.argv, scenario)
    print(text, end="")
    print(f"rmfc: wrote {out}/")
    return 0


def _check(args) -> int:
    if args.sweep:
        sweep = _swept(args.scenario, args)
        for overrides in sweep.runs:
            _checked(sweep.base.with_(**overrides), f"{args.scenario}: run {overrides}")
        print(f"rmfc: {args.scenario}: ok ({len(sweep.runs)} runs)")
        return 0
    scenario = _with_set(load_scenario(args.scenario), args, args.scenario)
    diagram = _naming(args.scenario, MakeRmfcDiagram, scenario)
    diagram.CreateDefaultContext()
    n = diagram.GetSubsystemByName("station").GetOutputPort("actuation_applied").size()
    print(f"rmfc: {args.scenario}: ok ({scenario.controller.kind}, {n} joints)")
    return 0


def _teleop(args) -> int:
    scenario = _scenario(args)
    require_free_space(scenario, "rmfc teleop")
    if args.duration is not None and not args.duration > 0:
        raise ScenarioError(f"--duration {args.duration:g}: must be > 0 s")
    meshcat = start_meshcat(args.port, say=lambda line: print(line, flush=True))
    reached = run_teleop(scenario, meshcat, args.duration, say=lambda line: print(line, flush=True))
    print(f"rmfc: teleop: stopped at {reached:.2f} s", flush=True)
    return 0


def _diagram(args) -> None:
    scenario = load_scenario(args.scenario) if args.scenario else Scenario()
    dot = MakeRmfcDiagram(scenario).GetGraphvizString(max_depth=2)  # the station, trajectory and controller, opened
    write_atomically(args.out, dot.encode())
    print(f"rmfc: wrote {args.out} (render: dot -Tpng {args.out} -o diagram.png)")


def main(argv=None) -> int:
    args = _parser().parse_args(argv)
    args.argv = ["rmfc", *(sys.argv[1:] if argv is None else argv)]  # the command line, for provenance.json
    try:
        commands = {
            "paper": _paper, "run": _run, "sweep": _sweep, "robustness": _robustness,
            "identify": _identify, "check": _check, "diagram": _diagram,
            "robot": _robot, "control": _control, "teleop": _teleop,
        }
        code = commands[args.command](args)
    except (ScenarioError, FolderTaken) as e:
        return _refused(args, f"rmfc: error: {e}", 2)
    except (NoRobot, NoController) as e:
        return _refused(args, f"rmfc: error: {e}", 1)
    except SweepBroken as e:
        return _refused(args, f"rmfc: {e}", 1)
    except KeyboardInterrupt:
        return _refused(args, "rmfc: interrupted", 130)
    return code or 0


def _refused(args, line: str, code: int) -> int:
    """The one line on stderr and the exit code; with --debug the traceback first."""
    if args.debug:
        traceback.print_exc()
    print(line, file=sys.stderr)
    return code


def _naming(where, build, *args):
    """``build(*args)``, its ScenarioError prefixed with ``where`` (the file)."""
    try:
        return build(*args)
    except ScenarioError as e:
        message = str(e)
        raise ScenarioError(message if message.startswith(str(where)) else f"{where}: {message}") from None


def _checked(scenario, where):
    """The scenario, once everything that can be refused before simulating is checked."""
    _naming(where, CheckScenario, scenario)
    return scenario


def _diverged(results) -> int:
    """Exit code 3, with one line per diverged run, when any run diverged."""
    reasons = [f"rmfc: {r.scenario.name}: {r.diverged}" for r in results if r.diverged]
    for line in reasons:
        print(line, file=sys.stderr)
    return 3 if reasons else 0


#: The exit code of a command whose force task missed (docs/contact.md, "The verdict").
MISSED = 6


def _missed(records) -> int:
    """Exit code 6 when a run's force task missed, with one line per run that missed."""
    lines = [f"rmfc: {r['name']}: missed: {missed(r)}" for r in records if missed(r)]
    for line in lines:
        print(line, file=sys.stderr)
    return MISSED if lines else 0


if __name__ == "__main__":
    sys.exit(main())
