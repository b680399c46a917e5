"""Tests of strict scenario loading: YAML text and files, unknown keys, ranges, round trips."""

import dataclasses

import pytest
from pydrake.common.yaml import yaml_load_typed

from coman_drake.robot.disturbances import Push
from coman_drake.robot.model import StandingPose
from coman_drake.robot.platform import AxisMotion, PlatformParams
from coman_drake.robot.series_elastic_actuators import SeaParams
from coman_drake.scenario import (
    ContactParams,
    DumpScenario,
    LoadScenario,
    RobotParams,
    Scenario,
    ScenarioError,
)

SCENARIO_TEXT = """\
name: tilt_test
duration_s: 2.5
control_period_s: 0.001
platform:
  roll: {type: sinusoid, amplitude_deg: 3.0, frequency_hz: 0.5}
  pitch: {type: piecewise_linear, times_s: [0.0, 1.0], angles_deg: [0.0, 4.0]}
robot:
  standing: {knee_rad: 0.5}
  actuators: {spring_stiffness_Nm_per_rad: 400.0}
pushes:
  - {start_s: 1.0, duration_s: 0.2, force_N: [30.0, 0.0, 0.0], shape: half_sine}
"""


def check_loaded(scenario):
    """The fields of SCENARIO_TEXT arrived, the rest kept their defaults."""
    assert isinstance(scenario, Scenario)
    assert scenario.name == "tilt_test"
    assert scenario.duration_s == 2.5
    assert scenario.platform.roll == AxisMotion(type="sinusoid", amplitude_deg=3.0,
                                                frequency_hz=0.5)
    assert scenario.platform.pitch.times_s == [0.0, 1.0]
    assert scenario.platform.pitch.angles_deg == [0.0, 4.0]
    assert scenario.robot.standing == StandingPose(knee_rad=0.5)
    assert scenario.robot.actuators == SeaParams(spring_stiffness_Nm_per_rad=400.0)
    assert scenario.pushes == [Push(start_s=1.0, duration_s=0.2, force_N=[30.0, 0.0, 0.0],
                                    shape="half_sine")]
    assert scenario.contact == ContactParams()


def a_custom_scenario():
    """A scenario with every nested type away from its defaults."""
    return Scenario(
        name="round_trip", description="all fields touched", duration_s=3.0,
        control_period_s=0.002,
        contact=ContactParams(model="hydroelastic", friction_coefficient=0.8),
        platform=PlatformParams(
            roll=AxisMotion(type="ramp", offset_deg=1.0, target_deg=-4.0, start_s=0.5,
                            ramp_s=1.5),
            pitch=AxisMotion(type="piecewise_linear", times_s=[0.0, 1.0, 2.5],
                             angles_deg=[0.0, 5.0, -2.0]),
            kp_Nm_per_rad=1.0e5),
        robot=RobotParams(standing=StandingPose(knee_rad=0.6, hip_roll_rad=0.05),
                          actuators=SeaParams(compliant_kp_Nm_per_rad=120.0)),
        pushes=[Push(start_s=1.0, duration_s=0.5, force_N=[20.0, -5.0, 0.0], shape="ramp",
                     rise_s=0.1),
                Push(start_s=2.0, duration_s=0.1, force_N=[0.0, 40.0, 0.0], at_com=False,
                     point_in_waist_m=[0.0, 0.0, 0.1])])


# ---------------------------------------------------------------------------------------------
# Loading.

def test_load_from_yaml_text():
    """LoadScenario parses YAML text into a validated Scenario, defaults filling the rest."""
    check_loaded(LoadScenario(SCENARIO_TEXT))


def test_load_from_file(tmp_path):
    """LoadScenario reads a YAML file given as a Path or as a str."""
    path = tmp_path / "scenario.yaml"
    path.write_text(SCENARIO_TEXT)
    check_loaded(LoadScenario(path))
    check_loaded(LoadScenario(str(path)))


