"""The force task over the face's stiffness and the commanded force (figures, not a test).

    python benchmarks/contact_stiffness.py [--quick] [--payload KG] [--noise] [--model M] [--results FILE]

The shipped ``contact`` scenario (RMFC with the stiff face's blocks: k̂ on touch, the
normal damping from k̂, the slowed touch, the force integral, the friction feedforward
along the slide; docs/contact.md, "Stiff faces") on faces of 5e3 to 1e7 N/m pressed with
5, 10 and 20 N; at 10 N, RMFC with each block ablated (its key's first kind); at every
force, the hybrid OSC and a JT PD push (its depth tuned to the force on that face, as an
impedance user would). Each run is ``rmfc run contact --set
contact.stiffness=K --set contact.force=F [...]`` in process, one at a time. The columns
are the issue's targets, after the first 50 ms of contact: contact lost (ms), force RMS
over the slide (N), impact peak over the commanded force, tangential peak (mm).
``--payload 3`` adds a 3 kg load, ``--noise`` a real F/T sensor's noise (sigma 0.2 N,
0.01 N m), ``--model`` the contact model (``contact.model``). The table goes into
``benchmarks/results.md``.
"""

from __future__ import annotations

import argparse
import math
import time
from pathlib import Path

from rmfc.app.contact import contact_metrics
from rmfc.app.simulate import checked_divergence, simulate
from rmfc.scenario import load_scenario

from results_md import RESULTS, write_section

STIFFNESSES = (5e3, 2e4, 1e5, 1e6, 1e7)  # N/m
FORCES = (5.0, 10.0, 20.0)  # N
#: At 10 N: RMFC with one block ablated, and the baselines.
ABLATIONS = {
    "with k̂ on touch": {"contact.stiffness_estimate": "!OnTouch {}"},
    "fixed damping": {"contact.normal_damping_law": "!Fixed {}"},
    "full-speed touch": {"contact.impact": "!FullSpeed {}"},
    "with the force integral": {"contact.integral": "!ForceIntegral {}"},
    "no friction feedforward": {"contact.friction_feedforward": "!NoFeedforward {}"},
}
#: On the stiffest faces, at every force: RMFC with a 1 ms servo (N = 1) and its slowed touch
#: planned for the face's stiffness (the face's mode is faster than a 2 ms servo can damp).
FAST_FACES = (1e6, 1e7)  # N/m


def fast_servo(k: float) -> dict:
    return {"controller.servo_period": 0.001, "controller.N": 1, "contact.expected_stiffness": k}


BASELINES = {
    "hybrid OSC": {"controller": "!Osc {p_SC: [0, 0, 0.2], wn: 50.0}"},
    "JT PD push": {"controller": "!JtGravity {p_SC: [0, 0, 0.2], wn: 50.0}"},
}
#: The JT PD's stiffness at C on the Stanford arm (N/m): 62 N at 5 mm into the 2e4 face
#: (docs/contact.md, the baselines) is 3.3e4 in series with the face.
JT_STIFFNESS = 3.3e4
NOISE = [0.01, 0.01, 0.01, 0.2, 0.2, 0.2]


def overrides(k: float, force: float, extra: dict, args) -> dict:
    """The run's ``--set``s: the face, the force, the variant's, the flags'."""
    keys = {"contact.stiffness": k, "contact.force": force, **extra}
    if "JtGravity" in str(extra.get("controller", "")):  # the push: its depth for the force on this face
        keys["contact.push_depth"] = force * (1 / JT_STIFFNESS + 1 / k)
    if args.payload:
        keys["payload.mass"] = args.payload
    if args.noise:
        keys["sensor.noise_sigma"] = NOISE
    if args.model:
        keys["contact.model"] = args.model
    if args.model == "hydroelastic":  # the modulus whose stiffness at the force is k's
        keys["contact.hydroelastic_modulus"] = matching_modulus(k, force)
    return keys


