"""docs/extending.md, followed literally in a copy of the package: its module, its Union line
and its schema command are all a new estimator takes, and nothing else needs editing.

The copy is the repository's own files (the package's folders, docs/ and tests/) in a
temporary folder, with a package tree of symlinks that mirrors pyproject.toml's package-dir
mapping, put first on PYTHONPATH (ahead of the editable install's finder).
"""

import hashlib
import json
import os
import re
import shlex
import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

from helpers import REPO

#: Copied, so that following the page edits the copy; everything else is linked, read only.
COPIED = ("rmfc", "systems", "diagrams", "app", "scenarios", "docs", "tests", "README.md", "pyproject.toml")
LEFT_OUT = (".git", ".venv", "out", ".pytest_cache")
CACHES = shutil.ignore_patterns("__pycache__", ".pytest_cache")

#: A short run (two set points 2 inches apart), so that each CLI run takes seconds.
SHORT = """\
name: {name}
trajectory:
  set_points:
    - name: POSC1
      rows: [[0, 1, 0, 30], [0.6, 0, 0.8, 10], [0.8, 0, -0.6, 2]]
    - name: POSC2
      rows: [[0, 1, 0, 30], [0.6, 0, 0.8, 10], [0.8, 0, -0.6, 4]]
  segment_time: 0.2
  transition_time: 0.05
  settle_time: 0.0
"""


def _copy(tmp: Path) -> tuple:
    """(the repository's copy, the folder to put on PYTHONPATH)."""
    repo = tmp / "repo"
    repo.mkdir()
    for entry in REPO.iterdir():
        if entry.name in LEFT_OUT:
            continue
        if entry.name in COPIED:
            if entry.is_dir():
                shutil.copytree(entry, repo / entry.name, ignore=CACHES)
            else:
                shutil.copy2(entry, repo / entry.name)
        else:
            (repo / entry.name).symlink_to(entry)
    package_dirs = tomllib.loads((repo / "pyproject.toml").read_text())["tool"]["setuptools"]["package-dir"]
    root = tmp / "pkg"
    top = root / package_dirs["rmfc"]
    top.mkdir(parents=True)
    for entry in (repo / package_dirs["rmfc"]).iterdir():
        if entry.name != "__pycache__":
            (top / entry.name).symlink_to(entry)
    for package, folder in package_dirs.items():
        parts = package.split(".")
        if len(parts) == 2:  # rmfc.systems -> systems/ (deeper ones live inside these)
            (top / parts[1]).symlink_to(repo / folder)
    return repo, root


def _files(repo: Path) -> dict:
    """path -> digest of every copied file (what following the page may change)."""
    found = {}
    for name in COPIED:
        path = repo / name
        for file in [path] if path.is_file() else path.rglob("*"):
            if file.is_file() and "__pycache__" not in file.parts and ".pytest_cache" not in file.parts:
                found[str(file.relative_to(repo))] = hashlib.sha256(file.read_bytes()).hexdigest()
    return found


def _section(page: str, start: str, end: str) -> str:
    return page[page.index(start):page.index(end) if end else None]


def _blocks(text: str, language: str) -> list:
    return re.findall(rf"```{language}\n(.*?)```", text, re.S)


def _run(args, cwd: Path, env: dict) -> subprocess.CompletedProcess:
    done = subprocess.run(args, cwd=cwd, env=env, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, f"{' '.join(map(str, args))}:\n{done.stdout}\n{done.stderr}"
    return done


def _label_and_scenario(out: Path) -> tuple:
    record = json.loads((out / "metrics.json").read_text())["runs"][0]
    return record["controller"], (out / "scenario.yaml").read_text()


@pytest.mark.slow
def test_following_the_page_in_a_copy_of_the_package_adds_a_kind_and_needs_nothing_else(tmp_path):
    repo, root = _copy(tmp_path)
    env = {**os.environ, "PYTHONPATH": str(root)}
    before = _files(repo)
    page = (repo / "docs" / "extending.md").read_text()

    # 1 and 2: the module, the block and its config, at the path the page names.
    module_text = _section(page, "## 1. The module", "## 3. Its registration")
    (path,) = set(re.findall(r"`((?:systems|rmfc)/[\w/]+\.py)`:\n\n```python", module_text))
    (repo / path).write_text("\n".join(_blocks(module_text, "python")))

    # 3: its registration, the page's import and Union line in the file the page names.
    registration = _section(page, "## 3. Its registration", "## 4. The schema page")
    (config_path,) = set(re.findall(r"In `(rmfc/[\w/]+\.py)`", registration))
    (code,) = _blocks(registration, "python")
    imports = [line for line in code.splitlines() if line.startswith("from ")]
    (union_line,) = [line for line in code.splitlines() if " = Union[" in line]
    config = repo / config_path
    lines = config.read_text().splitlines()
    name = union_line.split(" = ")[0]
    (i,) = [k for k, line in enumerate(lines) if line.startswith(f"{name} = ")]
    assert union_line.startswith(lines[i][:-1] + ", "), f"the page's Union line is not today's plus one:\n{lines[i]}"
    lines[i] = union_line
    last_import = max(k for k, line in enumerate(lines) if line.startswith(("from ", "import ")))
    lines[last_import + 1:last_import + 1] = imports
    config.write_text("\n".join(lines) + "\n")

    # 4: the schema page, written again by the page's command, from another directory.
    schema = _section(page, "## 4. The schema page", "## The other choices")
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    (command,) = [line.split("#")[0].split() for line in _blocks(schema, "sh")[0].splitlines() if line.strip()]
    assert command[0] == "python"
    _run([sys.executable, *command[1:]], elsewhere, env)

    # The new kind, chosen from a scenario file (the page's YAML) and with --set.
    (yaml_block,) = _blocks(schema, "yaml")
    (elsewhere / "leaky.yaml").write_text(SHORT.format(name="leaky") + yaml_block)
    (elsewhere / "short.yaml").write_text(SHORT.format(name="short"))
    cli = [sys.executable, "-m", "rmfc.app.cli", "run"]
    _run([*cli, "leaky.yaml", "--out", "from_file"], elsewhere, env)
    label, resolved = _label_and_scenario(elsewhere / "from_file")
    assert label == "rmfc[estimator=Leaky]" and "!Leaky" in resolved and "leak: 0.001" in resolved
    (command,) = re.findall(r"`rmfc run \S+ (--set .*?)`", " ".join(schema.split()))
    sets = shlex.split(command)
    assert sets[::2] == ["--set"] * 2 and sets[3].startswith("controller.estimator.leak="), sets
    _run([*cli, "short.yaml", "--out", "from_set", *sets], elsewhere, env)
    label, resolved = _label_and_scenario(elsewhere / "from_set")
    assert label == "rmfc[estimator=Leaky]" and f"leak: {sets[3].split('=')[1]}" in resolved, resolved

    # The docs' tests and the page's own test pass in the copy as it now is.
    # -P: not the copy's root first on sys.path, where its rmfc/ folder alone would shadow the tree
    _run([sys.executable, "-P", "-m", "pytest", "-q", "-x", "-p", "no:cacheprovider", "tests/repo/test_docs.py",
          "tests/diagrams/test_extending.py", "tests/diagrams/test_block_tables.py"], repo, env)

    changed = {p for p in set(before) | set(_files(repo)) if before.get(p) != _files(repo).get(p)}
    assert changed == {path, config_path, "docs/scenario.md"}, sorted(changed)
