"""Scenarios and sweep specs compose: a scenario names a base and overrides fields; a sweep spec
extends another; the effective result is what runs (and is written beside results).
"""

import pytest

from coman_drake.runs.experiments import LoadExperiment
from coman_drake.runs.sweep import SWEEP_DIR, ExpandSweep, ParseSweepSpec, SweepError
from coman_drake.scenario import DeepMerge, DumpScenario, LoadScenario, ScenarioError


def test_deep_merge_merges_mappings_and_replaces_the_rest():
    """Mappings merge key by key; numbers, strings, lists and null replace."""
    base = {"a": {"b": 1, "c": [1, 2]}, "d": "x", "e": 5}
    overlay = {"a": {"c": [3]}, "d": None, "f": 2}
    assert DeepMerge(base, overlay) == {"a": {"b": 1, "c": [3]}, "d": None, "e": 5, "f": 2}
    assert base == {"a": {"b": 1, "c": [1, 2]}, "d": "x", "e": 5}  # not changed


def test_an_overlay_of_a_shipped_scenario_changes_only_what_it_gives():
    """``base: exp4`` plus two fields is exp4 with those two fields."""
    overlay = LoadScenario("base: exp4\nduration_s: 5.0\nplatform: {pitch: {amplitude_deg: 4.0}}\n")
    exp4 = LoadExperiment("exp4")
    assert overlay.duration_s == 5.0 and overlay.platform.pitch.amplitude_deg == 4.0
    assert overlay.platform.pitch.frequency_hz == exp4.platform.pitch.frequency_hz
    overlay.duration_s, overlay.platform.pitch.amplitude_deg = 30.0, 8.0
    assert DumpScenario(overlay) == DumpScenario(exp4)


def test_a_base_file_is_found_beside_the_overlay_and_bases_chain(tmp_path):
    """A base given as a file is relative to the scenario naming it; bases may have bases."""
    (tmp_path / "a.yaml").write_text("base: exp2\nduration_s: 6.0\n")
    (tmp_path / "b.yaml").write_text("base: a.yaml\nname: b\n")
    scenario = LoadScenario(tmp_path / "b.yaml")
    assert (scenario.name, scenario.duration_s) == ("b", 6.0)
    assert scenario.pushes == LoadExperiment("exp2").pushes


def test_bad_bases_are_refused_naming_them(tmp_path):
    """An unknown base, a cycle of bases and an unknown key in an overlay fail before running."""
    with pytest.raises(ScenarioError, match=r"base = 'exp9': no such scenario \(shipped: \["):
        LoadScenario("base: exp9\n")
    (tmp_path / "x.yaml").write_text("base: y.yaml\n")
    (tmp_path / "y.yaml").write_text("base: x.yaml\n")
    with pytest.raises(ScenarioError, match="a cycle of bases"):
        LoadScenario(tmp_path / "x.yaml")
    with pytest.raises(ScenarioError, match=r"platform\.tilt: unknown key"):
        LoadScenario("base: exp4\nplatform: {tilt: 3}\n")
    with pytest.raises(ScenarioError, match=r"base = 3: a shipped scenario's name or a YAML file"):
        LoadScenario("base: 3\n")


def test_a_held_out_family_extends_its_training_family():
    """A held-out family spec is its training family with another seed and name: the same axes
    and base, the runs drawn from seeds 1000-1007, each effective scenario written in full.
    """
    train = ParseSweepSpec(SWEEP_DIR / "walking_train_ramp.yaml")
    heldout = ParseSweepSpec(SWEEP_DIR / "walking_heldout_ramp.yaml")
    assert heldout.name == "walking_heldout_ramp" and heldout.seed == 1000
    assert [a.field for a in heldout.axes] == [a.field for a in train.axes]
    assert heldout.base == train.base and "extends" not in heldout.text
    runs = ExpandSweep(heldout)
    assert sorted({r.seed for r in runs}) == list(range(1000, 1008))
    assert all(r.scenario.walking.enabled and r.scenario.platform.pitch.type == "ramp"
               for r in runs)


def test_a_spec_that_extends_a_missing_spec_is_refused(tmp_path):
    """``extends`` naming no file is a SweepError naming it."""
    spec = tmp_path / "s.yaml"
    spec.write_text("extends: nothere.yaml\nseed: 3\n")
    with pytest.raises(SweepError, match="extends = 'nothere.yaml': no such sweep spec"):
        ParseSweepSpec(spec)
