"""The ``rmfc`` command: its arguments, and which command module runs each subcommand
(the paper's grid, one run, sweeps, checks, payload identification, the LCM link)."""

from __future__ import annotations

import argparse
import dataclasses
import sys
import traceback
from pathlib import Path

from rmfc.app import cmd_link, cmd_run, cmd_sweep, cmd_tools
from rmfc.app.control import NoRobot
from rmfc.app.files import FolderTaken
from rmfc.app.lcm_link import DEFAULT_URL
from rmfc.app.robot import TIMINGS, NoController
from rmfc.app.sweep import SweepBroken
from rmfc.diagrams.lcm_wire import COMMAND_TIMEOUT, PROTOCOLS, Channels, DefaultChannels
from rmfc.scenario import ScenarioError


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
    _add_simulating(commands, writes, sets)
    _add_checking(commands, common, writes, sets)
    _add_link(commands, writes, sets)
    _add_viewing(commands, common, sets)
    return parser


def _add_simulating(commands, writes, sets) -> None:
    """paper, run, sweep and robustness: the commands that simulate scenarios."""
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


def _add_checking(commands, common, writes, sets) -> None:
    """identify and check: the commands that check or estimate, simulating no run."""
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


def _add_link(commands, writes, sets) -> None:
    """robot and control: the two ends of the LCM link, sharing its arguments."""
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
    link.add_argument("--cpu", type=int, metavar="N", help="pin the process to core N (os.sched_setaffinity; "
                                                        "default: any), one for each end on one machine")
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


def _add_viewing(commands, common, sets) -> None:
    """teleop and diagram."""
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


COMMANDS = {
    "paper": cmd_run.paper, "run": cmd_run.run, "sweep": cmd_sweep.sweep, "robustness": cmd_sweep.robustness,
    "identify": cmd_tools.identify, "check": cmd_tools.check, "diagram": cmd_tools.diagram,
    "robot": cmd_link.robot, "control": cmd_link.control, "teleop": cmd_tools.teleop,
}


def main(argv=None) -> int:
    args = _parser().parse_args(argv)
    args.argv = ["rmfc", *(sys.argv[1:] if argv is None else argv)]  # the command line, for provenance.json
    try:
        code = COMMANDS[args.command](args)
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


if __name__ == "__main__":
    sys.exit(main())
