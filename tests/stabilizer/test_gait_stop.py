"""Tests of the walking pattern's stop (``WalkInPlaceParams.sway_stop``; ours, issue 16 F).

"fade" (the first round's stop) lets the sway run on under a ramp-out envelope after the last
step, so the COM swings through the centre once more with both feet down; "settle" holds the COM
over the last stance foot from the last mid-swing and glides it to the centre, at rest, by the
end of the stop ramp (coman_drake.stabilizer.gait module docstring).
"""

import math

import numpy as np
import pytest
from pydrake.common.yaml import yaml_dump_typed, yaml_load_typed

from coman_drake.scenario import LoadScenario, ScenarioError
from coman_drake.stabilizer.gait import (
    SWAY_STOPS,
    PlannedLeftSupportWeight,
    WalkInPlaceParams,
    WalkInPlacePattern,
    WalkInPlaceSample,
    WalkInPlaceTrajectory,
)

FEET = np.array([[1.0, 0, 0, 0, 0.0, 0.0726, 0.0], [1.0, 0, 0, 0, 0.0, -0.0726, 0.0]])
PERIOD_S = 0.001


def Pattern(**kwargs):
    """Five 0.6 s steps (about 4.9 s in all), settling by default."""
    values = dict(step_time_s=0.6, double_support_fraction=0.25, lift_height_m=0.03,
                  sway_amplitude_m=0.05, start_time_s=0.3, start_ramp_s=0.9, stop_ramp_s=0.7,
                  num_steps=5, sway_stop="settle")
    values.update(kwargs)
    return WalkInPlaceParams(**values)


def Sway(p, t):
    return WalkInPlaceTrajectory(p, FEET, t)["com_offset"][:, 1]


def SettleFrom(p):
    """t_m: the last step's mid single support, s."""
    return p.walk_end_s() - 0.5 * p.step_time_s


def test_default_is_the_fade_and_bad_values_name_the_field():
    assert WalkInPlaceParams().sway_stop == "fade"
    assert SWAY_STOPS == ("fade", "settle")
    with pytest.raises(ValueError, match=r"sway_stop = 'stop'.*accepted values.*'settle'"):
        WalkInPlaceParams(sway_stop="stop")
    with pytest.raises(ScenarioError, match=r"walking\.pattern\.sway_stop"):
        LoadScenario("walking: {enabled: true, pattern: {sway_stop: brake}}")
    p = Pattern()
    assert yaml_load_typed(schema=WalkInPlaceParams, data=yaml_dump_typed(p)).sway_stop == \
        "settle"


@pytest.mark.parametrize("first_swing, num_steps", [("right", 5), ("left", 5), ("right", 4),
                                                    ("left", 4)])
def test_settle_is_the_fade_until_the_last_mid_swing(first_swing, num_steps):
    """Every output is the same as with "fade" before t_m (the planned weight until the last
    touch-down); the lifts, phases and step counts are the same throughout.
    """
    settle = Pattern(first_swing=first_swing, num_steps=num_steps)
    fade = Pattern(first_swing=first_swing, num_steps=num_steps, sway_stop="fade")
    t = np.arange(0.0, settle.total_duration_s() + 0.5, 1e-3)
    a, b = WalkInPlaceTrajectory(settle, FEET, t), WalkInPlaceTrajectory(fade, FEET, t)
    before = t < SettleFrom(settle)
    np.testing.assert_array_equal(a["com_offset"][before], b["com_offset"][before])
    for key in ("foot_pose_l", "foot_pose_r", "support_phase", "step_count", "swing_weights"):
        np.testing.assert_array_equal(a[key], b[key])
    landed = t < settle.touch_down_s(num_steps - 1)
    np.testing.assert_array_equal(a["support_weight_l"][landed], b["support_weight_l"][landed])
    # ... and they differ after it (the check above can fail).
    assert np.max(np.abs(a["com_offset"][~before, 1] - b["com_offset"][~before, 1])) > 0.01


@pytest.mark.parametrize("first_swing, num_steps", [("right", 5), ("left", 4)])
def test_settle_glides_to_the_centre_without_swinging_through(first_swing, num_steps):
    """From the last extreme y_m = ±A the COM moves monotonically to 0, reaching it at rest at
    total_duration_s(); the fade instead swings through the centre to the other side.
    """
    p = Pattern(first_swing=first_swing, num_steps=num_steps)
    t_m, t_stop = SettleFrom(p), p.total_duration_s()
    y_m = WalkInPlaceSample(p, FEET, t_m)["com_offset"][1]
    assert abs(y_m) == pytest.approx(p.sway_amplitude_m)
    t = np.linspace(t_m, t_stop + 0.5, 3000)
    y = Sway(p, t)
    assert np.all(y * np.sign(y_m) >= 0.0)  # never past the centre
    assert np.all(np.diff(np.abs(y)) <= 1e-15)  # monotone
    np.testing.assert_array_equal(y[t >= t_stop], 0.0)
    # At the last touch-down the COM is still over the stance foot (more than 0.9 A out).
    assert abs(WalkInPlaceSample(p, FEET, p.touch_down_s(num_steps - 1))["com_offset"][1]) > \
        0.9 * p.sway_amplitude_m
    fade = Sway(Pattern(first_swing=first_swing, num_steps=num_steps, sway_stop="fade"),
                np.linspace(p.walk_end_s(), t_stop, 500))
    assert np.min(fade * np.sign(y_m)) < -0.3 * p.sway_amplitude_m  # swings through


