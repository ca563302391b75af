"""How many ticks of delay beyond the driver's own each shipped real-arm scenario survives.

Drake's Franka driver follows a command from the tick after the status it answers, at
best: one tick, which a one-process run reproduces exactly as ``delays.actuation_ticks: 1``
(``tests/app/test_lcm.py`` pins the pair against it to 1e-9). Each further tick is what a
slower link or a late controller adds. A run survives d extra ticks when it runs with
``actuation_ticks = 1 + d`` unstopped by its monitor, within the controller's guard
(``guard.max_path_error``) and within twice the peak at d = 0.

    python benchmarks/delay_margin.py [SCENARIO ...] [--max-extra 8]
"""

from __future__ import annotations

import argparse

from rmfc.app.simulate import metrics, simulate
from rmfc.scenario import load_scenario

#: The shipped scenarios for a real arm (the Panda, the UR5) or a real link (the Stanford arm at 8 kg).
REAL_ARMS = ("panda", "ur5", "link_8kg")


def peak_mm(name: str, ticks: int):
    """(peak error in mm, diverged) of ``name`` with ``ticks`` of actuation delay."""
    record = metrics(simulate(load_scenario(name).with_(**{"delays.actuation_ticks": ticks})))
    return record["peak_error_mm"]["norm"], record["diverged"]


def margin(name: str, max_extra: int):
    """(the peak at the driver's tick, the extra ticks survived, the peak at the first that is not)."""
    guard_mm = load_scenario(name).guard.max_path_error * 1e3
    base, diverged = peak_mm(name, 1)
    if diverged:
        return base, -1, base
    for extra in range(1, max_extra + 1):
        peak, diverged = peak_mm(name, 1 + extra)
        if diverged or peak > min(2 * base, guard_mm):
            return base, extra - 1, peak
    return base, max_extra, None


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("scenarios", nargs="*", default=REAL_ARMS)
    parser.add_argument("--max-extra", type=int, default=8)
    args = parser.parse_args()
    print("| scenario | peak at the driver's tick (mm) | extra ticks survived | peak at the next (mm) |")
    print("|---|---|---|---|")
    for name in args.scenarios:
        base, extra, after = margin(name, args.max_extra)
        survived = "none: diverges at the driver's tick" if extra < 0 else (
            f">= {extra}" if after is None else str(extra))
        print(f"| {name} | {base:.3f} | {survived} | {'-' if after is None else f'{after:.3g}'} |", flush=True)


if __name__ == "__main__":
    main()
