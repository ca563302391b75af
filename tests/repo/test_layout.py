"""The package's layers: imports only go downward, with no cycles and no hidden imports."""

import ast
from pathlib import Path

import pytest

import rmfc

from helpers import REPO
# folder -> (package it maps to, layer); a module may import from its layer and below.
FOLDERS = {
    "scenarios": ("rmfc.scenarios", 0),
    "models": ("rmfc.models", 0),
    "rmfc": ("rmfc", 1),  # the math; its __init__ is the public API, above everything
    "systems": ("rmfc.systems", 2),
    "diagrams": ("rmfc.diagrams", 3),
    "app": ("rmfc.app", 4),
}
FACADE = ("rmfc", 5)
#: The scenario's schema: each slot's configs live with their blocks in systems/, and the
#: schema gathers them, so it sits above systems/ and below the diagrams built from it.
SCHEMA = {"rmfc.controller_config": 2.5, "rmfc.contact_config": 2.5, "rmfc.scenario": 2.5, "rmfc.scenario_checks": 2.5,
          "rmfc.scenario_overrides": 2.5, "rmfc.scenario_schema": 2.5, "rmfc.scenario_yaml": 2.5}


def _modules() -> dict:
    """module name -> (path, layer), of every module in the folders and their subfolders."""
    modules = {}
    for folder, (package, layer) in FOLDERS.items():
        for path in sorted((REPO / folder).rglob("*.py")):
            parts = path.relative_to(REPO / folder).with_suffix("").parts
            name = ".".join((package, *parts[:-1], *([] if parts[-1] == "__init__" else parts[-1:])))
            modules[name] = (path, FACADE[1] if name == FACADE[0] else SCHEMA.get(name, layer))
    return modules


MODULES = _modules()


def _imports(tree) -> list:
    """(rmfc module imported, at module level?) for every import of the package."""
    found = []
    top = set(map(id, tree.body))
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.module and node.module.split(".")[0] == "rmfc":
            names = [f"{node.module}.{a.name}" for a in node.names]
            targets = [n for n in names if n in MODULES] or [node.module]
        elif isinstance(node, ast.Import):
            targets = [a.name for a in node.names if a.name.split(".")[0] == "rmfc"]
        else:
            continue
        found += [(t, id(node) in top) for t in targets]
    return found


def _graph() -> dict:
    return {
        name: {t for t, _ in _imports(ast.parse(path.read_text())) if t in MODULES}
        for name, (path, _) in MODULES.items()
    }


def test_every_module_is_mapped():
    assert len(MODULES) > 40
    assert {"rmfc.scenario", "rmfc.app.cli", "rmfc.diagrams.station", "rmfc.app.files",
            "rmfc.systems.stages.mass_centre_error", "rmfc.systems.lcm.command_watchdog"} <= set(MODULES)


#: systems/ by role: each subfolder's package docstring says what lives there.
ROLES = ("stages", "robust", "extensions", "sensors", "baselines", "lcm", "monitoring", "teleop", "contact")


def test_systems_live_in_folders_by_role_each_saying_what_it_holds():
    systems = REPO / "systems"
    assert [p.name for p in systems.glob("*.py")] == ["__init__.py"]
    assert sorted(p.name for p in systems.iterdir() if p.is_dir() and p.name != "__pycache__") == sorted(ROLES)
    for role in ROLES:
        doc = ast.get_docstring(ast.parse((systems / role / "__init__.py").read_text()))
        assert doc and "\n" not in doc.strip(), f"systems/{role}/__init__.py needs a one-line docstring"
        assert len(list((systems / role).glob("[!_]*.py"))) >= 2, role


def test_the_packaging_lists_every_package():
    text = (REPO / "pyproject.toml").read_text()
    for role in ROLES:
        assert f'"rmfc.systems.{role}"' in text, role


@pytest.mark.parametrize("name", sorted(MODULES))
def test_imports_only_go_downward_and_sit_at_module_level(name):
    path, layer = MODULES[name]
    for target, at_top in _imports(ast.parse(path.read_text())):
        assert at_top, f"{name} imports {target} inside a function or block"
        assert target in MODULES, f"{name} imports {target}, which no folder holds"
        assert MODULES[target][1] <= layer, f"{name} (layer {layer}) imports {target} (layer {MODULES[target][1]})"


def test_the_import_graph_has_no_cycle():
    graph, done, stack = _graph(), set(), []

    def visit(node):
        if node in stack:
            raise AssertionError(" -> ".join(stack[stack.index(node):] + [node]))
        if node in done:
            return
        stack.append(node)
        for target in graph[node] - {node}:
            visit(target)
        stack.pop()
        done.add(node)

    for node in graph:
        visit(node)


def test_file_helpers_live_apart_from_plotting():
    imports = {t for t, _ in _imports(ast.parse((REPO / "app" / "files.py").read_text()))}
    source = (REPO / "app" / "files.py").read_text()
    assert "matplotlib" not in source and not imports
    assert "def write_atomically" not in (REPO / "app" / "report.py").read_text()


def test_the_public_api_is_importable_from_rmfc():
    for name in ("Scenario", "load_scenario", "MakeArmStation", "MakeRmfcController",
                 "MakeTrajectorySource", "MakeRmfcDiagram", "simulate", "metrics"):
        assert callable(getattr(rmfc, name)), name