def test_settle_is_continuous_in_position_and_velocity():
    """First and second differences stay within the sinusoid's or the glide's bounds."""
    p = Pattern()
    dt = 5e-4
    t = np.arange(p.walk_start_s(), p.total_duration_s() + 0.2, dt)
    y = Sway(p, t)
    a, w = p.sway_amplitude_m, math.pi / p.step_time_s
    tau = 0.5 * p.step_time_s + p.stop_ramp_s
    # |S'| <= 15/8, |S''| <= 10/√3 for the quintic smoothstep S.
    v_max = max(a * w, a * 15.0 / (8.0 * tau))
    a_max = max(a * w * w, a * 10.0 / (math.sqrt(3.0) * tau * tau))
    assert np.max(np.abs(np.diff(y))) <= v_max * dt * 1.01
    assert np.max(np.abs(np.diff(y, 2))) <= a_max * dt * dt * 1.01


def test_settle_keeps_the_pendulum_zmp_over_the_stance_foot_to_the_landing():
    """Linear inverted pendulum (COM 0.35 m): from t_m to the last touch-down the ZMP y − ÿ/ω²
    stays between the COM's position at the landing and the sway's steady peak A(1 + Ω²/ω²) —
    on the stance side, never nearer the centre than the COM itself.
    """
    p = Pattern()
    dt = 1e-4
    t = np.arange(SettleFrom(p) + 2 * dt, p.touch_down_s(p.num_steps - 1), dt)
    y = Sway(p, np.r_[t[0] - dt, t, t[-1] + dt])
    omega_sq = 9.81 / 0.35
    zmp = y[1:-1] - np.diff(y, 2) / dt ** 2 / omega_sq
    sign = np.sign(y[1])
    w = math.pi / p.step_time_s
    assert np.all(sign * zmp >= sign * y[-1] - 1e-9)
    assert np.all(sign * zmp <= p.sway_amplitude_m * (1.0 + w * w / omega_sq))


@pytest.mark.parametrize("first_swing", ["right", "left"])
def test_settle_planned_weight_follows_the_glide_back_to_half(first_swing):
    """After the last touch-down w − 0.5 = (w_stance − 0.5)·y(t)/y(t_td); 0.5 once stopped."""
    p = Pattern(first_swing=first_swing)
    k = p.num_steps - 1
    t_td, t_stop = p.touch_down_s(k), p.total_duration_s()
    stance = 1.0 if p.swing_side(k) == "right" else 0.0
    y_td = WalkInPlaceSample(p, FEET, t_td)["com_offset"][1]
    t = np.arange(t_td, t_stop + 0.3, 1e-3)
    w = np.array([PlannedLeftSupportWeight(p, s) for s in t])
    expected = 0.5 + (stance - 0.5) * Sway(p, t) / y_td
    np.testing.assert_allclose(w, expected, atol=1e-12)
    assert PlannedLeftSupportWeight(p, t_td) == pytest.approx(stance)
    assert PlannedLeftSupportWeight(p, t_td - 1e-4) == stance
    assert np.all(w[t >= t_stop] == 0.5)
    # The fade's weight is already back to 0.5 half a double support after the landing.
    fade = Pattern(first_swing=first_swing, sway_stop="fade")
    assert PlannedLeftSupportWeight(fade, t_td + 0.5 * p.double_support_s()) == 0.5
    assert abs(PlannedLeftSupportWeight(p, t_td + 0.5 * p.double_support_s()) - 0.5) > 0.3


def test_without_steps_settle_fades_like_the_fade():
    settle, fade = Pattern(num_steps=0), Pattern(num_steps=0, sway_stop="fade")
    t = np.arange(0.0, settle.total_duration_s() + 0.3, 1e-3)
    np.testing.assert_array_equal(Sway(settle, t), Sway(fade, t))


def test_block_outputs_the_settling_sample():
    """The block's tick n outputs WalkInPlaceSample at n·period_s through the glide."""
    p = Pattern()
    block = WalkInPlacePattern(p, PERIOD_S, FEET)
    context = block.CreateDefaultContext()
    for t_s in (SettleFrom(p) + 0.05, p.walk_end_s() + 0.2, p.total_duration_s() - 0.1):
        n = round(t_s / PERIOD_S)
        context.SetDiscreteState([float(n)])
        sample = WalkInPlaceSample(p, FEET, n * PERIOD_S)
        np.testing.assert_allclose(block.GetOutputPort("com_offset").Eval(context),
                                   sample["com_offset"], atol=1e-15)
        assert block.GetOutputPort("support_weight_l").Eval(context)[0] == pytest.approx(
            sample["support_weight_l"])
        assert abs(sample["com_offset"][1]) > 1e-4  # inside the glide
