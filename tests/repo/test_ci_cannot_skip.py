"""Under CI=true a missing dependency that `make test` installs fails the test: CI cannot
pass by skipping it."""

import pytest

from helpers import missing_dependency, require_module


def test_a_missing_dependency_skips_on_a_developers_machine(monkeypatch):
    monkeypatch.delenv("CI", raising=False)
    with pytest.raises(pytest.skip.Exception, match="chromium not available"):
        missing_dependency("chromium not available: not on PATH")


def test_a_missing_dependency_fails_under_ci(monkeypatch):
    monkeypatch.setenv("CI", "true")
    with pytest.raises(pytest.fail.Exception, match="chromium not available.*CI=true"):
        missing_dependency("chromium not available: not on PATH")
    with pytest.raises(pytest.fail.Exception, match="no_such_module_rmfc is not installed"):
        require_module("no_such_module_rmfc")
