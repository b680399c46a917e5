"""Shared fixtures: short simulations are cached per session so several tests can read them.

The suite runs on two pytest-xdist workers, each taking whole files in turn (``-n 2 --dist
loadfile`` in ``pyproject.toml``: a file's module fixtures are built once). The longest files
are collected first, so that the last file either worker starts is a short one.
"""

import pytest

#: The longest test files, longest first (two-worker run, 2 cores: 140, 113, 77, 50, 48, 41, 18,
#: 18 and 17 s of the suite's 642 s of test time).
LONGEST_FIRST = ("tests/test_notebooks.py", "tests/runs/test_experiments.py",
                 "tests/runs/test_faults.py", "tests/runs/test_sweep.py",
                 "tests/runs/test_walking.py", "tests/test_golden.py",
                 "tests/runs/test_walking_family.py", "tests/analysis/test_analysis.py",
                 "tests/bench/test_comtest_bench.py")


def pytest_collection_modifyitems(config, items):
    """Moves the :data:`LONGEST_FIRST` files to the front (the others keep their order)."""
    def rank(item):
        path = item.nodeid.split("::", 1)[0]
        return LONGEST_FIRST.index(path) if path in LONGEST_FIRST else len(LONGEST_FIRST)
    items.sort(key=rank)


@pytest.fixture(scope="session")
def sysid_result():
    """One identification run with the package defaults (both axes)."""
    from coman_drake.runs.sysid import RunIdentification
    return RunIdentification(progress=None)
