"""Tests of coman_drake.extensions.stopping_step: the walking pattern's ``stop`` strategy.

The pattern's own stop (``gait.FadeStop``) lets the sway run on under a ramp-out envelope after
the last step, so the COM swings through the centre once more with both feet down; the stopping
step (``SettleStep``) walks the N steps unchanged, takes one more step in the stop ramp and,
from that step's mid-swing, glides the COM from over the stance foot to the centre (eq. S1 of
the module docstring).
"""

import math

import numpy as np
import pytest

from coman_drake.extensions import PRESETS
from coman_drake.extensions.stopping_step import SettleStep
from coman_drake.scenario import DumpScenario, LoadScenario, Scenario, ScenarioError
from coman_drake.stabilizer.gait import (
    DOUBLE_SUPPORT,
    FadeStop,
    PlannedLeftSupportWeight,
    StepsLifted,
    WalkInPlaceParams,
    WalkInPlacePattern,
    WalkInPlaceSample,
    WalkInPlaceTrajectory,
)

FEET = np.array([[1.0, 0, 0, 0, 0.0, 0.0726, 0.0], [1.0, 0, 0, 0, 0.0, -0.0726, 0.0]])
PERIOD_S = 0.001
#: The stopping step (the strategy under test) and the pattern's own stop.
SETTLE, FADE = SettleStep(), FadeStop()


def Pattern(**kwargs):
    """Five 0.6 s steps (about 4.9 s in all)."""
    values = dict(step_time_s=0.6, double_support_fraction=0.25, lift_height_m=0.03,
                  sway_amplitude_m=0.05, start_time_s=0.3, start_ramp_s=0.9, stop_ramp_s=1.0,
                  num_steps=5)
    values.update(kwargs)
    return WalkInPlaceParams(**values)


def Sway(p, t, stop=SETTLE):
    """The COM sway y (m) at the times t, with the stop ``stop`` (default: the stopping step)."""
    return WalkInPlaceTrajectory(p, FEET, t, stop)["com_offset"][:, 1]


def SettleFrom(p):
    """t_m: the stopping step's mid single support, s."""
    return p.walk_end_s() + 0.5 * p.step_time_s


def test_default_is_the_fade_and_bad_values_name_the_field():
    """The pattern stops by the fade unless given the stopping step, which the walking preset
    names; the stopping step needs a stop ramp longer than a step, refused naming the field.
    """
    p = Pattern()
    t = np.arange(0.0, p.total_duration_s() + 0.3, 1e-2)
    np.testing.assert_array_equal(Sway(p, t, FADE), WalkInPlaceTrajectory(p, FEET, t)
                                  ["com_offset"][:, 1])
    assert "stopping_step" not in Scenario().controller.ActiveExtensions()
    assert "stopping_step" in PRESETS["walking"]
    with pytest.raises(ValueError, match=r"stop_ramp_s = 0\.6: with the stopping step it must "
                                         r"exceed step_time_s = 0\.6"):
        SETTLE.Check(Pattern(stop_ramp_s=0.6), "WalkInPlaceParams")
    with pytest.raises(ValueError, match=r"WalkInPlaceParams\.stop_ramp_s = 0\.6"):
        WalkInPlacePattern(Pattern(stop_ramp_s=0.6), PERIOD_S, FEET, stop=SETTLE)
    with pytest.raises(ValueError, match=r"WalkInPlaceParams\.stop_ramp_s = 0\.6"):
        WalkInPlaceSample(Pattern(stop_ramp_s=0.6), FEET, 1.0, SETTLE)
    with pytest.raises(ScenarioError, match=r"controller\.extensions\[0\] = 'settle_step'"):
        LoadScenario("walking: {enabled: true}\ncontroller: {extensions: [settle_step]}")
    with pytest.raises(ScenarioError, match=r"walking\.pattern\.stop_ramp_s"):
        LoadScenario("walking: {enabled: true, pattern: {step_time_s: 1.0, stop_ramp_s: 0.9}}\n"
                     "controller: {extensions: [stopping_step]}")
    scenario = LoadScenario("walking: {enabled: true}\ncontroller: {extensions: [stopping_step]}")
    assert LoadScenario(DumpScenario(scenario)).controller.ActiveExtensions() == (
        "stopping_step",)
    assert StepsLifted(p, SETTLE) == 6 and StepsLifted(p) == 5 and StepsLifted(p, FADE) == 5
    assert StepsLifted(Pattern(num_steps=0), SETTLE) == 0