def test_load_minimal_text_gives_defaults():
    """A scenario that sets one field equals the default Scenario with that field changed."""
    assert LoadScenario("duration_s: 4.0\n") == dataclasses.replace(Scenario(), duration_s=4.0)


def test_missing_file_raises_scenario_error(tmp_path):
    """A path that does not exist raises ScenarioError naming the file."""
    missing = tmp_path / "nope.yaml"
    with pytest.raises(ScenarioError, match="nope.yaml.*does not exist"):
        LoadScenario(missing)
    with pytest.raises(ScenarioError, match="does not exist"):
        LoadScenario(str(missing))


def test_directory_instead_of_file_raises_scenario_error(tmp_path):
    """A path that is a directory raises ScenarioError, not an OSError traceback."""
    with pytest.raises(ScenarioError):
        LoadScenario(tmp_path)


def test_scenario_error_is_a_value_error():
    """ScenarioError is a ValueError, so callers catching configuration errors catch it."""
    assert issubclass(ScenarioError, ValueError)


# ---------------------------------------------------------------------------------------------
# Unknown keys and malformed YAML.

@pytest.mark.parametrize("text, path", [
    ("foo: 1\n", "foo"),
    ("platform: {roll: {amplitud_deg: 3}}\n", r"platform\.roll\.amplitud_deg"),
    ("robot: {actuators: {spring_stiffnes: 400}}\n", r"robot\.actuators\.spring_stiffnes"),
    ("contact: {modle: point}\n", r"contact\.modle"),
    ("pushes: [{force_N: [1, 2, 3]}, {forc_N: [1, 2, 3]}]\n", r"pushes\[1\]\.forc_N"),
])
def test_unknown_key_names_its_dotted_path(text, path):
    """An unknown key at any depth raises ScenarioError whose message names its dotted path."""
    with pytest.raises(ScenarioError, match=rf"^{path}: unknown key"):
        LoadScenario(text)


def test_unknown_key_message_lists_the_accepted_keys():
    """The unknown-key message lists the accepted keys at that level."""
    with pytest.raises(ScenarioError) as info:
        LoadScenario("platform: {roll: {amplitud_deg: 3}}\n")
    for name in ("amplitude_deg", "frequency_hz", "times_s", "type"):
        assert name in str(info.value)


@pytest.mark.parametrize("text", ["platform: {roll: [1, 2\n", "duration_s: 1\n  bad: : x\n",
                                  "a: 'unterminated\n"])
def test_malformed_yaml_raises_scenario_error(text):
    """Malformed YAML raises ScenarioError saying so."""
    with pytest.raises(ScenarioError, match="malformed YAML"):
        LoadScenario(text)


@pytest.mark.parametrize("text, path", [("- 1\n- 2\n", "scenario"),
                                        ("platform: 3\n", "platform"),
                                        ("pushes: {start_s: 1}\n", "pushes")])
def test_wrong_structure_raises_scenario_error(text, path):
    """A list where a mapping belongs (or the reverse) raises ScenarioError naming the place."""
    with pytest.raises(ScenarioError, match=rf"^{path}"):
        LoadScenario(text)


# ---------------------------------------------------------------------------------------------
# Out-of-range values.

BAD_VALUES = [
    ("robot: {actuators: {spring_stiffness_Nm_per_rad: -1}}\n",
     r"robot\.actuators\.spring_stiffness_Nm_per_rad = -1.*accepted range \(0, inf\)"),
    ("control_period_s: 0\n", r"control_period_s = 0.*accepted range \(0, 0\.01\]"),
    ("control_period_s: -0.001\n", r"control_period_s = -0\.001.*accepted range"),
    ("platform: {roll: {type: square}}\n",
     r"platform\.roll\.type = 'square'.*accepted values .*'constant'.*'piecewise_linear'"),
    ("contact: {model: mesh}\n",
     r"contact\.model = 'mesh'.*accepted values .*'point'.*'hydroelastic'"),
    ("pushes: [{shape: square}]\n",
     r"pushes\[0\]\.shape = 'square'.*accepted values .*'constant'.*'half_sine'"),
    ("pushes: [{force_N: [1.0, 2.0]}]\n", r"pushes\[0\]\.force_N = \[1\.0, 2\.0\].*need 3"),
    ("platform: {pitch: {type: sinusoid, amplitude_deg: 45}}\n",
     r"platform\.pitch\.amplitude_deg = 45.*accepted range"),
]


