# The two commands: `make paper` runs the paper's scenario, `make test` runs the tests.
# Each creates .venv and installs what it needs on a fresh machine.
PYTHON ?= python3
VENV := .venv
STAMP := $(VENV)/.installed

.PHONY: paper test

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(VENV)/bin/pip install -q --upgrade pip
	$(VENV)/bin/pip install -q -e ".[test,dask]"
	touch $(STAMP)

paper: $(STAMP)
	rm -rf out/paper  # a fresh run: `rmfc paper` alone resumes what is done
	$(VENV)/bin/rmfc paper --out out/paper

test: $(STAMP)
	bash .ci/ensure-chromium  # the browser test's chromium: apt-installs it, or says why not
	$(VENV)/bin/pytest -q
