"""The golden metrics hold: a change of form leaves the physics unchanged.

The fast test runs the short pin (every shipped experiment and its baseline cut to 2 s, and exp4
under the robot's own sensing); the slow test runs the whole pin (every experiment at full
length with its baseline, a few sweep, sensing and walking cases), on two processes:

    python -m pytest -m slow tests/test_golden.py

Both compare outcomes exactly, event times within one tick and values to a relative 1e-6
(``tests/golden/golden_metrics.py``, which also rewrites a pin after an intended change).
"""

import json
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent / "golden"))
import golden_metrics  # noqa: E402


def _Check(pinned_path, results):
    pinned = json.loads(pinned_path.read_text())
    assert set(results) == set(pinned), "the cases differ from the pin's"
    differences = {key: golden_metrics.Compare(pinned[key], metrics)
                   for key, metrics in results.items()}
    differences = {k: v for k, v in differences.items() if v}
    assert not differences, "\n".join(f"{k}:\n  " + "\n  ".join(v)
                                      for k, v in differences.items())


def test_short_golden_metrics_hold():
    """Every shipped experiment and its baseline, cut to 2 s, reproduces the short pin."""
    results = {}
    for item in golden_metrics.Cases(short=True):
        key, metrics, _ = golden_metrics.RunCase(item)
        results[key] = metrics
    _Check(golden_metrics.GOLDEN_SHORT, results)


@pytest.mark.slow
def test_golden_metrics_hold():
    """Every shipped experiment at full length, and the pinned sweep and walking cases,
    reproduce the pin.
    """
    _Check(golden_metrics.GOLDEN, golden_metrics.RunAll(workers=2, progress=lambda m: None))


def test_compare_finds_changed_outcomes_and_values():
    """The comparison flags a changed outcome, a value beyond 1e-6, an event time beyond a
    tick and a missing key, and accepts what lies within the tolerances.
    """
    pinned = {"fell": False, "steps": 20, "torso_tilt_max_deg": 2.0, "fall_time_s": 1.0,
              "nested": {"cop_range_m": [0.1, 0.2]}, "realtime_factor": 1.0}
    same = {"fell": False, "steps": 20, "torso_tilt_max_deg": 2.0 * (1 + 5e-7),
            "fall_time_s": 1.0009, "nested": {"cop_range_m": [0.1, 0.2]},
            "realtime_factor": 3.0}
    assert golden_metrics.Compare(pinned, same) == []
    changed = {"fell": True, "steps": 19, "torso_tilt_max_deg": 2.0 * (1 + 2e-6),
               "fall_time_s": 1.002, "nested": {"cop_range_m": [0.1]}}
    lines = golden_metrics.Compare(pinned, changed)
    for key in ("fell", "steps", "torso_tilt_max_deg", "fall_time_s", "nested.cop_range_m"):
        assert any(line.startswith(key) for line in lines), (key, lines)
