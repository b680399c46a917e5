"""Shared fixtures: short simulations are cached per session so several tests can read them."""

import os

import pytest

#: Tests that run closed-loop or long simulations read this to shorten them (never below what the
#: acceptance needs).
IN_CI = os.environ.get("CI", "") == "true"


@pytest.fixture(scope="session")
def sysid_result():
    """One identification run with the package defaults (both axes)."""
    from coman_drake.runs.sysid import RunIdentification
    return RunIdentification(progress=None)
