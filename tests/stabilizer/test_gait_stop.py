"""Tests of the walking pattern's stop (``WalkInPlaceParams.sway_stop``; ours, issue 16 F).

"fade" (the first round's stop) lets the sway run on under a ramp-out envelope after the last
step, so the COM swings through the centre once more with both feet down; "brake" keeps the
walk as it is up to its end t_e, where the COM crosses the centre, and brakes the COM to rest
there within τ = M·Ω/(ω² + Ω²) (coman_drake.stabilizer.gait module docstring).
"""

import math

import numpy as np
import pytest
from pydrake.common.yaml import yaml_dump_typed, yaml_load_typed

from coman_drake.scenario import LoadScenario, ScenarioError
from coman_drake.stabilizer.gait import (
    BRAKE_PEAK,
    SWAY_STOPS,
    BrakeTime,
    WalkInPlaceParams,
    WalkInPlacePattern,
    WalkInPlaceSample,
    WalkInPlaceTrajectory,
)

FEET = np.array([[1.0, 0, 0, 0, 0.0, 0.0726, 0.0], [1.0, 0, 0, 0, 0.0, -0.0726, 0.0]])
PERIOD_S = 0.001
LENGTH_M = 0.3355  # exp5's pendulum length, m
OMEGA_SQ = 9.81 / LENGTH_M  # ω² = g/l, 1/s²


def Pattern(**kwargs):
    """Five 0.6 s steps (about 4.9 s in all), braking by default."""
    values = dict(step_time_s=0.6, double_support_fraction=0.25, lift_height_m=0.03,
                  sway_amplitude_m=0.05, start_time_s=0.3, start_ramp_s=0.9, stop_ramp_s=0.7,
                  num_steps=5, sway_stop="brake")
    values.update(kwargs)
    return WalkInPlaceParams(**values)


def Sway(p, t):
    return WalkInPlaceTrajectory(p, FEET, t, LENGTH_M)["com_offset"][:, 1]


def test_default_is_the_fade_and_bad_values_name_the_field():
    assert WalkInPlaceParams().sway_stop == "fade"
    assert SWAY_STOPS == ("fade", "brake")
    with pytest.raises(ValueError, match=r"sway_stop = 'stop'.*accepted values.*'brake'"):
        WalkInPlaceParams(sway_stop="stop")
    with pytest.raises(ScenarioError, match=r"walking\.pattern\.sway_stop"):
        LoadScenario("walking: {enabled: true, pattern: {sway_stop: settle}}")
    with pytest.raises(ValueError, match="pendulum_length_m"):
        WalkInPlaceSample(Pattern(), FEET, 1.0, pendulum_length_m=0.0)
    assert yaml_load_typed(schema=WalkInPlaceParams, data=yaml_dump_typed(Pattern())).sway_stop \
        == "brake"


def test_brake_time_is_m_omega_over_omega_squared_sum():
    """τ = M·Ω/(ω² + Ω²), M = max|H''| of H = s − 6s³ + 8s⁴ − 3s⁵ (checked on a grid)."""
    s = np.linspace(0.0, 1.0, 200001)
    assert BRAKE_PEAK == pytest.approx(np.max(np.abs(-36 * s + 96 * s ** 2 - 60 * s ** 3)),
                                       rel=1e-8)
    p = Pattern(step_time_s=1.0)
    big_omega = math.pi
    assert BrakeTime(p, LENGTH_M) == pytest.approx(BRAKE_PEAK * big_omega
                                                   / (OMEGA_SQ + big_omega ** 2))
    assert BrakeTime(p, LENGTH_M) == pytest.approx(0.317, abs=1e-3)  # exp5's step, README F


@pytest.mark.parametrize("first_swing, num_steps", [("right", 5), ("left", 5), ("right", 4),
                                                    ("left", 4)])
def test_brake_is_the_fade_until_the_walk_ends(first_swing, num_steps):
    """Every output is the same as with "fade" before t_e (the walk the metrics measure); the
    lifts, phases, step counts and weights are the same throughout; the sway differs after.
    """
    brake = Pattern(first_swing=first_swing, num_steps=num_steps)
    fade = Pattern(first_swing=first_swing, num_steps=num_steps, sway_stop="fade")
    t = np.arange(0.0, brake.total_duration_s() + 0.5, 1e-3)
    a = WalkInPlaceTrajectory(brake, FEET, t, LENGTH_M)
    b = WalkInPlaceTrajectory(fade, FEET, t, LENGTH_M)
    walking = t < brake.walk_end_s()
    np.testing.assert_array_equal(a["com_offset"][walking], b["com_offset"][walking])
    for key in ("foot_pose_l", "foot_pose_r", "support_phase", "step_count", "swing_weights",
                "support_weight_l"):
        np.testing.assert_array_equal(a[key], b[key])
    assert np.max(np.abs(a["com_offset"][~walking, 1] - b["com_offset"][~walking, 1])) > 0.01


