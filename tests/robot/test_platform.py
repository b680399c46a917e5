"""Tests of the tilting-platform motion profiles and their source system."""

import numpy as np
import pytest
from pydrake.autodiffutils import AutoDiffXd, ExtractValue

from coman_drake.robot.platform import (
    PROFILE_TYPES,
    AxisMotion,
    PlatformMotionSource,
    PlatformMotionSource_,
    PlatformParams,
)

D2R = np.pi / 180.0


def fd_rate(motion, t, h=1e-6):
    """Central finite difference of the profile's angle at ``t``."""
    return (motion.evaluate(t + h)[0] - motion.evaluate(t - h)[0]) / (2 * h)


def check_rates(motion, times):
    """The profile's rate equals the finite difference of its angle at every given time."""
    for t in times:
        assert motion.evaluate(t)[1] == pytest.approx(fd_rate(motion, t), rel=1e-6, abs=1e-8), t


# ---------------------------------------------------------------------------------------------
# AxisMotion.evaluate, per profile type.

def test_constant_profile():
    """A constant profile holds offset_deg (in rad) with zero rate at all times."""
    motion = AxisMotion(type="constant", offset_deg=5.0, amplitude_deg=3.0, frequency_hz=1.0)
    motion.validate()
    for t in (0.0, 0.3, 7.0):
        angle, rate = motion.evaluate(t)
        assert angle == pytest.approx(5.0 * D2R, rel=1e-15)
        assert rate == 0.0


def test_sinusoid_profile_with_phase_and_offset():
    """A sinusoid is offset_deg before start_s, then offset + A sin(2π f (t − start) + phase)."""
    motion = AxisMotion(type="sinusoid", offset_deg=2.0, amplitude_deg=4.0, frequency_hz=0.5,
                        phase_deg=30.0, start_s=1.0)
    motion.validate()
    assert motion.evaluate(0.5) == (pytest.approx(2.0 * D2R), 0.0)
    # t = 1.5: argument 2π·0.5·0.5 + π/6 = π/2 + π/6.
    angle, rate = motion.evaluate(1.5)
    assert angle == pytest.approx((2.0 + 4.0 * np.cos(np.pi / 6)) * D2R, rel=1e-12)
    assert rate == pytest.approx(4.0 * np.pi * -np.sin(np.pi / 6) * D2R, rel=1e-12)
    # t = 2.0: argument π + π/6.
    angle, rate = motion.evaluate(2.0)
    assert angle == pytest.approx((2.0 - 4.0 * 0.5) * D2R, abs=1e-14)
    assert rate == pytest.approx(4.0 * np.pi * -np.cos(np.pi / 6) * D2R, rel=1e-12)
    # At start_s the phase applies at once (no fade-in).
    assert motion.evaluate(1.0)[0] == pytest.approx((2.0 + 4.0 * 0.5) * D2R, rel=1e-12)
    check_rates(motion, [1.1, 1.37, 2.2, 3.9])


def test_sinusoid_profile_fades_in():
    """With ramp_s > 0 the sinusoid's amplitude grows linearly from 0 over ramp_s, then is full."""
    motion = AxisMotion(type="sinusoid", offset_deg=-1.0, amplitude_deg=6.0, frequency_hz=1.0,
                        phase_deg=90.0, start_s=0.5, ramp_s=2.0)
    motion.validate()
    # t = start + 0.5: fade 0.25, argument π + π/2 → sin = -1, cos = 0.
    angle, rate = motion.evaluate(1.0)
    assert angle == pytest.approx((-1.0 - 6.0 * 0.25) * D2R, rel=1e-12)
    assert rate == pytest.approx(6.0 * (0.5 * -1.0) * D2R, rel=1e-9)
    # After the fade: full amplitude, t = start + 3 → argument 2π·3 + π/2 → sin = 1.
    angle, _ = motion.evaluate(3.5)
    assert angle == pytest.approx((-1.0 + 6.0) * D2R, rel=1e-12)
    assert motion.evaluate(0.5)[0] == pytest.approx(-1.0 * D2R, rel=1e-12)
    assert motion.evaluate(0.5 + 1e-9)[0] == pytest.approx(-1.0 * D2R, abs=1e-8)
    check_rates(motion, [0.6, 1.0, 1.77, 2.4, 2.6, 4.1])


