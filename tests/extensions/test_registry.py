"""Tests of the extension registry (coman_drake.extensions): ``ExpandExtensions``, the presets,
and the scenario's checks of ``controller.extensions``.
"""

import pytest

from coman_drake.extensions import EXTENSIONS, PRESETS, ExpandExtensions, Extension
from coman_drake.scenario import LoadScenario, Scenario, ScenarioError

#: The registry's order: the order the paper's stabiliser applies the extensions in.
REGISTRY_ORDER = ("imu_latency_compensation", "stopping_step", "fresh_feet", "roll_probe",
                  "edge_pitch", "tracking_filter", "stance_anchor", "com_filter",
                  "support_authority", "torso_feedback", "swing_levelling", "sag_compensation")
#: The extensions that act on the walking pattern.
WALKING_ONLY = ("stance_anchor", "support_authority", "stopping_step", "swing_levelling")


def test_the_registry_lists_every_extension_once_by_its_name_in_order():
    """EXTENSIONS maps each name to its Extension class, in the order the stabiliser applies them;
    the walking-only ones are those that act on the pattern.
    """
    assert tuple(EXTENSIONS) == REGISTRY_ORDER
    for name, cls in EXTENSIONS.items():
        assert issubclass(cls, Extension) and cls.NAME == name
    assert {name for name, cls in EXTENSIONS.items() if cls.WALKING_ONLY} == set(WALKING_ONLY)
    assert {name: cls.REQUIRES for name, cls in EXTENSIONS.items() if cls.REQUIRES} == {
        "edge_pitch": ("roll_probe",)}


def test_the_presets_expand_in_the_registry_order():
    """``standing`` is the sag and IMU latency compensations, ``walking`` every extension; a
    preset or a list expands to each name once, in the registry's order, whatever the order given.
    """
    assert ExpandExtensions(["standing"]) == ("imu_latency_compensation", "sag_compensation")
    assert ExpandExtensions("standing") == ExpandExtensions(["standing"])  # a string is one name
    assert ExpandExtensions(["walking"]) == REGISTRY_ORDER
    assert set(PRESETS) == {"standing", "walking"}
    assert ExpandExtensions(["sag_compensation", "com_filter", "fresh_feet"]) == (
        "fresh_feet", "com_filter", "sag_compensation")
    assert ExpandExtensions(["torso_feedback", "standing", "torso_feedback",
                             "sag_compensation"]) == (
        "imu_latency_compensation", "torso_feedback", "sag_compensation")
    assert ExpandExtensions(["standing", "walking"]) == REGISTRY_ORDER
    assert ExpandExtensions([]) == ()


def test_unknown_names_are_refused_naming_the_field_and_the_accepted_names():
    """A name that is neither an extension nor a preset is refused, naming its entry of the field,
    every extension and every preset.
    """
    with pytest.raises(ValueError, match=r"controller\.extensions\[1\] = 'settle_step': accepted "
                                         r"an extension \[.*'stopping_step'.*\] or a preset "
                                         r"\['standing', 'walking'\]"):
        ExpandExtensions(["standing", "settle_step"])
    with pytest.raises(ValueError, match=r"sweep\.extensions\[0\] = 'Walking'"):
        ExpandExtensions(["Walking"], prefix="sweep.extensions")
    with pytest.raises(ScenarioError, match=r"controller\.extensions\[2\] = 'swing_leveling'"):
        LoadScenario("controller: {extensions: [standing, com_filter, swing_leveling]}")
    with pytest.raises(ScenarioError, match=r"controller\.extensions\[0\] = 'paper'"):
        LoadScenario("controller: {extensions: paper}")


def test_edge_pitch_needs_roll_probe():
    """The edge pitch acts only through the roll probe: alone it is refused, naming what it needs."""
    with pytest.raises(ValueError, match=r"controller\.extensions: 'edge_pitch' needs "
                                         r"\['roll_probe'\] beside it"):
        ExpandExtensions(["edge_pitch"])
    with pytest.raises(ScenarioError, match=r"'edge_pitch' needs \['roll_probe'\]"):
        LoadScenario("controller: {extensions: [standing, edge_pitch]}")
    assert ExpandExtensions(["edge_pitch", "roll_probe"]) == ("roll_probe", "edge_pitch")


@pytest.mark.parametrize("name", WALKING_ONLY)
def test_walking_only_extensions_are_refused_without_walking(name):
    """An extension that acts on the walking pattern is refused without ``walking.enabled``,
    naming it and the field; with walking on it is accepted.
    """
    with pytest.raises(ScenarioError, match=rf"controller\.extensions: '{name}' acts on the "
                                            r"walking pattern: it needs walking\.enabled: true"):
        LoadScenario(f"controller: {{extensions: [standing, {name}]}}")
    scenario = LoadScenario(f"walking: {{enabled: true}}\ncontroller: {{extensions: [{name}]}}")
    assert scenario.controller.ActiveExtensions() == (name,)


def test_the_walking_preset_needs_walking_and_the_default_is_the_standing_preset():
    """The default scenario has the ``standing`` preset; ``walking`` (as a YAML string or list)
    is refused without walking and accepted with it; ``[]`` is the paper's controller alone.
    """
    assert Scenario().controller.extensions == ["standing"]
    assert Scenario().validate().controller.ActiveExtensions() == ExpandExtensions(["standing"])
    with pytest.raises(ScenarioError, match=r"acts on the walking pattern"):
        LoadScenario("controller: {extensions: walking}")
    walking = LoadScenario("walking: {enabled: true}\ncontroller: {extensions: walking}")
    assert walking.controller.extensions == ["walking"]
    assert walking.controller.ActiveExtensions() == REGISTRY_ORDER
    assert LoadScenario("controller: {extensions: []}").controller.ActiveExtensions() == ()
