"""Configuration fields declared once (``coman_drake._internal.config``): the generic check, and
a generated test that gives every numeric field of the scenario an out-of-range value and
expects the error to name that field and its range.
"""

import dataclasses
import math
import typing

import pytest

from coman_drake._internal.config import Config, Field, FieldRanges, Interval, Validate
from coman_drake.robot.disturbances import Push
from coman_drake.robot.sensor_faults import SensorFault
from coman_drake.scenario import Scenario, ScenarioError


def _OutOfRange(interval: Interval, is_int: bool):
    """A value just outside ``interval`` (above it if it has a finite upper end, else below)."""
    if math.isfinite(interval.hi):
        value = interval.hi if interval.hi_open else interval.hi + max(1.0, abs(interval.hi))
    else:
        value = interval.lo if interval.lo_open else interval.lo - max(1.0, abs(interval.lo))
    return int(value) if is_int else float(value)


def _Scenario():
    """The default scenario with one push and one sensor fault, so their fields are reachable."""
    scenario = Scenario()
    scenario.duration_s = 100.0
    scenario.pushes = [Push(start_s=1.0)]
    scenario.sensing.faults = [SensorFault("ft_l", "noise", [0.1], 1.0, 0.0)]
    return scenario


def _Parent(root, path: str):
    """(the object holding the field at a dotted path with ``[i]`` indices, the field's name)."""
    *parents, leaf = path.split(".")
    node = root
    for part in parents:
        name, _, index = part.partition("[")
        node = getattr(node, name)
        if index:
            node = node[int(index[:-1])]
    return node, leaf


def _Get(root, path: str):
    node, leaf = _Parent(root, path)
    return getattr(node, leaf)


def _Set(root, path: str, value):
    node, leaf = _Parent(root, path)
    setattr(node, leaf, value)


FIELDS = FieldRanges(Scenario)


def test_every_numeric_scenario_field_declares_its_range():
    """The walk reaches the scenario's sections, nested ones and list items included."""
    paths = {path for path, _, _ in FIELDS}
    for expected in ("duration_s", "contact.friction_coefficient", "robot.standing.knee_rad",
                     "robot.actuators.ankle_kp_Nm_per_rad", "pushes[0].force_N",
                     "sensing.faults[0].start_s", "controller.ik.foot_weight",
                     "walking.pattern.step_time_s", "platform.roll.amplitude_deg",
                     "analysis.torso_tilt_fall_deg", "pendulum.release_deg"):
        assert expected in paths, expected
    assert len(FIELDS) > 80


@pytest.mark.parametrize("path, hint, meta", FIELDS, ids=[f[0] for f in FIELDS])
def test_an_out_of_range_value_is_refused_naming_the_field(path, hint, meta):
    """Each numeric field given a value outside its declared range fails validation with a
    message naming the field's path and the accepted range.
    """
    if typing.get_origin(hint) is typing.Union:
        hint = next(a for a in typing.get_args(hint) if a is not type(None))
    is_list = typing.get_origin(hint) in (list, typing.List)
    item = typing.get_args(hint)[0] if is_list else hint
    bad = _OutOfRange(meta["range"], item is int)
    scenario = _Scenario()
    Validate(scenario, "")  # the starting point is valid
    if is_list:  # the first entry out of range, the others as they were
        current = _Get(scenario, path)
        _Set(scenario, path, [bad] + list(current[1:]))
        named = f"{path}[0]"
    else:
        _Set(scenario, path, bad)
        named = path
    with pytest.raises(ScenarioError) as error:
        scenario.validate()
    message = str(error.value)
    assert message.startswith(f"{named} = "), message
    assert f"accepted range {meta['range']}" in message, message


def test_interval_text_parses_open_and_closed_ends():
    """Interval text reads its ends and openness and prints them back."""
    i = Interval.Parse("(0, 1e4]")
    assert (i.lo, i.hi, i.lo_open, i.hi_open) == (0.0, 1e4, True, False)
    assert not i.Contains(0.0) and i.Contains(1e4) and str(i) == "(0, 10000]"
    assert str(Interval.Parse("[0, inf)")) == "[0, inf)"
    with pytest.raises(ValueError, match="expected an interval"):
        Interval.Parse("0..1")


@dataclasses.dataclass
class _Inner(Config):
    gain: float = Field(1.0, "", "[0, 5]")


@dataclasses.dataclass
class _Outer(Config):
    count: int = Field(2, "", "[1, 10]")
    rate_hz: float = Field(5.0, "Hz", "(0, 100]")
    pair: list[float] = Field([0.1, 0.2], "m", "[-1, 1]", size=2)
    mode: str = Field("a", choices=("a", "b"))
    on: bool = Field(True)
    limit_m: typing.Optional[float] = Field(None, "m", "(0, inf)")
    inner: _Inner = Field(factory=_Inner)


@pytest.mark.parametrize("changes, message", [
    ({"count": 2.5}, r"_Outer\.count = 2\.5: must be an integer; accepted range \[1, 10\]"),
    ({"count": 0}, r"_Outer\.count = 0: accepted range \[1, 10\]"),
    ({"rate_hz": 0.0}, r"_Outer\.rate_hz = 0\.0: accepted range \(0, 100\] Hz"),
    ({"rate_hz": math.nan}, r"_Outer\.rate_hz = nan: must be a finite number"),
    ({"rate_hz": True}, r"_Outer\.rate_hz = True: must be a finite number"),
    ({"pair": [0.1]}, r"_Outer\.pair = \[0\.1\]: must be a list \[x, y\] of two numbers"),
    ({"pair": [0.1, 2.0]}, r"_Outer\.pair\[1\] = 2\.0: accepted range \[-1, 1\] m"),
    ({"mode": "c"}, r"_Outer\.mode = 'c': accepted values \['a', 'b'\]"),
    ({"on": 1}, r"_Outer\.on = 1: must be true or false"),
    ({"limit_m": -1.0}, r"_Outer\.limit_m = -1\.0: accepted range \(0, inf\) m"),
    ({"inner": _Inner.__new__(_Inner)}, r"_Outer\.inner\.gain"),
])
def test_the_generic_check_names_the_field_and_the_range(changes, message):
    """One routine checks every kind of field; its message names the path and the range."""
    config = _Outer()
    for name, value in changes.items():
        if isinstance(value, _Inner):
            value.gain = 9.0
        setattr(config, name, value)
    with pytest.raises(ValueError, match=message):
        config.validate()


def test_the_generic_check_converts_and_accepts_none_where_optional():
    """Numbers become floats (ints for counts), numpy pairs lists; None passes an Optional."""
    import numpy as np
    config = _Outer(count=3, rate_hz=5, pair=np.array([0.5, -0.5]), limit_m=None)
    assert isinstance(config.rate_hz, float) and config.pair == [0.5, -0.5]
    assert config.limit_m is None
    with pytest.raises(ValueError, match=r"_Outer\.count = None: a value is required"):
        _Outer(count=None)