def test_ramp_profile():
    """A ramp holds offset_deg until start_s, goes linearly to target_deg over ramp_s, then holds."""
    motion = AxisMotion(type="ramp", offset_deg=1.0, target_deg=5.0, start_s=1.0, ramp_s=2.0)
    motion.validate()
    assert motion.evaluate(0.5) == (pytest.approx(1.0 * D2R), 0.0)
    angle, rate = motion.evaluate(2.0)
    assert angle == pytest.approx(3.0 * D2R, rel=1e-12)
    assert rate == pytest.approx(2.0 * D2R, rel=1e-12)
    assert motion.evaluate(2.5)[0] == pytest.approx(4.0 * D2R, rel=1e-12)
    assert motion.evaluate(4.0) == (pytest.approx(5.0 * D2R), 0.0)
    check_rates(motion, [0.3, 1.2, 2.0, 2.9, 3.5])


def test_ramp_profile_without_duration_is_a_step():
    """A ramp with ramp_s = 0 steps from offset_deg to target_deg at start_s."""
    motion = AxisMotion(type="ramp", offset_deg=-2.0, target_deg=3.0, start_s=1.0, ramp_s=0.0)
    assert motion.evaluate(1.0) == (pytest.approx(-2.0 * D2R), 0.0)
    assert motion.evaluate(1.0 + 1e-9) == (pytest.approx(3.0 * D2R), 0.0)


def test_peak_rates_of_each_axis_over_the_run():
    """peak_rates_deg_s: [about x, about y] in deg/s, the largest |rate| of each profile over
    [0, duration_s]: 2π·A·f for a sinusoid, |target − offset|/ramp_s for a ramp, 0 held.
    """
    sinusoid = AxisMotion(type="sinusoid", amplitude_deg=10.0, frequency_hz=0.2, start_s=0.0)
    ramp = AxisMotion(type="ramp", offset_deg=1.0, target_deg=-5.0, start_s=1.0, ramp_s=3.0)
    x, y = PlatformParams(roll=sinusoid, pitch=ramp).peak_rates_deg_s(10.0)
    assert x == pytest.approx(2.0 * np.pi * 10.0 * 0.2, rel=1e-6)  # at t = 0 and 5 s, sampled
    assert y == pytest.approx(2.0, rel=1e-12)
    assert PlatformParams().peak_rates_deg_s(10.0) == [0.0, 0.0]
    # The ramp has not started by 0.5 s, the sinusoid's rate is still at its peak near t = 0.
    assert PlatformParams(roll=sinusoid, pitch=ramp).peak_rates_deg_s(0.5)[1] == 0.0
    # A fade-in adds its own derivative: the peak is above 2π·A·f (here at the fade's end).
    faded = AxisMotion(type="sinusoid", amplitude_deg=10.0, frequency_hz=0.2, ramp_s=2.0)
    assert PlatformParams(pitch=faded).peak_rates_deg_s(10.0)[1] > 2.0 * np.pi * 10.0 * 0.2


@pytest.mark.parametrize("kwargs, pattern", [
    ({"duration_s": -1.0}, r"duration_s = -1.0"),
    ({"duration_s": float("nan")}, r"duration_s = nan: must be a finite number"),
    ({"duration_s": 1.0, "step_s": 0.0}, r"step_s = 0.0"),
])
def test_peak_rates_refuse_a_bad_window(kwargs, pattern):
    """A window or step that cannot sample the motion is refused, naming the argument."""
    with pytest.raises(ValueError, match=pattern):
        PlatformParams().peak_rates_deg_s(**kwargs)


def test_piecewise_linear_profile():
    """A piecewise-linear profile interpolates its knots, slope as rate, and holds outside."""
    motion = AxisMotion(type="piecewise_linear", times_s=[1.0, 2.0, 4.0],
                        angles_deg=[0.0, 4.0, -2.0])
    motion.validate()
    assert motion.evaluate(0.0) == (pytest.approx(0.0), 0.0)
    angle, rate = motion.evaluate(1.5)
    assert angle == pytest.approx(2.0 * D2R, rel=1e-12)
    assert rate == pytest.approx(4.0 * D2R, rel=1e-12)
    angle, rate = motion.evaluate(3.0)
    assert angle == pytest.approx(1.0 * D2R, rel=1e-12)
    assert rate == pytest.approx(-3.0 * D2R, rel=1e-12)
    assert motion.evaluate(2.0)[0] == pytest.approx(4.0 * D2R, rel=1e-12)  # at a knot
    assert motion.evaluate(9.0) == (pytest.approx(-2.0 * D2R), 0.0)
    check_rates(motion, [0.5, 1.25, 1.9, 2.1, 3.7, 5.0])


def test_piecewise_linear_single_knot_is_constant():
    """A single knot is a constant angle."""
    motion = AxisMotion(type="piecewise_linear", times_s=[1.0], angles_deg=[3.0])
    motion.validate()
    for t in (0.0, 1.0, 2.0):
        assert motion.evaluate(t) == (pytest.approx(3.0 * D2R), 0.0)