@pytest.mark.parametrize("text, pattern", BAD_VALUES)
def test_load_rejects_out_of_range_naming_the_field(text, pattern):
    """An out-of-range value in YAML raises ScenarioError naming the field and accepted range."""
    with pytest.raises(ScenarioError, match=pattern):
        LoadScenario(text)


def mutate(path, value):
    """A default Scenario with the dotted ``path`` set to ``value`` (as yaml_load_typed would)."""
    scenario = Scenario()
    *parents, leaf = path.split(".")
    target = scenario
    for name in parents:
        target = getattr(target, name)
    setattr(target, leaf, value)
    return scenario


@pytest.mark.parametrize("path, value, pattern", [
    ("robot.actuators.spring_stiffness_Nm_per_rad", -1.0,
     r"robot\.actuators\.spring_stiffness_Nm_per_rad = -1.*accepted range \(0, inf\)"),
    ("control_period_s", 0.0, r"control_period_s = 0.*accepted range \(0, 0\.01\]"),
    ("duration_s", float("nan"), r"duration_s = nan"),
    ("platform.roll.type", "square", r"platform\.roll\.type = 'square'.*accepted values"),
    ("contact.model", "mesh", r"contact\.model = 'mesh'.*accepted values"),
    ("contact.friction_coefficient", 0.0, r"contact\.friction_coefficient = 0.*accepted range"),
    ("robot.standing.knee_rad", 2.0, r"knee_rad = 2.*accepted range \[0, 1\.2\]"),
])
def test_validate_rejects_out_of_range_naming_the_field(path, value, pattern):
    """Scenario.validate raises ScenarioError naming the field and the accepted range."""
    with pytest.raises(ScenarioError, match=pattern):
        mutate(path, value).validate()


@pytest.mark.parametrize("push, pattern", [
    (Push(shape="square"), r"pushes\[0\]\.shape = 'square'.*accepted values"),
    (Push(force_N=[1.0, 2.0]), r"pushes\[0\]\.force_N = \[1\.0, 2\.0\].*need 3"),
    (Push(duration_s=0.0), r"pushes\[0\]\.duration_s = 0.*accepted range"),
])
def test_validate_rejects_bad_pushes(push, pattern):
    """A bad push shape, force length or duration raises ScenarioError naming the field."""
    with pytest.raises(ScenarioError, match=pattern):
        Scenario(pushes=[push]).validate()


def test_default_scenario_is_valid():
    """The default Scenario validates and validate() returns it."""
    scenario = Scenario()
    assert scenario.validate() is scenario


def test_wrong_scalar_type_names_the_field():
    """A string where a number belongs raises ScenarioError naming the field."""
    with pytest.raises(ScenarioError, match=r"duration_s"):
        LoadScenario("duration_s: abc\n")


# ---------------------------------------------------------------------------------------------
# Round trips.

def test_dump_round_trips_through_yaml_load_typed():
    """DumpScenario writes YAML that yaml_load_typed reads back to an equal Scenario."""
    scenario = a_custom_scenario().validate()
    text = DumpScenario(scenario)
    assert "round_trip" in text and "piecewise_linear" in text
    assert yaml_load_typed(schema=Scenario, data=text) == scenario
    assert yaml_load_typed(schema=Scenario, data=DumpScenario(Scenario())) == Scenario()


def test_dump_round_trips_through_load_scenario(tmp_path):
    """LoadScenario(DumpScenario(s)) == s, from text and from a written file."""
    scenario = a_custom_scenario().validate()
    text = DumpScenario(scenario)
    assert LoadScenario(text) == scenario
    path = tmp_path / "effective.yaml"
    path.write_text(text)
    assert LoadScenario(path) == scenario
