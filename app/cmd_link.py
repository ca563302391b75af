"""``rmfc robot`` and ``rmfc control``: the two ends of the LCM link, each in real time,
then what each records of the link."""

from __future__ import annotations

import dataclasses
from contextlib import nullcontext

from rmfc.app.arguments import default_out, record_of_set, scenario_of
from rmfc.app.control import TICK as CONTROL_TICK, ControlOptions, run_control
from rmfc.app.exit_codes import diverged
from rmfc.app.files import claimed_folder
from rmfc.app.lcm_link import check_url, load_faults
from rmfc.app.provenance import write_provenance
from rmfc.app.records import write_json, write_metrics
from rmfc.app.report import write_report
from rmfc.app.robot import RobotOptions, exit_code, run_robot
from rmfc.diagrams.lcm_wire import Channels, DefaultChannels
from rmfc.scenario import ScenarioError, require_free_space


def _channels(args) -> Channels:
    """The channels given, the protocol's for the others."""
    given = {name: getattr(args, f"{name}_channel") for name in dataclasses.asdict(Channels())}
    return dataclasses.replace(DefaultChannels(args.protocol), **{k: v for k, v in given.items() if v is not None})


def _ms(value) -> str:
    return "-" if value is None else f"{value:.3f} ms"


def _robot_options(args) -> RobotOptions:
    """The robot's options from its arguments, each refused out of range."""
    if not 0 < args.timeout <= 1000 or not 0 < args.wait:
        raise ScenarioError(f"--timeout {args.timeout:g} ms, --wait {args.wait:g} s: need 0 < timeout <= 1000, wait > 0")
    if not 0.01 <= args.rate <= 1.0:
        raise ScenarioError(f"--rate {args.rate:g}: must be in [0.01, 1]")
    check_url(args.lcm)
    return RobotOptions(args.lcm, _channels(args), args.timeout * 1e-3, args.wait, load_faults(args.faults),
                        args.lockstep, args.rate, args.protocol, args.timing, args.cpu)


def robot(args) -> int:
    scenario = scenario_of(args)
    require_free_space(scenario, "rmfc robot")
    options = _robot_options(args)
    out = args.out or default_out("robot", args.scenario, scenario.name)
    with claimed_folder(out, f"rmfc robot {scenario.name}", args.force):
        print(f"rmfc: robot: {scenario.name} on {args.lcm}, holding until a command on {options.channels.command}",
              flush=True)
        run = run_robot(scenario, options)
    extra = {"command": f"rmfc robot {args.scenario}", "lcm": run.lcm, "interrupted": run.interrupted,
             "outcome": run.outcome, **record_of_set(args)}
    if run.result is None:
        write_metrics(out, extra, [])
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
    return run.exit_code or diverged([run.result] if run.result else [])


def control(args) -> int:
    scenario = scenario_of(args, controller_tick=CONTROL_TICK)
    require_free_space(scenario, "rmfc control")
    if not args.startup_timeout > 0:
        raise ScenarioError(f"--startup-timeout: must be > 0 s, got {args.startup_timeout:g}")
    check_url(args.lcm)
    options = ControlOptions(args.lcm, _channels(args), args.startup_timeout, load_faults(args.faults), args.protocol,
                             args.cpu)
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
        write_json(args.out / "control.json", {**record, **record_of_set(args)})
        write_provenance(args.out, args.argv, scenario)
    return exit_code(record["outcome"], record["interrupted"])