def test_platform_params_evaluate_order():
    """PlatformParams.evaluate returns [roll, pitch, roll_rate, pitch_rate]."""
    params = PlatformParams(
        roll=AxisMotion(type="ramp", offset_deg=0.0, target_deg=4.0, start_s=0.0, ramp_s=4.0),
        pitch=AxisMotion(type="ramp", offset_deg=0.0, target_deg=-6.0, start_s=0.0, ramp_s=2.0))
    params.validate()
    np.testing.assert_allclose(params.evaluate(1.0), np.array([1.0, -3.0, 1.0, -3.0]) * D2R,
                               rtol=1e-12)
    assert params.evaluate(1.0).shape == (4,)


# ---------------------------------------------------------------------------------------------
# Validation.

def test_unknown_type_lists_accepted_values():
    """An unknown profile type raises ValueError naming the field and every accepted type."""
    with pytest.raises(ValueError, match="type") as info:
        AxisMotion(type="square").validate()
    for name in PROFILE_TYPES:
        assert name in str(info.value)
    assert "square" in str(info.value)


@pytest.mark.parametrize("kwargs, pattern", [
    (dict(type="sinusoid", amplitude_deg=31.0), r"amplitude_deg = 31.*accepted range"),
    (dict(type="sinusoid", amplitude_deg=-1.0), r"amplitude_deg = -1.*accepted range"),
    (dict(type="sinusoid", offset_deg=20.0, amplitude_deg=15.0), r"amplitude_deg.*\[0, 30\]"),
    (dict(offset_deg=45.0), r"offset_deg = 45.*accepted range"),
    (dict(type="ramp", target_deg=-31.0), r"target_deg = -31.*accepted range"),
    (dict(start_s=-0.5), r"start_s = -0.5.*accepted range"),
    (dict(ramp_s=-1.0), r"ramp_s = -1.*accepted range"),
    (dict(frequency_hz=float("nan")), r"frequency_hz = nan"),
    (dict(phase_deg="90"), r"phase_deg"),
    (dict(type="piecewise_linear", times_s=[0.0, 1.0, 1.0], angles_deg=[0.0, 1.0, 2.0]),
     r"times_s = .*strictly increasing"),
    (dict(type="piecewise_linear", times_s=[0.0, 2.0, 1.0], angles_deg=[0.0, 1.0, 2.0]),
     r"times_s = .*strictly increasing"),
    (dict(type="piecewise_linear", times_s=[0.0, 1.0], angles_deg=[0.0]),
     r"times_s / angles_deg.*2 and 1"),
    (dict(type="piecewise_linear"), r"times_s / angles_deg"),
    (dict(type="piecewise_linear", times_s=[-1.0, 1.0], angles_deg=[0.0, 1.0]),
     r"times_s\[0\] = -1.*accepted range"),
    (dict(type="piecewise_linear", times_s=[0.0, 1.0], angles_deg=[0.0, 35.0]),
     r"angles_deg\[1\] = 35.*accepted range"),
])
def test_axis_motion_validation_names_the_field(kwargs, pattern):
    """Out-of-range or inconsistent AxisMotion fields raise ValueError naming the field."""
    with pytest.raises(ValueError, match=pattern):
        AxisMotion(**kwargs).validate("platform.roll")


def test_platform_params_validation_prefixes_the_axis():
    """PlatformParams.validate names axis and field (platform.pitch.start_s), checks gains."""
    with pytest.raises(ValueError, match=r"platform\.pitch\.start_s"):
        PlatformParams(pitch=AxisMotion(start_s=-1.0)).validate()
    with pytest.raises(ValueError, match=r"platform\.roll\.amplitude_deg"):
        PlatformParams(roll=AxisMotion(amplitude_deg=40.0)).validate()
    with pytest.raises(ValueError, match=r"platform\.kp_Nm_per_rad = 0.*accepted range"):
        PlatformParams(kp_Nm_per_rad=0.0).validate()
    with pytest.raises(ValueError, match=r"platform\.kd_Nms_per_rad = -1"):
        PlatformParams(kd_Nms_per_rad=-1.0).validate()
    PlatformParams().validate()  # the defaults are valid


def test_source_rejects_invalid_params():
    """PlatformMotionSource validates its parameters on construction."""
    with pytest.raises(ValueError, match="times_s"):
        PlatformMotionSource(PlatformParams(roll=AxisMotion(type="piecewise_linear")))


# ---------------------------------------------------------------------------------------------
# PlatformMotionSource.

def make_params():
    return PlatformParams(
        roll=AxisMotion(type="sinusoid", offset_deg=1.0, amplitude_deg=5.0, frequency_hz=0.4,
                        phase_deg=20.0, start_s=0.5, ramp_s=1.0),
        pitch=AxisMotion(type="piecewise_linear", times_s=[0.0, 1.0, 3.0],
                         angles_deg=[0.0, 8.0, -4.0]))


