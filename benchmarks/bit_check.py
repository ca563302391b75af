"""The bit-check of a refactor: every kind's run, the paper's table, a contact task and a
Diagram wired by hand, each reduced to a digest of its logs, before and after.

    python benchmarks/bit_check.py --write /tmp/before.json   # on the old code
    python benchmarks/bit_check.py --check /tmp/before.json   # on the new: exit 1 on any change

A digest is the SHA-256 of the run's logged arrays (time, control-point error, angle error,
commanded and applied torques, and a contact task's force logs) as float64 bytes: two runs
agree only if every sample of every log is the same to the bit. The runs are the 36 of
``tests/every_kind_reference.py`` (every controller kind and every slot's kind, at no load and
at 8 kg, on the path's first 1.2 s) with the identified and online payload sources at both
loads and the Panda's and UR5's shipped scenarios (36 in all), the paper's table (``rmfc paper``'s 8 runs), the shipped
contact task, and ``examples/station_and_controller.py``'s hand wiring.
"""

import argparse
import hashlib
import json
import runpy
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))

from every_kind_reference import DURATION, LOADS, RUNS  # noqa: E402

from rmfc.app.simulate import simulate  # noqa: E402
from rmfc.scenario import load_scenario  # noqa: E402

PAPER_MASSES = (0.0, 2.0, 4.0, 8.0)  # kg; with N = 1 and 2: the paper's table
REAL_ARMS = ("panda", "ur5")  # their shipped scenarios: DelayTolerant, the null space


def digest(result) -> str:
    logs = [result.t, result.p_error, result.angle_error, result.actuation, result.applied_actuation]
    if result.contact is not None:
        logs += [np.asarray(getattr(result.contact, name), dtype=float)
                 for name in ("force_command", "phase")]
    h = hashlib.sha256()
    for log in logs:
        h.update(np.ascontiguousarray(log, dtype=np.float64).tobytes())
    return h.hexdigest()


def runs():
    """name -> a function returning its digest."""
    paper = load_scenario("paper")
    table = {f"paper table, {m:g} kg, N = {n}": (lambda m=m, n=n: simulate(
        paper.with_(**{"payload.mass": m, "controller.N": n}))) for m in PAPER_MASSES for n in (1, 2)}
    kinds = {name: (lambda o=o: simulate(paper.with_(**o), duration=DURATION)) for name, o in RUNS.items()}
    sources = {f"payload.source: {source}, {load}": (lambda source=source, mass=mass: simulate(
        paper.with_(**{"payload.source": source, "payload.mass": mass}), duration=DURATION))
        for source in ("identified", "online") for load, mass in LOADS.items()}
    arms = {name: (lambda name=name: simulate(load_scenario(name), duration=DURATION)) for name in REAL_ARMS}
    contact = {"contact": lambda: simulate(load_scenario("contact"))}
    return {**kinds, **sources, **arms, **table, **contact}


def hand_wired() -> str:
    """The example's hand-wired Diagram, built by its own ``build``: its state log's digest."""
    from pydrake.systems.analysis import Simulator

    build = runpy.run_path(str(ROOT / "examples" / "station_and_controller.py"))["build"]
    diagram = build(load_scenario("paper_8kg"))
    simulator = Simulator(diagram)
    simulator.AdvanceTo(DURATION)
    log = diagram.GetSubsystemByName("state_log").FindLog(simulator.get_context())
    return hashlib.sha256(np.ascontiguousarray(log.data(), dtype=np.float64).tobytes()).hexdigest()


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    mode = parser.add_mutually_exclusive_group(required=True)
    mode.add_argument("--write", type=Path, help="record the digests here")
    mode.add_argument("--check", type=Path, help="compare with the digests recorded here")
    args = parser.parse_args()
    found = {name: digest(run()) for name, run in runs().items()}
    found["hand wiring (examples/station_and_controller.py)"] = hand_wired()
    if args.write:
        args.write.write_text(json.dumps(found, indent=1) + "\n")
        print(f"wrote {len(found)} digests to {args.write}")
        return 0
    before = json.loads(args.check.read_text())
    changed = [name for name in before if found.get(name) != before[name]]
    new = [name for name in found if name not in before]
    for name in changed:
        print(f"changed: {name}")
    for name in new:
        print(f"new (not checked): {name}")
    print(f"{len(before) - len(changed)} of {len(before)} runs bit-identical")
    return 1 if changed else 0


if __name__ == "__main__":
    sys.exit(main())
