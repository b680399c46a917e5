"""Tests of strict scenario loading: YAML text and files, unknown keys, ranges, round trips."""

import dataclasses
import re
from pathlib import Path

import pytest
from pydrake.common.yaml import yaml_load_typed

from coman_drake.robot.disturbances import Push
from coman_drake.robot.model import StandingPose
from coman_drake.robot.platform import AxisMotion, PlatformParams
from coman_drake.robot.series_elastic_actuators import SeaParams
from coman_drake.runs.experiments import SCENARIO_DIR, LoadExperiment
from coman_drake.scenario import (
    AnalysisParams,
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
    ("controller: {sag_compensation: {follow_support: 1}}\n",
     r"controller\.sag_compensation\.follow_support = 1: must be true or false"),
    ("controller: {torso_feedback: {gain_xy: [0.0, -1.0]}}\n",
     r"controller\.torso_feedback\.gain_xy\[1\] = -1\.0: accepted range \[0, 5\]"),
    ("controller: {torso_feedback: {gain_xy: [0.0, 6.0]}}\n",
     r"controller\.torso_feedback\.gain_xy\[1\] = 6\.0: accepted range \[0, 5\]"),
    ("controller: {torso_feedback: {filter_hz: 0}}\n",
     r"controller\.torso_feedback\.filter_hz = 0.*accepted range \(0, 100\] Hz"),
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
    ("pushes: [{force_N: [1.0, 2.0]}]\n", r"pushes\[0\]\.force_N = \[1\.0, 2\.0\]: must be a list of 3 entries"),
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
    ("robot.mass_scale", 0.0, r"robot\.mass_scale = 0.*accepted range \[0\.5, 1\.5\]"),
])
def test_validate_rejects_out_of_range_naming_the_field(path, value, pattern):
    """Scenario.validate raises ScenarioError naming the field and the accepted range."""
    with pytest.raises(ScenarioError, match=pattern):
        mutate(path, value).validate()