TIMES = (0.0, 0.25, 0.9, 1.3, 2.0, 3.5)


def test_source_output_equals_evaluate():
    """The desired_state output equals PlatformParams.evaluate(t) at several times while its
    optional ``reference_offset`` input is not connected, and that plus the offset once it is.
    """
    params = make_params()
    source = PlatformMotionSource(params)
    assert [source.get_input_port(i).get_name() for i in range(source.num_input_ports())] == [
        "reference_offset"]
    port = source.GetOutputPort("desired_state")
    assert port.size() == 4
    context = source.CreateDefaultContext()
    for t in TIMES:
        context.SetTime(t)
        np.testing.assert_array_equal(port.Eval(context), params.evaluate(t))
    offset = np.array([0.01, -0.02, 0.3, -0.4])
    source.GetInputPort("reference_offset").FixValue(context, offset)
    for t in TIMES:
        context.SetTime(t)
        np.testing.assert_allclose(port.Eval(context), params.evaluate(t) + offset, rtol=0,
                                   atol=1e-15)


@pytest.mark.parametrize("kind, speed", [("prts", 1.0), ("raised_cosine", np.pi),
                                         ("comtest_sinusoid", np.pi / 2)])
def test_a_comtest_stimulus_plays_its_samples_40_ms_late(kind, speed):
    """A COMTEST profile passes through the benchmark's stimulus samples 40 ms after their own
    clock (sample k at start_s + 0.04 + k/100 s), linearly between them with the segment's slope
    as the rate, and holds the first and last sample outside.
    """
    from coman_drake._internal import comtest
    from coman_drake.robot.platform import STIMULUS_DELAY_S

    stimulus = {"prts": lambda: comtest.PrtsStimulus(4.0),
                "raised_cosine": lambda: comtest.RaisedCosineStimulus(4.0, speed),
                "comtest_sinusoid": lambda: comtest.SinusoidStimulus(4.0, speed)}[kind]()
    motion = AxisMotion(type=kind, amplitude_pp_deg=4.0, speed_rad_s=speed, start_s=0.5,
                        offset_deg=1.0)
    motion.validate("pitch")
    assert STIMULUS_DELAY_S == pytest.approx(0.04)
    k = np.arange(len(stimulus))
    at_samples = np.degrees([motion.evaluate(0.5 + 0.04 + j / 100)[0] for j in k])
    np.testing.assert_allclose(at_samples, 1.0 + stimulus, rtol=0, atol=1e-9)
    j = int(np.argmax(np.abs(np.diff(stimulus))))  # the steepest segment
    angle, rate = motion.evaluate(0.5 + 0.04 + (j + 0.25) / 100)
    slope = stimulus[j + 1] - stimulus[j]
    assert np.degrees(angle) == pytest.approx(1.0 + stimulus[j] + 0.25 * slope, abs=1e-9)
    assert np.degrees(rate) == pytest.approx(100 * slope, rel=1e-9)
    assert motion.evaluate(0.0) == (pytest.approx(np.radians(1.0 + stimulus[0])), 0.0)
    assert motion.evaluate(0.5 + 0.04 + len(stimulus) / 100 + 1.0)[1] == 0.0


@pytest.mark.parametrize("motion, pattern", [
    (AxisMotion(type="prts", amplitude_pp_deg=0.0), r"amplitude_pp_deg = 0\.0: accepted range \(0, 30\]"),
    (AxisMotion(type="raised_cosine", amplitude_pp_deg=20.0, offset_deg=15.0),
     r"spans 15…35 deg: accepted range \[-30, 30\]"),
    (AxisMotion(type="comtest_sinusoid", speed_rad_s=-1.0), r"speed_rad_s = -1\.0: accepted range"),
])
def test_a_comtest_stimulus_outside_the_plates_range_is_refused(motion, pattern):
    """A stimulus of no amplitude, one that would tilt the plate past ±30°, or a negative speed
    is refused naming the field and the accepted range.
    """
    with pytest.raises(ValueError, match=pattern):
        motion.validate("platform.pitch")


def test_source_converts_to_autodiff():
    """PlatformMotionSource converts to AutoDiffXd and outputs the same values."""
    params = make_params()
    ad_source = PlatformMotionSource(params).ToScalarType[AutoDiffXd]()
    assert isinstance(ad_source, PlatformMotionSource_[AutoDiffXd])
    context = ad_source.CreateDefaultContext()
    for t in TIMES:
        context.SetTime(AutoDiffXd(t))
        value = ExtractValue(ad_source.GetOutputPort("desired_state").Eval(context)).reshape(-1)
        np.testing.assert_array_equal(value, params.evaluate(t))