@pytest.mark.parametrize("first_swing, num_steps", [("right", 5), ("left", 5), ("right", 4),
                                                    ("left", 4)])
def test_the_walk_is_the_fades_and_the_stopping_step_is_a_step(first_swing, num_steps):
    """Up to t_e every reference is the fade's (the planned weight differs only in the last
    half double support, where it moves on to the stopping step's stance foot as between any two
    steps); then one more step is lifted, by the next foot, and counted.
    """
    settle = fade = Pattern(first_swing=first_swing, num_steps=num_steps)
    t = np.arange(0.0, settle.total_duration_s() + 0.5, 1e-3)
    a = WalkInPlaceTrajectory(settle, FEET, t, SETTLE)
    b = WalkInPlaceTrajectory(fade, FEET, t, FADE)
    walk = t < settle.walk_end_s()
    for key in ("com_offset", "foot_pose_l", "foot_pose_r", "support_phase", "step_count",
                "swing_weights"):
        np.testing.assert_array_equal(a[key][walk], b[key][walk])
    same = t < settle.touch_down_s(num_steps - 1)
    np.testing.assert_array_equal(a["support_weight_l"][same], b["support_weight_l"][same])
    # The stopping step: the foot after the last one lifts, to the same height, once.
    side = settle.swing_side(num_steps)
    assert side != settle.swing_side(num_steps - 1)
    column = "foot_pose_l" if side == "left" else "foot_pose_r"
    other = "foot_pose_r" if side == "left" else "foot_pose_l"
    k = FEET[0 if side == "left" else 1, 6]
    assert np.max(a[column][~walk, 6]) - k == pytest.approx(settle.lift_height_m, rel=1e-4)
    np.testing.assert_array_equal(a[other][~walk], np.tile(a[other][0], (np.sum(~walk), 1)))
    assert a["step_count"][-1] == num_steps + 1 and b["step_count"][-1] == num_steps
    assert np.all(a["support_phase"][t >= settle.touch_down_s(num_steps)] == DOUBLE_SUPPORT)
    assert np.max(np.abs(a["com_offset"][~walk, 1] - b["com_offset"][~walk, 1])) > 0.01


@pytest.mark.parametrize("first_swing, num_steps", [("right", 5), ("left", 4)])
def test_the_com_glides_from_over_the_stance_foot_to_the_centre(first_swing, num_steps):
    """From t_m the COM moves monotonically from y_m = ±A (over the stopping step's stance foot)
    to 0, reaching it at rest at total_duration_s(); still > 0.75 A out at that step's
    touch-down; the fade instead swings through the centre with both feet down.
    """
    p = Pattern(first_swing=first_swing, num_steps=num_steps)
    t_m, t_stop = SettleFrom(p), p.total_duration_s()
    y_m = WalkInPlaceSample(p, FEET, t_m, SETTLE)["com_offset"][1]
    assert abs(y_m) == pytest.approx(p.sway_amplitude_m)
    stance = "right" if p.swing_side(num_steps) == "left" else "left"
    assert np.sign(y_m) == (1.0 if stance == "left" else -1.0)  # l_sole at +y
    t = np.linspace(t_m, t_stop + 0.5, 3000)
    y = Sway(p, t)
    assert np.all(y * np.sign(y_m) >= 0.0)
    assert np.all(np.diff(np.abs(y)) <= 1e-15)
    np.testing.assert_array_equal(y[t >= t_stop], 0.0)
    assert abs(WalkInPlaceSample(p, FEET, p.touch_down_s(num_steps), SETTLE)["com_offset"][1]) \
        > 0.75 * p.sway_amplitude_m
    y_fade = Sway(p, np.linspace(p.walk_end_s(), t_stop, 500), FADE)
    last_stance = -np.sign(y_m)  # the fade's last stance foot is the other one
    assert np.min(y_fade * last_stance) < -0.3 * p.sway_amplitude_m  # swings through