@pytest.mark.parametrize("push, pattern", [
    (Push(shape="square"), r"pushes\[0\]\.shape = 'square'.*accepted values"),
    (Push(force_N=[1.0, 2.0]), r"pushes\[0\]\.force_N = \[1\.0, 2\.0\]: must be a list of 3 entries"),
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


@pytest.mark.parametrize("text, pattern", [
    ("controller: {terrain: {fresh_feet_only: true}}\n",
     r"^controller\.terrain\.fresh_feet_only: no longer a key; now the extension 'fresh_feet'"),
    ("controller: {terrain: {edge_hold_max_s: 0.5}}\n",
     r"edge_hold_max_s: no longer a key; now removed: tried and rejected \(docs/decisions/0040"),
    ("controller: {sag_compensation: true}\n",
     r"^controller\.sag_compensation: expected a mapping.*naming 'sag_compensation' in "
     r"controller\.extensions"),
])
def test_a_key_of_an_earlier_version_says_where_it_went(text, pattern):
    """A key that moved with its concept to an extension, or was tried and rejected, is refused
    with its new place (or the decision record), not only as unknown.
    """
    with pytest.raises(ScenarioError, match=pattern):
        LoadScenario(text)


def test_every_moved_key_is_unknown_today_and_points_somewhere_real():
    """Each entry of the moved-keys table is a key the schema no longer accepts, and a decision
    record it names exists.
    """
    from coman_drake.scenario import _MOVED_KEYS
    root = Path(__file__).resolve().parents[1]
    for old, now in _MOVED_KEYS.items():
        *section, key = old.split(".")
        text = "".join(f"{'  ' * i}{s}:\n" for i, s in enumerate(section)) + \
            f"{'  ' * len(section)}{key}: 1\n"
        with pytest.raises(ScenarioError, match="no longer a key"):
            LoadScenario(text)
        for record in re.findall(r"docs/decisions/[\w.-]+\.md", now):
            assert (root / record).is_file(), record


@pytest.mark.parametrize("text, pattern", [
    ("duration_s: abc\n", r"^duration_s = 'abc': must be a number; accepted range"),
    ("walking: {pattern: {num_steps: 2.5}}\n",
     r"^walking\.pattern\.num_steps = 2\.5: must be a whole number; accepted range \[0, 100000\]"),
    ("walking: {pattern: {num_steps: true}}\n", r"^walking\.pattern\.num_steps = True: must be a"),
    ("controller: {admittance: {desired_stiffness: [abc, 3]}}\n",
     r"^controller\.admittance\.desired_stiffness\[0\] = 'abc': must be a number; accepted "
     r"range \(0, inf\) N·m/rad"),
    ("controller: {support_frame: 3}\n", r"^controller\.support_frame = 3: must be a string"),
    ("controller: {extensions: [3]}\n", r"^controller\.extensions\[0\] = 3: must be a string"),
])
def test_wrong_scalar_type_names_the_field_and_its_range(text, pattern):
    """A value of the wrong type (a string for a number, a fraction or a bool for a whole number,
    a number for a name) raises ScenarioError naming its dotted path and the accepted range,
    before the typed loader sees it.
    """
    with pytest.raises(ScenarioError, match=pattern):
        LoadScenario(text)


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


# ---------------------------------------------------------------------------------------------
# Times that must fit the run (Scenario.validate, so also after a changed duration_s).

def test_shipped_scenarios_validate_at_their_full_duration():
    """Every shipped scenario (exp1 … exp5-*) and the default Scenario pass the timing checks."""
    paths = sorted(SCENARIO_DIR.glob("*.yaml"))
    assert len(paths) >= 7
    for path in paths:
        scenario = LoadScenario(path)
        assert scenario.validate() is scenario
    Scenario().validate()


@pytest.mark.parametrize("event_s, duration_s", [(2.5, 3.0), (2.5, 1.0), (0.0, 0.5)])
def test_event_time_within_the_last_second_is_refused(event_s, duration_s):
    """analysis.event_time_s later than duration_s − 1 s raises, naming field, value and range."""
    scenario = Scenario(duration_s=duration_s, analysis=AnalysisParams(event_time_s=event_s))
    with pytest.raises(ScenarioError, match=rf"^analysis\.event_time_s = {event_s}: accepted range "
                       rf"\[0, duration_s − 1 = {duration_s - 1:g}\] s or < 0 for no event"):
        scenario.validate()


@pytest.mark.parametrize("event_s, duration_s", [(2.0, 3.0), (2.5, 3.5), (0.0, 1.0), (-1.0, 0.5),
                                                 (-0.5, 0.2)])
def test_event_time_boundary_and_no_event_are_accepted(event_s, duration_s):
    """An event exactly 1 s before the end is accepted; a negative one (no event) always is."""
    Scenario(duration_s=duration_s, analysis=AnalysisParams(event_time_s=event_s)).validate()


def test_shortened_experiment_is_refused_for_its_event():
    """Exp. II cut to 1 s (as ``--duration 1`` does) is refused: its release is at 2.5 s."""
    scenario = LoadExperiment("exp2")
    scenario.duration_s = 1.0
    with pytest.raises(ScenarioError, match=r"analysis\.event_time_s = 2\.5"):
        scenario.validate()
    scenario.duration_s = 3.5
    scenario.validate()


@pytest.mark.parametrize("start_s", [2.0, 5.0])
def test_push_starting_at_or_after_the_end_is_refused(start_s):
    """A push with start_s ≥ duration_s never acts: refused naming pushes[i].start_s."""
    scenario = Scenario(duration_s=2.0, pushes=[Push(start_s=0.5), Push(start_s=start_s)])
    with pytest.raises(ScenarioError, match=rf"^pushes\[1\]\.start_s = {start_s}: accepted range "
                       r"\[0, duration_s = 2\) s"):
        scenario.validate()


def test_push_starting_before_the_end_is_accepted():
    """A push starting just before the end is accepted, even if it would outlast the run."""
    Scenario(duration_s=2.0, pushes=[Push(start_s=1.999, duration_s=5.0)]).validate()


def test_ramp_rise_longer_than_the_push_is_refused():
    """A ramp push whose rise_s exceeds its duration_s raises naming both fields."""
    push = Push(shape="ramp", duration_s=2.0, rise_s=3.0)
    with pytest.raises(ScenarioError, match=r"^pushes\[0\]\.rise_s = 3\.0: accepted range "
                       r"\[0, pushes\[0\]\.duration_s = 2\] s"):
        Scenario(pushes=[push]).validate()


def test_ramp_rise_plus_fall_longer_than_the_push_is_refused():
    """A ramp whose rise_s + fall_s exceeds duration_s never reaches force_N: fall_s refused."""
    push = Push(shape="ramp", duration_s=2.0, rise_s=1.5, fall_s=1.0)
    with pytest.raises(ScenarioError, match=r"^pushes\[0\]\.fall_s = 1\.0: accepted range "
                       r"\[0, pushes\[0\]\.duration_s − pushes\[0\]\.rise_s = 0\.5\] s"):
        Scenario(pushes=[push]).validate()


@pytest.mark.parametrize("duration_s, rise_s, fall_s", [(2.0, 2.0, 0.0), (4.0, 2.0, 2.0),
                                                        (0.3, 0.1, 0.2), (1.0, 0.0, 1.0)])
def test_ramp_filling_the_push_exactly_is_accepted(duration_s, rise_s, fall_s):
    """rise_s (+ fall_s) equal to duration_s is accepted, with floating-point slack."""
    Scenario(pushes=[Push(shape="ramp", duration_s=duration_s, rise_s=rise_s,
                          fall_s=fall_s)]).validate()


@pytest.mark.parametrize("shape", ["constant", "half_sine"])
def test_rise_and_fall_are_not_checked_for_shapes_that_ignore_them(shape):
    """rise_s and fall_s only shape ramp pushes; for the other shapes they are not refused."""
    Scenario(pushes=[Push(shape=shape, duration_s=2.0, rise_s=3.0, fall_s=3.0)]).validate()