@pytest.mark.parametrize("first_swing, num_steps", [("right", 5), ("left", 4)])
def test_brake_stops_the_com_at_the_centre_within_tau(first_swing, num_steps):
    """After t_e the COM moves on toward the foot that landed last by (16/81)|v_0|τ at most and
    is back at the centre, at rest, at t_e + τ; the fade swings out farther.
    """
    p = Pattern(first_swing=first_swing, num_steps=num_steps)
    t_e, tau = p.walk_end_s(), BrakeTime(p, LENGTH_M)
    t = np.linspace(t_e, p.total_duration_s() + 0.5, 4000)
    y = Sway(p, t)
    landed = p.swing_side(num_steps - 1)
    toward = 1.0 if landed == "left" else -1.0  # l_sole at +y
    v0 = p.sway_amplitude_m * math.pi / p.step_time_s
    assert np.all(toward * y >= 0.0)
    assert np.max(np.abs(y)) == pytest.approx(16.0 / 81.0 * v0 * tau, rel=1e-3)
    np.testing.assert_array_equal(y[t >= t_e + tau], 0.0)
    fade = Sway(Pattern(first_swing=first_swing, num_steps=num_steps, sway_stop="fade"), t)
    assert np.max(np.abs(fade)) > 1.5 * np.max(np.abs(y))  # 37 mm against 19 mm here


def test_brake_is_continuous_and_its_pendulum_zmp_stays_near_the_steady_peak():
    """C²: the differences stay bounded and the acceleration starts and ends at zero; the linear
    pendulum's ZMP y − ÿ/ω² stays within the steady peak A(1 + Ω²/ω²) plus the overshoot.
    """
    p = Pattern()
    dt = 1e-4
    t = np.arange(p.walk_end_s() - 0.2, p.total_duration_s(), dt)
    y = Sway(p, t)
    a, w = p.sway_amplitude_m, math.pi / p.step_time_s
    accel = np.diff(y, 2) / dt ** 2
    assert np.max(np.abs(np.diff(y))) <= a * w * dt * 1.01
    assert np.max(np.abs(accel)) <= a * (OMEGA_SQ + w * w) * 1.01  # the bound τ is chosen for
    assert np.max(np.abs(accel)) >= a * (OMEGA_SQ + w * w) * 0.95  # ... and is the shortest
    zmp = y[1:-1] - accel / OMEGA_SQ
    overshoot = np.max(np.abs(y[t >= p.walk_end_s()]))
    assert np.max(np.abs(zmp)) <= a * (1.0 + w * w / OMEGA_SQ) + overshoot + 1e-4


def test_without_steps_brake_fades_like_the_fade():
    brake, fade = Pattern(num_steps=0), Pattern(num_steps=0, sway_stop="fade")
    t = np.arange(0.0, brake.total_duration_s() + 0.3, 1e-3)
    np.testing.assert_array_equal(Sway(brake, t), Sway(fade, t))


def test_block_outputs_the_braking_sample_with_its_pendulum_length():
    """The block's tick n outputs WalkInPlaceSample at n·period_s, with its own l."""
    p = Pattern()
    block = WalkInPlacePattern(p, PERIOD_S, FEET, pendulum_length_m=LENGTH_M)
    context = block.CreateDefaultContext()
    for t_s in (p.walk_end_s() + 0.03, p.walk_end_s() + 0.1, p.walk_end_s() + 0.25):
        n = round(t_s / PERIOD_S)
        context.SetDiscreteState([float(n)])
        sample = WalkInPlaceSample(p, FEET, n * PERIOD_S, pendulum_length_m=LENGTH_M)
        np.testing.assert_allclose(block.GetOutputPort("com_offset").Eval(context),
                                   sample["com_offset"], atol=1e-15)
        assert abs(sample["com_offset"][1]) > 1e-4  # inside the brake
        other = WalkInPlaceSample(p, FEET, n * PERIOD_S, pendulum_length_m=0.6)
        assert abs(other["com_offset"][1] - sample["com_offset"][1]) > 1e-5  # l matters
