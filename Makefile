# The two commands: `make paper` runs the paper's scenario, `make test` runs the tests.
# Each creates .venv and installs what it needs on a fresh machine.
# The newest python >= 3.12 on PATH (drake 1.58 wheels, faster than 3.11's 1.51), else
# python3. A name that is there but does not run (a pyenv shim of another version) is skipped.
PYTHON ?= $(shell for p in python3.14 python3.13 python3.12; do \
	$$p -c 'import sys; sys.exit(sys.version_info < (3, 12))' 2>/dev/null && { echo $$p; exit; }; done; echo python3)
VENV := .venv
STAMP := $(VENV)/.installed

.PHONY: paper test versions

# PYTHONWARNINGS: setuptools warns of the package's own folder at every editable install,
# which is how this checkout is laid out: not news to anyone running make.
$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(VENV)/bin/pip install -q --upgrade pip
	PYTHONWARNINGS="ignore:Editable installation" $(VENV)/bin/pip install -q -e ".[test,dask]"
	touch $(STAMP)

# One line: the Python and the drake that the venv holds, so a run says what it ran on.
versions: $(STAMP)
	@$(VENV)/bin/python -c "import importlib.metadata as m, platform; print(f'rmfc: Python {platform.python_version()}, drake {m.version(\"drake\")}')"

paper: versions
	rm -rf out/paper  # a fresh run: `rmfc paper` alone resumes what is done
	$(VENV)/bin/rmfc paper --out out/paper

# Two passes: the tests over a worker per core (pytest-xdist, a file to a worker), then the
# `serial` ones alone, one at a time: they time the two LCM processes against the wall
# clock, pin them to the cores and take multicast ports of their own.
test: versions
	bash .ci/ensure-chromium  # the browser test's chromium: apt-installs it, or says why not
	$(VENV)/bin/pytest -q -n auto --dist loadfile -m "not serial"
	$(VENV)/bin/pytest -q -m serial