def test_settle_step_is_continuous_in_position_and_velocity():
    """First and second differences stay within the sinusoid's or the glide's bounds."""
    p = Pattern()
    dt = 5e-4
    t = np.arange(p.walk_start_s(), p.total_duration_s() + 0.2, dt)
    y = Sway(p, t)
    a, w = p.sway_amplitude_m, math.pi / p.step_time_s
    tau = p.stop_ramp_s - 0.5 * p.step_time_s
    # |S'| <= 15/8, |S''| <= 10/√3 for the quintic smoothstep S.
    v_max = max(a * w, a * 15.0 / (8.0 * tau))
    a_max = max(a * w * w, a * 10.0 / (math.sqrt(3.0) * tau * tau))
    assert np.max(np.abs(np.diff(y))) <= v_max * dt * 1.01
    assert np.max(np.abs(np.diff(y, 2))) <= a_max * dt * dt * 1.01
    w_l = np.array([PlannedLeftSupportWeight(p, s, SETTLE) for s in t])
    # The planned weight does not jump: no faster than a double support's smoothstep, 15/(8D).
    assert np.max(np.abs(np.diff(w_l))) <= 15.0 / (8.0 * p.double_support_s()) * dt * 1.01


def test_the_pendulum_zmp_stays_over_the_stance_foot_to_the_landing():
    """Linear inverted pendulum (COM 0.35 m): from t_m to the stopping step's touch-down the
    ZMP y − ÿ/ω² lies between the COM's position at the landing and the steady peak
    A(1 + Ω²/ω²), on the stance side.
    """
    p = Pattern()
    dt = 1e-4
    t = np.arange(SettleFrom(p) + 2 * dt, p.touch_down_s(p.num_steps), dt)
    y = Sway(p, np.r_[t[0] - dt, t, t[-1] + dt])
    omega_sq = 9.81 / 0.35
    zmp = y[1:-1] - np.diff(y, 2) / dt ** 2 / omega_sq
    sign = np.sign(y[1])
    w = math.pi / p.step_time_s
    assert np.all(sign * zmp >= sign * y[-1] - 1e-9)
    assert np.all(sign * zmp <= p.sway_amplitude_m * (1.0 + w * w / omega_sq))


@pytest.mark.parametrize("first_swing", ["right", "left"])
def test_the_planned_weight_follows_the_glide_back_to_half(first_swing):
    """After the stopping step's touch-down w − 0.5 = (w_stance − 0.5)·y(t)/y(t_td)."""
    p = Pattern(first_swing=first_swing)
    k = p.num_steps  # the stopping step
    t_td, t_stop = p.touch_down_s(k), p.total_duration_s()
    stance = 1.0 if p.swing_side(k) == "right" else 0.0
    y_td = WalkInPlaceSample(p, FEET, t_td, SETTLE)["com_offset"][1]
    t = np.arange(t_td, t_stop + 0.3, 1e-3)
    w = np.array([PlannedLeftSupportWeight(p, s, SETTLE) for s in t])
    np.testing.assert_allclose(w, 0.5 + (stance - 0.5) * Sway(p, t) / y_td, atol=1e-12)
    assert PlannedLeftSupportWeight(p, t_td - 1e-4, SETTLE) == stance
    assert np.all(w[t >= t_stop] == 0.5)
    assert abs(PlannedLeftSupportWeight(p, t_td + 0.5 * p.double_support_s(), SETTLE) - 0.5) \
        > 0.3


def test_without_steps_settle_step_fades_like_the_fade():
    """With no step walked the stopping step takes none either: the sway is the fade's."""
    p = Pattern(num_steps=0)
    t = np.arange(0.0, p.total_duration_s() + 0.3, 1e-3)
    np.testing.assert_array_equal(Sway(p, t, SETTLE), Sway(p, t, FADE))


def test_block_outputs_the_settling_sample():
    """The block's tick n outputs WalkInPlaceSample at n·period_s through the stop."""
    p = Pattern()
    block = WalkInPlacePattern(p, PERIOD_S, FEET, stop=SETTLE)
    context = block.CreateDefaultContext()
    for t_s in (p.walk_end_s() + 0.2, SettleFrom(p) + 0.1, p.total_duration_s() - 0.1):
        n = round(t_s / PERIOD_S)
        context.SetDiscreteState([float(n)])
        sample = WalkInPlaceSample(p, FEET, n * PERIOD_S, SETTLE)
        np.testing.assert_allclose(block.Sample(n * PERIOD_S)["com_offset"], sample["com_offset"])
        for port in ("com_offset", "foot_pose_l", "foot_pose_r", "step_count",
                     "support_weight_l", "swing_weights"):
            np.testing.assert_allclose(block.GetOutputPort(port).Eval(context),
                                       np.ravel(sample[port]), atol=1e-15)
        assert abs(sample["com_offset"][1]) > 1e-4  # inside the stop
