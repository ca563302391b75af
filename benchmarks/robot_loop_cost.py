"""``rmfc robot``'s cost per tick, the direct loop against the robot Diagram (figures, not
a timed test).

    python benchmarks/robot_loop_cost.py [--scenario link_8kg] [--ticks 3000] [--protocol rmfc] [--results FILE]

Runs ``app/robot_loop.py``'s two robots side by side on the same commands (each tick's
answers its status with the torques the status reports: the arm held where it starts),
one tick each in turn: a tick is the robot advanced to k dS plus its read offset, its
status and wrench encoded, and the answering command followed (decoded), as ``rmfc robot``
ticks less the bus. Prints p50 and p99 of each (ms) and their ratio; with ``--results``, writes
them as the section ``robot_loop_cost``.
"""

from __future__ import annotations

import argparse
import gc
import time
from pathlib import Path

from drake import lcmt_panda_status

from pair_bench import loop_cost_table
from results_md import write_section

from rmfc.app.robot_loop import DirectRobot, SimulatorRobot
from rmfc.diagrams.lcm_wire import COMMAND_TIMEOUT, PROTOCOLS, TickOffsets
from rmfc.scenario import load_scenario
from rmfc.systems.lcm.torque_command_sender import torque_command


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default="link_8kg", help="a scenario file or shipped name")
    parser.add_argument("--ticks", type=int, default=3000)
    parser.add_argument("--protocol", choices=PROTOCOLS, default="rmfc")
    parser.add_argument("--results", type=Path, help="markdown file to write the figures into")
    args = parser.parse_args(argv)
    scenario = load_scenario(args.scenario)
    robots = [kind(scenario, COMMAND_TIMEOUT, args.protocol) for kind in (DirectRobot, SimulatorRobot)]
    dS, read = scenario.sensor.period, TickOffsets(scenario)[0]
    dS_us = round(dS * 1e6)
    times = ([], [])
    gc.disable()  # as in rmfc robot's loop
    for k in range(1, args.ticks + 1):
        for robot, spent in zip(robots, times):
            begin = time.perf_counter()
            robot.advance_to(k * dS + read)
            robot.wrench()
            data = robot.status()
            published = time.perf_counter()
            # the controller's part, not timed: the torques the status reports, fresh
            command = torque_command(k * dS_us, lcmt_panda_status.decode(data).joint_torque_desired)
            begin -= time.perf_counter() - published
            robot.follow(command)
            spent.append(time.perf_counter() - begin)
    gc.enable()
    # the first ticks pay once for what Python and Drake set up
    body = loop_cost_table("robot", *(t[10:] for t in times))
    print(f"{args.scenario}, --protocol {args.protocol}, {args.ticks} ticks each, in turn\n{body}")
    if args.results:
        write_section(args.results, "robot_loop_cost", body)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
