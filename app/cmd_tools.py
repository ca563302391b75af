"""The commands that run no scenario's motion: ``rmfc check``, ``identify``, ``teleop``
and ``diagram``."""

from __future__ import annotations

from functools import partial

from rmfc.app.arguments import checked, default_out, naming, scenario_of, swept, with_set
from rmfc.app.control import TICK as CONTROL_TICK
from rmfc.app.files import claim_folder, write_atomically
from rmfc.app.provenance import write_provenance
from rmfc.app.records import write_json
from rmfc.app.report_identify import identification_report
from rmfc.app.teleop import run_teleop
from rmfc.app.viewer import start_meshcat
from rmfc.diagrams.payload_experiment import identify_payload
from rmfc.diagrams.rmfc_diagram import CheckScenario, MakeRmfcDiagram
from rmfc.scenario import Scenario, ScenarioError, load_scenario, require_free_space


def identify(args) -> int:
    scenario = load_scenario(args.scenario)
    try:
        q0 = CheckScenario(scenario)
        static, moving, truth = identify_payload(scenario, q0, dynamic=args.dynamic)
    except (ScenarioError, ValueError) as e:  # ValueError: an unobservable pose set
        raise ScenarioError(f"{args.scenario}: {e}") from None
    out = args.out or default_out("identify", args.scenario, scenario.name)
    claim_folder(out, f"rmfc identify {scenario.name}", args.force)
    record, text = identification_report(static, moving, truth, scenario.sensor.bias or [0.0] * 6)
    write_json(out / "identification.json", record)
    write_atomically(out / "identification.md", text.encode())
    write_provenance(out, args.argv, scenario)
    print(text, end="")
    print(f"rmfc: wrote {out}/")
    return 0


def check(args) -> int:
    if args.sweep:
        sweep = swept(args.scenario, args)
        for overrides in sweep.runs:
            checked(sweep.base.with_(**overrides), f"{args.scenario}: run {overrides}")
        print(f"rmfc: {args.scenario}: ok ({len(sweep.runs)} runs)")
        return 0
    scenario = with_set(load_scenario(args.scenario), args, args.scenario)
    diagram = naming(args.scenario, MakeRmfcDiagram, scenario)
    diagram.CreateDefaultContext()
    n = diagram.GetSubsystemByName("station").GetOutputPort("actuation_applied").size()
    print(f"rmfc: {args.scenario}: ok ({scenario.controller.kind}, {n} joints)")
    return 0


def teleop(args) -> int:
    scenario = scenario_of(args, controller_tick=CONTROL_TICK)  # a real-time command: fused unless --set
    require_free_space(scenario, "rmfc teleop")
    if args.duration is not None and not args.duration > 0:
        raise ScenarioError(f"--duration {args.duration:g}: must be > 0 s")
    meshcat = start_meshcat(args.port, say=partial(print, flush=True))
    reached = run_teleop(scenario, meshcat, args.duration, say=partial(print, flush=True))
    print(f"rmfc: teleop: stopped at {reached:.2f} s", flush=True)
    return 0


def diagram(args) -> None:
    scenario = load_scenario(args.scenario) if args.scenario else Scenario()
    dot = MakeRmfcDiagram(scenario).GetGraphvizString(max_depth=2)  # the station, trajectory and controller, opened
    write_atomically(args.out, dot.encode())
    print(f"rmfc: wrote {args.out} (render: dot -Tpng {args.out} -o diagram.png)")
