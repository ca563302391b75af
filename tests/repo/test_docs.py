"""The repository describes the algorithm itself, and points nowhere outside itself."""

import re
from pathlib import Path
from typing import get_args

import pytest

from helpers import REPO
from rmfc.app.report import table_markdown
from rmfc.app.schema_doc import schema_markdown
from rmfc.app.simulate import metrics, simulate
from rmfc.contact_config import ContactConfig
from rmfc.controller_config import PAYLOAD_SOURCES, SENSOR_MODELS, SLOT_CONFIGS, ControllerConfig, DampingConfig
from rmfc.scenario import Scenario

SHIPPED = ("README.md", "docs", "rmfc", "systems", "diagrams", "app", "models", "scenarios",
           "notebooks", "examples", "benchmarks")
OUTSIDE = re.compile(r"\.\./shared|shared/(spec|seed)|\bthe spec\b|\(spec\b|\bspec section\b|\bspec's\b")
STAGES = ("mass_centre_error", "mass_centre_servo", "wrist_gravity_model",
          "force_convergent_estimator", "jacobian_transpose_map")


def _text_files():
    for entry in SHIPPED:
        path = REPO / entry
        for file in [path] if path.is_file() else sorted(path.rglob("*")):
            if file.suffix in (".md", ".py", ".yaml", ".ipynb", ".urdf", ".xml", ".dot"):
                yield file


def test_nothing_points_outside_the_repository():
    hits = [
        f"{file.relative_to(REPO)}:{n}: {line.strip()}"
        for file in _text_files()
        for n, line in enumerate(file.read_text().splitlines(), 1)
        if OUTSIDE.search(line)
    ]
    assert not hits, "\n".join(hits)


def test_the_algorithm_description_has_every_stage_and_the_open_choices():
    text = (REPO / "docs" / "algorithm.md").read_text()
    for needle in ("F_aw ← F_aw + g (F_mw − F_o)", "ζ = (m_a + m_e)/m_e", "D(r) = Tr(r) Ra(r) Ro(r)",
                   "## 11. Choices the paper leaves open", "## 13. Stability notes", "POSC3"):
        assert needle in text, needle


@pytest.mark.parametrize("stage", STAGES)
def test_readme_and_stage_docstrings_point_to_the_algorithm(stage):
    assert "docs/algorithm.md" in (REPO / "README.md").read_text()
    assert "docs/algorithm.md" in (REPO / "systems" / "stages" / f"{stage}.py").read_text().split('"""')[1]


def test_the_scenario_schema_page_is_written_from_the_dataclasses():
    assert (REPO / "docs" / "scenario.md").read_text() == schema_markdown(), (
        "docs/scenario.md is stale: python -m rmfc.app.schema_doc > docs/scenario.md")


def test_the_readme_is_read_in_ten_minutes():
    assert len((REPO / "README.md").read_text().splitlines()) <= 300


LINK = re.compile(r"\]\(([^)#\s]+)(?:#[^)]*)?\)")


@pytest.mark.parametrize("page", ["README.md", *sorted(p.name for p in (REPO / "docs").glob("*.md"))])
def test_every_relative_link_of_the_docs_resolves(page):
    path = REPO / page if page == "README.md" else REPO / "docs" / page
    broken = [target for target in LINK.findall(path.read_text())
              if "://" not in target and not (path.parent / target).exists()]
    assert not broken, broken


def test_the_results_page_shows_the_papers_table_with_the_columns_table_md_has():
    record = metrics(simulate(Scenario(), duration=0.02))
    header = table_markdown([record]).splitlines()[0]
    text = (REPO / "docs" / "results.md").read_text()
    assert header in text
    rows = [line for line in text.splitlines() if re.match(r"^\| (no load|\d kg) \| [12] \| physical \|", line)]
    assert len(rows) == 8


#: Every table of kinds a scenario chooses from: each tag's Union, each string key's table.
UNIONS = (*SLOT_CONFIGS.values(), DampingConfig, ControllerConfig, ContactConfig)
TABLES = {"sensor.model": SENSOR_MODELS, "payload.source": PAYLOAD_SOURCES}


def test_the_schema_page_lists_every_kind_of_every_union_and_table():
    text = (REPO / "docs" / "scenario.md").read_text()
    for union in UNIONS:
        for member in get_args(union):
            assert re.search(rf"!{member.__name__}\b", text), member.__name__
    for key, table in TABLES.items():
        for name in table:
            assert f"`{name}`" in text, (key, name)


def test_the_paper_scenarios_comments_point_to_the_schema_page_and_list_no_kinds():
    """The comments list no kinds by hand (a new kind would leave them stale): they point
    to docs/scenario.md, written from the Unions."""
    text = (REPO / "scenarios" / "paper.yaml").read_text()
    assert "docs/scenario.md" in text
    comments = "\n".join(line.partition("#")[2] for line in text.splitlines())
    for union in UNIONS:  # the kind in use may be named; two are a list
        named = [m.__name__ for m in get_args(union) if re.search(rf"!{m.__name__}\b", comments)]
        assert len(named) <= 1, f"scenarios/paper.yaml's comments list kinds: {named}"
    for key, table in TABLES.items():
        assert " | ".join(table) not in comments, key
