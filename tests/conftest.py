"""Shared fixtures: short simulations are cached per session so several tests can read them."""

import pytest


@pytest.fixture(scope="session")
def sysid_result():
    """One identification run with the package defaults (both axes)."""
    from coman_drake.runs.sysid import RunIdentification
    return RunIdentification(progress=None)