def matching_modulus(k: float, force: float) -> float:
    """E (Pa) of the shipped box and probe whose stiffness at ``force`` is ``k``:
    E = k^2 H / (4 pi R f), H the box's smallest half size, R the probe's radius."""
    face = load_scenario("contact").contact
    return k**2 * (min(face.size) / 2) / (4 * math.pi * face.probe_radius * force)


def run(keys: dict) -> dict:
    """The contact figures of one run (None where it has none)."""
    scenario = load_scenario("contact").with_(**keys)
    result = checked_divergence(simulate(scenario))
    c = contact_metrics(result)
    if not c.get("touched"):
        return {"verdict": "never touched"}
    verdict = ("diverged" if result.diverged else "missed" if c["missed"] else "tracked")
    return {"lost": c["contact_lost_after_touch_ms"], "rms": c["force_rms_error_N"],
            "impact": c["impact_peak_N"] / scenario.contact.force, "tangential": c["tangential_peak_mm"],
            "verdict": verdict}


def _cell(value, fmt: str) -> str:
    return "-" if value is None else format(value, fmt)


def row(name: str, k: float, force: float, figures: dict) -> str:
    f = figures
    return (f"| {name} | {k:.0e} | {force:g} | {_cell(f.get('lost'), '.0f')} | {_cell(f.get('rms'), '.3f')} | "
            f"{_cell(f.get('impact'), '.2f')} | {_cell(f.get('tangential'), '.3f')} | {f['verdict']} |")


def grid(args) -> list:
    """(name, k, force, extra) of each run: RMFC over the grid, with a 1 ms servo on the
    stiffest faces, then the ablations at 10 N and the baselines over the grid."""
    ks, forces = ((2e4, 1e6), (10.0,)) if args.quick else (STIFFNESSES, FORCES)
    runs = [("RMFC", k, f, {}) for k in ks for f in forces]
    fast = [] if args.quick else [("RMFC, 1 ms servo", k, f, fast_servo(k)) for k in FAST_FACES for f in FORCES]
    if args.quick or args.rmfc_only:
        return runs + fast
    ablations = [(name, k, 10.0, extra) for name, extra in ABLATIONS.items() for k in ks]
    return runs + fast + ablations + [(name, k, f, extra) for name, extra in BASELINES.items() for k in ks for f in forces]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="RMFC at 10 N on 2e4 and 1e6 N/m only")
    ap.add_argument("--rmfc-only", action="store_true", help="RMFC's grid alone, no ablations or baselines")
    ap.add_argument("--payload", type=float, default=0.0, help="a load of this mass (kg)")
    ap.add_argument("--noise", action="store_true", help="a real F/T sensor's noise, sigma 0.2 N, 0.01 N m")
    ap.add_argument("--model", choices=("point", "hydroelastic"), help="contact.model")
    ap.add_argument("--results", type=Path, default=RESULTS, help="markdown file to write into")
    args = ap.parse_args(argv)
    lines = ["| controller | face (N/m) | force (N) | contact lost after 50 ms (ms) | force RMS (N) | "
             "impact / commanded | tangential peak (mm) | verdict |", "|---|---|---|---|---|---|---|---|"]
    start = time.perf_counter()
    for name, k, force, extra in grid(args):
        lines.append(row(name, k, force, run(overrides(k, force, extra, args))))
        print(lines[-1], flush=True)
    flags = ", ".join(f for f, on in (("quick", args.quick), (f"payload {args.payload:g} kg", args.payload),
                                      ("sensor noise", args.noise), (f"model {args.model}", args.model)) if on)
    text = (f"The shipped `contact` task over the face's stiffness and force{f' ({flags})' if flags else ''}; "
            "targets after the first 50 ms of contact: contact never lost, force RMS <= 0.1 N, impact <= 2x, "
            f"tangential peak <= 1 mm. {time.perf_counter() - start:.0f} s wall.\n\n" + "\n".join(lines))
    name = "contact_stiffness" + "".join(f"_{s}" for s, on in (("quick", args.quick), ("payload", args.payload),
                                                               ("noise", args.noise), (args.model, args.model)) if on)
    write_section(args.results, name, text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
