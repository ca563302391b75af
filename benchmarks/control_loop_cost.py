"""``rmfc control``'s compute per tick, the direct loop against the Simulator loop (figures,
not a timed test).

    python benchmarks/control_loop_cost.py [--scenario paper_8kg] [--ticks 3000] [--results FILE]

Builds ``MakeLcmController`` twice on one in-memory LCM bus, with ``controller_tick: fused``,
and runs ``app/control_loop.py``'s two loops side by side on the same statuses (the arm at
rest at its start, holding itself; the wrist reading the load's weight), one tick each in
turn: a tick is the status decoded (as `rmfc control` decodes it), the controller ticked and the command encoded, as
``rmfc control`` times it less the publish. Prints p50 and p99 of each (ms) and their
ratio; with ``--results``, writes them as the section ``control_loop_cost``.
"""

from __future__ import annotations

import argparse
import gc
import time
from pathlib import Path

import numpy as np
from drake import lcmt_force_torque, lcmt_panda_status
from pydrake.lcm import DrakeLcm

from pair_bench import loop_cost_table
from results_md import write_section

from rmfc.app.control_loop import DirectLoop, MakeControlLoop, SimulatorLoop
from rmfc.systems.lcm.arm_status_sender import decode_status
from rmfc.diagrams.controller_ports import MakeControllerModel
from rmfc.diagrams.lcm_wire import Channels
from rmfc.diagrams.over_lcm import MakeLcmController
from rmfc.scenario import load_scenario

DS_US = 1000


def _feed(model):
    """(status at rest at the start, holding torques; the wrench of the load there)."""
    q0, arm = model.q0, model.arm
    status = lcmt_panda_status()
    status.num_joints, n = len(q0), len(q0)
    status.joint_position = status.joint_position_desired = list(q0)
    status.joint_velocity = status.joint_velocity_desired = status.joint_acceleration_desired = [0.0] * n
    status.joint_torque = status.joint_torque_desired = list(arm.holding_torque(q0))
    status.joint_torque_external = [0.0] * n
    wrench = lcmt_force_torque()
    wrench.tx, wrench.ty, wrench.tz, wrench.fx, wrench.fy, wrench.fz = arm.gravity_wrench(arm.load, q0)
    return status, wrench


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default="paper_8kg", help="a scenario file or shipped name")
    parser.add_argument("--ticks", type=int, default=3000)
    parser.add_argument("--results", type=Path, help="markdown file to write the figures into")
    args = parser.parse_args(argv)
    scenario = load_scenario(args.scenario).with_(controller_tick="fused")
    bus, channels, model = DrakeLcm("memq://"), Channels(), MakeControllerModel(scenario)
    loops = (MakeControlLoop(MakeLcmController(scenario, bus, channels), scenario, model.arm, bus, channels, False),
             SimulatorLoop(MakeLcmController(scenario, bus, channels), model.arm))
    if not isinstance(loops[0], DirectLoop):
        parser.error(f"{args.scenario}: the direct loop does not run {loops[0].why}")
    status, wrench = _feed(model)
    s0 = 1_000_000
    times = ([], [])
    gc.disable()  # as in rmfc control's loop
    for k in range(args.ticks):
        status.utime = status.robot_utime = wrench.timestamp = s0 + k * DS_US
        bus.Publish(channels.wrench, wrench.encode())
        bus.Publish(channels.status, status.encode())
        data = status.encode()
        bus.HandleSubscriptions(0)
        for loop, spent in zip(loops, times):
            begin = time.perf_counter()
            decoded = decode_status(data)
            if k == 0:
                loop.start(s0, DS_US, np.asarray(decoded.joint_position),
                           np.asarray(decoded.joint_torque_desired))
            loop.command(decoded.utime, decoded)
            spent.append(time.perf_counter() - begin)
    gc.enable()
    body = loop_cost_table("loop", *(t[1:] for t in times))
    print(f"{args.scenario}, {args.ticks} ticks each, in turn\n{body}")
    if args.results:
        write_section(args.results, "control_loop_cost", body)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
