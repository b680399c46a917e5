"""The shipped scenarios and sweep specs compose instead of copying: no two files share a block
of more than six identical lines, and the exp5 overlays are short.
"""

import itertools
from pathlib import Path

import pytest

from coman_drake.runs.experiments import EXPERIMENTS, LoadExperiment
from coman_drake.scenario import DumpScenario

RUNS = Path(__file__).resolve().parents[2] / "coman_drake" / "runs"
FILES = sorted(list((RUNS / "scenarios").glob("*.yaml")) + list((RUNS / "sweeps").glob("*.yaml")))
MAX_SHARED_LINES = 6


def _Lines(path):
    return [line.rstrip() for line in path.read_text().splitlines() if line.strip()]


def LongestSharedBlock(a, b) -> int:
    """The length of the longest run of consecutive lines (blank lines dropped) in both lists."""
    best = 0
    previous = [0] * (len(b) + 1)
    for x in a:
        current = [0] * (len(b) + 1)
        for j, y in enumerate(b):
            if x == y:
                current[j + 1] = previous[j] + 1
                best = max(best, current[j + 1])
        previous = current
    return best


def test_the_check_finds_a_shared_block():
    """The measure counts consecutive identical lines only."""
    assert LongestSharedBlock(list("abcdefg"), list("xbcdey")) == 4
    assert LongestSharedBlock(list("abab"), list("ba")) == 2
    assert LongestSharedBlock([], list("a")) == 0


@pytest.mark.parametrize("a, b", list(itertools.combinations(FILES, 2)),
                         ids=[f"{a.name}-{b.name}" for a, b in itertools.combinations(FILES, 2)])
def test_no_two_shipped_files_share_more_than_six_lines(a, b):
    """Two shipped scenario or sweep files share no block of more than six identical lines."""
    shared = LongestSharedBlock(_Lines(a), _Lines(b))
    assert shared <= MAX_SHARED_LINES, f"{a.name} and {b.name} share {shared} lines: compose them"


def test_the_exp5_variants_are_overlays_of_exp5():
    """exp5-sagittal and exp5-lateral name exp5 as their base, are at most 40 lines each, and
    differ from exp5's effective scenario only in name, description and the platform's motion.
    """
    exp5 = LoadExperiment("exp5")
    for name in ("exp5-sagittal", "exp5-lateral"):
        path = RUNS / "scenarios" / f"{name}.yaml"
        assert len(path.read_text().splitlines()) <= 40
        assert "base: exp5" in path.read_text()
        variant = LoadExperiment(name)
        variant.name, variant.description, variant.platform = (exp5.name, exp5.description,
                                                              exp5.platform)
        assert DumpScenario(variant) == DumpScenario(exp5)


def test_every_experiment_has_a_shipped_scenario():
    """Every experiment of the registry loads from its shipped file."""
    for name in EXPERIMENTS:
        assert (RUNS / "scenarios" / f"{name}.yaml").is_file()
        assert LoadExperiment(name).name == name
