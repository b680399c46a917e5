"""The README's experiment table discloses what each shipped scenario changes from the defaults in
how a run is judged: a relaxed fall criterion or a hand that holds the robot must be said in the
table, not only in the YAML.
"""

from pathlib import Path

import pytest

from coman_drake.runs.experiments import EXPERIMENTS, LoadExperiment
from coman_drake.scenario import AnalysisParams

README = Path(__file__).resolve().parents[1] / "README.md"

#: Fields of ``analysis`` that decide when a run counts as a fall.
FALL_CRITERIA = ("torso_tilt_fall_deg", "com_outside_fall_s", "contact_force_min_N")


def _TableRow(name: str) -> str:
    """The README's experiment-table row of experiment ``name`` (the line starting with it)."""
    rows = [line for line in README.read_text().splitlines()
            if line.startswith(f"| {name} ") or line.startswith(f"| {name},")]
    assert rows, f"README has no table row for {name}"
    return rows[0]


@pytest.mark.parametrize("name", sorted(EXPERIMENTS))
def test_relaxed_fall_criteria_and_holding_hands_are_in_the_table(name):
    """Every fall criterion a scenario sets away from its default, and every grasping hand, is
    named in that experiment's table row (field name and value).
    """
    sc = LoadExperiment(name)
    row = _TableRow(name)
    defaults = AnalysisParams()
    for field in FALL_CRITERIA:
        value = getattr(sc.analysis, field)
        if value != getattr(defaults, field):
            assert f"{field}" in row and f"{value:g}" in row, (name, field)
    if any(p.hand_grasp for p in sc.pushes):
        assert "grasp" in row, name
