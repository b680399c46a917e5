"""Tests of coman_drake.stabilizer.gait: the walking-in-place pattern (paper Section 3.5, Fig. 16)."""

import math

import numpy as np
import pytest
from pydrake.autodiffutils import AutoDiffXd
from pydrake.common.yaml import yaml_dump_typed, yaml_load_typed
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import LogVectorOutput

from coman_drake.robot.model import (
    MakeComanPlant,
    StandingFootPoses,
    StandingJointPositions,
    StandingPose,
)
from coman_drake.stabilizer.gait import (
    DOUBLE_SUPPORT,
    LEFT_SUPPORT,
    RIGHT_SUPPORT,
    LinearPendulumZmpAmplitude,
    PlannedLeftSupportWeight,
    PlannedSwingWeights,
    WalkInPlaceParams,
    WalkInPlacePattern,
    WalkInPlacePattern_,
    WalkInPlaceSample,
    WalkInPlaceTrajectory,
)

WALK_PERIOD_S = 0.001  # the control period of the walking-block tests, s

OUTPUTS = (("com_offset", 3), ("foot_pose_l", 7), ("foot_pose_r", 7), ("support_phase", 1),
           ("step_count", 1), ("equilibrium_offset", 2), ("support_weight_l", 1),
           ("swing_weights", 2))
SAMPLED = OUTPUTS[:5] + OUTPUTS[6:]  # the outputs WalkInPlaceSample also returns


@pytest.fixture(scope="module")
def feet():
    """The model's standing sole poses in Σ_B (l_sole at +y, r_sole at −y)."""
    from coman_drake.robot.model import MakeComanPlant, StandingFootPoses, StandingJointPositions
    return StandingFootPoses(StandingJointPositions(MakeComanPlant()))


def Short(**kwargs):
    """A short pattern (5 steps, ~4.4 s) so fine grids stay fast."""
    values = dict(step_time_s=0.6, double_support_fraction=0.25, lift_height_m=0.04,
                  sway_amplitude_m=0.05, start_time_s=0.3, start_ramp_s=0.9, stop_ramp_s=0.7,
                  num_steps=5)
    values.update(kwargs)
    return WalkInPlaceParams(**values)


def Grid(params, dt=1e-3, margin_s=0.5):
    return np.arange(0.0, params.total_duration_s() + margin_s, dt)


def Lifts(trajectory, feet):
    """Heights of the left and right soles above their standing poses, (n,) each."""
    return (trajectory["foot_pose_l"][:, 6] - feet[0, 6],
            trajectory["foot_pose_r"][:, 6] - feet[1, 6])


def test_feet_fixture_has_left_foot_at_positive_y(feet):
    """The sign convention the sway relies on: l_sole at +y, r_sole at −y in Σ_B, flat, z = 0."""
    assert feet.shape == (2, 7)
    assert feet[0, 5] > 0.05 and feet[1, 5] < -0.05
    np.testing.assert_allclose(feet[:, :4], [[1, 0, 0, 0]] * 2, atol=1e-9)
    np.testing.assert_allclose(feet[:, 6], 0.0, atol=1e-9)


def test_default_sway_puts_the_pendulum_zmp_on_the_stance_sole():
    """Defaults: the LIPM ZMP of the sway stays over the stance sole through single support."""
    p = WalkInPlaceParams()
    zmp_peak = LinearPendulumZmpAmplitude(p, com_height_m=0.35)
    ankle_y, half_width = 0.0726, 0.05
    assert ankle_y - half_width < zmp_peak < ankle_y + half_width
    # At lift-off / touch-down the sway is π(1 − D/T)/2 from its peak.
    edge = zmp_peak * math.cos(0.5 * math.pi * (1.0 - p.double_support_fraction))
    assert edge > ankle_y - half_width
    assert p.num_steps >= 20


@pytest.mark.parametrize("field, value", [
    ("step_time_s", -0.5), ("step_time_s", 0.0), ("step_time_s", float("nan")),
    ("double_support_fraction", 0.0), ("double_support_fraction", 1.0),
    ("double_support_fraction", 1.2), ("lift_height_m", -0.01), ("lift_height_m", 0.5),
    ("sway_amplitude_m", -0.01), ("start_time_s", -1.0), ("start_ramp_s", 0.0),
    ("stop_ramp_s", -0.1), ("num_steps", -1), ("num_steps", 2.5), ("num_steps", True),
    ("first_swing", "up"), ("step_time_s", "fast"),
])
def test_bad_parameters_raise_naming_the_field(field, value):
    """Out-of-range or mistyped fields raise ValueError naming the field and its value."""
    with pytest.raises(ValueError, match=rf"WalkInPlaceParams\.{field} = ") as error:
        WalkInPlaceParams(**{field: value})
    assert "accepted" in str(error.value) or "must be" in str(error.value)


def test_validate_catches_fields_assigned_after_construction():
    """validate() re-checks (as after yaml_load_typed); the block refuses such parameters too."""
    p = WalkInPlaceParams()
    p.step_time_s = -0.8
    with pytest.raises(ValueError, match=r"step_time_s = -0\.8: accepted range \(0, 10\] s"):
        p.validate()
    with pytest.raises(ValueError, match="step_time_s"):
        WalkInPlacePattern(p, 0.001, np.tile([1.0, 0, 0, 0, 0, 0, 0], (2, 1)))


def test_yaml_round_trip():
    """The dataclass loads with yaml_load_typed (plain type hints) and dumps back."""
    p = yaml_load_typed(schema=WalkInPlaceParams,
                        data="step_time_s: 0.7\nnum_steps: 3\nfirst_swing: left\n")
    assert (p.step_time_s, p.num_steps, p.first_swing) == (0.7, 3, "left")
    assert p.lift_height_m == WalkInPlaceParams().lift_height_m
    again = yaml_load_typed(schema=WalkInPlaceParams, data=yaml_dump_typed(p))
    assert again == p


@pytest.mark.parametrize("period_s", [0.0, -0.001, float("nan")])
def test_bad_period_raises(feet, period_s):
    """A control period <= 0 (or not a number) is refused."""
    with pytest.raises(ValueError, match="period_s"):
        WalkInPlacePattern(WalkInPlaceParams(), period_s, feet)


def test_bad_foot_poses_and_too_short_single_support_raise(feet):
    """Foot poses must be a finite (2, 7) array with unit quaternions; a too short swing fails."""
    p = WalkInPlaceParams()
    for bad in (feet[:1], feet[:, :3], np.full((2, 7), np.nan), feet * 2.0):
        with pytest.raises(ValueError, match="standing_foot_poses"):
            WalkInPlacePattern(p, 0.001, bad)
    with pytest.raises(ValueError, match="single support"):
        WalkInPlacePattern(Short(step_time_s=0.01), 0.005, feet)


def test_timing_accessors():
    """Lift-off/touch-down of step k follow the documented timing; the feet alternate."""
    p = Short()
    t_w, T, D = 0.3 + 0.9, 0.6, 0.25 * 0.6
    assert p.walk_start_s() == pytest.approx(t_w)
    for k in range(p.num_steps):
        assert p.lift_off_s(k) == pytest.approx(t_w + k * T + D / 2)
        assert p.touch_down_s(k) == pytest.approx(t_w + (k + 1) * T - D / 2)
        assert p.swing_side(k) == ("right" if k % 2 == 0 else "left")
    assert p.total_duration_s() == pytest.approx(t_w + 5 * T + 0.7)
    assert Short(first_swing="left").swing_side(0) == "left"


@pytest.mark.parametrize("first_swing", ["right", "left"])
def test_standing_before_start_and_after_stop(feet, first_swing):
    """Before start_time_s and after the stop ramp: zero offset, standing feet, double support."""
    p = Short(first_swing=first_swing)
    times = np.r_[np.linspace(-1.0, p.start_time_s, 50),
                  np.linspace(p.total_duration_s(), p.total_duration_s() + 3.0, 50)]
    for t in times:
        s = WalkInPlaceSample(p, feet, t)
        np.testing.assert_array_equal(s["com_offset"], np.zeros(3))
        np.testing.assert_array_equal(s["foot_pose_l"], feet[0])
        np.testing.assert_array_equal(s["foot_pose_r"], feet[1])
        assert s["support_phase"] == DOUBLE_SUPPORT
        assert s["step_count"] == (0 if t <= p.start_time_s else p.num_steps)


def test_no_lift_during_ramps_and_sway_during_ramps(feet):
    """Both feet stay down during the start and stop ramps, while the COM already sways."""
    p = Short()
    for t0, t1 in ((p.start_time_s, p.walk_start_s()), (p.walk_end_s(), p.total_duration_s())):
        trajectory = WalkInPlaceTrajectory(p, feet, np.linspace(t0, t1, 200))
        lift_l, lift_r = Lifts(trajectory, feet)
        np.testing.assert_array_equal(lift_l, 0.0)
        np.testing.assert_array_equal(lift_r, 0.0)
        assert np.all(trajectory["support_phase"] == DOUBLE_SUPPORT)
        assert np.max(np.abs(trajectory["com_offset"][:, 1])) > 0.2 * p.sway_amplitude_m


def test_swing_foot_reaches_lift_height_mid_swing_with_smooth_lift_off_and_touch_down(feet):
    """Mid-swing: sole at lift_height_m, COM at ±A; lift-off/touch-down: z = 0 and ż ≈ 0."""
    p = Short()
    h, delta = p.lift_height_m, 1e-5
    for k in range(p.num_steps):
        swing = 0 if p.swing_side(k) == "left" else 1
        t_off, t_td = p.lift_off_s(k), p.touch_down_s(k)
        mid = WalkInPlaceSample(p, feet, 0.5 * (t_off + t_td))
        poses = (mid["foot_pose_l"], mid["foot_pose_r"])
        assert poses[swing][6] - feet[swing, 6] == pytest.approx(h, abs=1e-12)
        assert poses[1 - swing][6] == feet[1 - swing, 6]
        np.testing.assert_array_equal(poses[swing][:6], feet[swing, :6])  # flat, no x/y motion
        # The COM is at the sway's extreme, over the stance foot, when the lift peaks.
        stance_y_sign = 1.0 if swing == 1 else -1.0
        assert mid["com_offset"][1] == pytest.approx(stance_y_sign * p.sway_amplitude_m,
                                                     abs=1e-12)
        for t_event in (t_off, t_td):
            z = [WalkInPlaceSample(p, feet, t)["foot_pose_" + "lr"[swing]][6] - feet[swing, 6]
                 for t in (t_event - delta, t_event, t_event + delta)]
            assert abs(z[1]) < 1e-12
            assert abs((z[2] - z[0]) / (2 * delta)) < 1e-6
        # ...while in between the foot moves at a real speed (the check above can fail).
        quarter = t_off + 0.25 * (t_td - t_off)
        z_q = [WalkInPlaceSample(p, feet, t)["foot_pose_" + "lr"[swing]][6]
               for t in (quarter - delta, quarter + delta)]
        assert (z_q[1] - z_q[0]) / (2 * delta) > 0.5 * h / (t_td - t_off)


@pytest.mark.parametrize("first_swing", ["right", "left"])
def test_one_foot_at_a_time_and_com_over_the_stance_foot(feet, first_swing):
    """One foot up at a time, none in double support; the COM leans toward the stance foot."""
    p = Short(first_swing=first_swing)
    trajectory = WalkInPlaceTrajectory(p, feet, Grid(p, dt=2e-3))
    lift_l, lift_r = Lifts(trajectory, feet)
    phase = trajectory["support_phase"]
    y = trajectory["com_offset"][:, 1]
    assert np.all(lift_l >= 0.0) and np.all(lift_r >= 0.0)
    assert not np.any((lift_l > 0) & (lift_r > 0))
    ds, ls, rs = phase == DOUBLE_SUPPORT, phase == LEFT_SUPPORT, phase == RIGHT_SUPPORT
    assert np.all(ds | ls | rs)
    assert np.all(lift_l[ds] == 0) and np.all(lift_r[ds] == 0)
    assert np.all(lift_l[ls] == 0) and np.all(lift_r[rs] == 0)
    assert np.all(y[ls] > 0.3 * p.sway_amplitude_m)
    assert np.all(y[rs] < -0.3 * p.sway_amplitude_m)
    assert np.max(lift_r[ls]) > 0.99 * p.lift_height_m
    assert np.max(lift_l[rs]) > 0.99 * p.lift_height_m
    first_single = phase[~ds][0]
    assert first_single == (LEFT_SUPPORT if first_swing == "right" else RIGHT_SUPPORT)
    # Only the sole heights move, and the COM offset is purely lateral.
    for side, k in (("foot_pose_l", 0), ("foot_pose_r", 1)):
        np.testing.assert_array_equal(trajectory[side][:, :6], np.tile(feet[k, :6], (len(y), 1)))
    np.testing.assert_array_equal(trajectory["com_offset"][:, [0, 2]], 0.0)


def test_com_offset_and_lifts_continuous_in_position_and_velocity(feet):
    """First/second differences stay below v_max·dt, a_max·dt²: no position or velocity jump."""
    p = Short()
    dt = 5e-4
    trajectory = WalkInPlaceTrajectory(p, feet, Grid(p, dt=dt))
    A, W = p.sway_amplitude_m, math.pi / p.step_time_s
    ramp = min(p.start_ramp_s, p.stop_ramp_s)
    # |e'| <= 15/(8R), |e''| <= 10/(√3 R²) for the quintic smoothstep e over a ramp of R.
    v_sway = A * (W + 15.0 / (8.0 * ramp))
    a_sway = A * (W * W + 2.0 * W * 15.0 / (8.0 * ramp) + 10.0 / (math.sqrt(3.0) * ramp ** 2))
    # z = 64 h s³(1 − s)³, s = (t − t_off)/S: |z'| <= 3.44 h/S, |z''| <= 24 h/S² (at s = 1/2).
    S, h = p.single_support_s(), p.lift_height_m
    v_lift, a_lift = 3.44 * h / S, 24.0 * h / S ** 2
    signals = [(trajectory["com_offset"][:, 1], v_sway, a_sway)]
    signals += [(lift, v_lift, a_lift) for lift in Lifts(trajectory, feet)]
    for x, v_max, a_max in signals:
        first, second = np.diff(x), np.diff(x, 2)
        assert np.max(np.abs(first)) <= v_max * dt * 1.01
        assert np.max(np.abs(second)) <= a_max * dt * dt * 1.01
        assert np.max(np.abs(first)) > 0.3 * v_max * dt  # the signal does move


def test_a_velocity_jump_would_be_caught(feet):
    """The continuity bound above fails by far for a sway started without a ramp (ẏ jumps)."""
    p = Short()
    dt = 5e-4
    t = Grid(p, dt=dt)
    A, W = p.sway_amplitude_m, math.pi / p.step_time_s
    jumpy = np.where(t > p.walk_start_s(), A * np.sin(W * (t - p.walk_start_s())), 0.0)
    assert np.max(np.abs(np.diff(jumpy, 2))) > 10 * A * W * W * dt * dt


def test_step_count_increments_once_per_touch_down(feet):
    """step_count rises by exactly one at each touch-down and ends at num_steps."""
    p = Short()
    dt = 1e-3
    t = Grid(p, dt=dt)
    count = WalkInPlaceTrajectory(p, feet, t)["step_count"]
    steps = np.diff(count)
    assert set(np.unique(steps)) <= {0, 1}
    rises = np.flatnonzero(steps == 1)
    assert len(rises) == p.num_steps and count[0] == 0 and count[-1] == p.num_steps
    for k, i in enumerate(rises):
        assert t[i] < p.touch_down_s(k) <= t[i + 1] + 1e-12
    for k in range(p.num_steps):
        assert WalkInPlaceSample(p, feet, p.touch_down_s(k) - 1e-6)["step_count"] == k
        assert WalkInPlaceSample(p, feet, p.touch_down_s(k) + 1e-6)["step_count"] == k + 1


def test_zero_steps_only_sways(feet):
    """num_steps = 0: the sway ramps in and out, no foot ever lifts, the count stays 0."""
    p = Short(num_steps=0)
    trajectory = WalkInPlaceTrajectory(p, feet, Grid(p, dt=2e-3))
    lift_l, lift_r = Lifts(trajectory, feet)
    assert np.all(lift_l == 0) and np.all(lift_r == 0)
    assert np.all(trajectory["step_count"] == 0)
    assert np.all(trajectory["support_phase"] == DOUBLE_SUPPORT)
    assert np.max(np.abs(trajectory["com_offset"][:, 1])) > 0.0


def test_block_ports_and_difference_equation(feet):
    """No inputs, the six output ports of the contract, one periodic update at the period."""
    for period_s in (0.001, 0.004):
        system = WalkInPlacePattern(Short(), period_s, feet)
        assert system.IsDifferenceEquationSystem() == (True, period_s)
        assert system.num_input_ports() == 0
        assert [(system.get_output_port(i).get_name(), system.get_output_port(i).size())
                for i in range(system.num_output_ports())] == list(OUTPUTS)
        assert system.period_s() == period_s
        assert system.total_duration_s() == Short().total_duration_s()
        np.testing.assert_array_equal(system.standing_foot_poses(), feet)


def test_block_tick_n_outputs_the_sample_at_n_periods(feet):
    """With the counter at n the outputs are the sample at n·period_s; the update stores n + 1."""
    period_s = 0.002
    p = Short()
    system = WalkInPlacePattern(p, period_s, feet)
    context = system.CreateDefaultContext()
    for n in (0, 150, 700, 751, 1000, 1234, 2600):
        context.SetDiscreteState(0, [float(n)])
        sample = WalkInPlaceSample(p, feet, n * period_s)
        for name, _ in SAMPLED:
            np.testing.assert_array_equal(system.GetOutputPort(name).Eval(context),
                                          np.atleast_1d(sample[name]))
        update = system.EvalUniquePeriodicDiscreteUpdate(context)
        assert update.get_vector(0).GetAtIndex(0) == n + 1


def test_simulated_block_reproduces_the_sample_tick_by_tick(feet):
    """Simulated in a Diagram, loggers at the period see WalkInPlaceSample at every tick."""
    period_s = 0.001
    p = Short()
    builder = DiagramBuilder()
    system = builder.AddNamedSystem("gait", WalkInPlacePattern(p, period_s, feet))
    loggers = {name: LogVectorOutput(system.GetOutputPort(name), builder, period_s)
               for name, _ in OUTPUTS}
    diagram = builder.Build()
    simulator = Simulator(diagram)
    end_s = p.total_duration_s() + 0.2
    simulator.AdvanceTo(end_s)
    context = simulator.get_context()
    logs = {name: logger.FindLog(context) for name, logger in loggers.items()}
    times = logs["com_offset"].sample_times()
    assert len(times) == int(round(end_s / period_s)) + 1
    np.testing.assert_allclose(np.diff(times), period_s, rtol=1e-9)
    expected = WalkInPlaceTrajectory(p, feet, times)
    for name, size in SAMPLED:
        data = logs[name].data().T
        np.testing.assert_allclose(data, np.reshape(expected[name], (len(times), size)),
                                   rtol=0, atol=1e-12, err_msg=name)
    # The pattern did happen in the log: every step completed, both feet lifted.
    assert logs["step_count"].data()[0, -1] == p.num_steps
    assert np.max(logs["foot_pose_l"].data()[6]) == pytest.approx(p.lift_height_m, abs=1e-5)
    assert np.max(logs["foot_pose_r"].data()[6]) == pytest.approx(p.lift_height_m, abs=1e-5)


def test_autodiff_conversion_gives_the_same_values(feet):
    """ToAutoDiffXd() works: the same values as the float block; d(n + 1)/dn = 1 for the clock."""
    p = Short()
    system = WalkInPlacePattern(p, 0.001, feet)
    ad_systems = (system.ToAutoDiffXd(), system.ToScalarType[AutoDiffXd]())
    assert isinstance(ad_systems[0], WalkInPlacePattern_[AutoDiffXd])
    context = system.CreateDefaultContext()
    for ad_system in ad_systems:
        assert ad_system.IsDifferenceEquationSystem() == (True, 0.001)
        ad_context = ad_system.CreateDefaultContext()
        for n in (0, 1500, 1650, 2000, 3900):
            context.SetDiscreteState(0, [float(n)])
            ad_context.SetDiscreteState(0, [AutoDiffXd(float(n), np.array([1.0]))])
            for name, _ in SAMPLED:
                ad_value = ad_system.GetOutputPort(name).Eval(ad_context)
                np.testing.assert_array_equal([x.value() for x in ad_value],
                                              system.GetOutputPort(name).Eval(context))
            update = ad_system.EvalUniquePeriodicDiscreteUpdate(ad_context).get_vector(0)
            next_n = update.GetAtIndex(0)
            assert next_n.value() == n + 1
            np.testing.assert_array_equal(next_n.derivatives(), [1.0])


def test_equilibrium_offset_places_the_pendulum_com_at_the_sway(feet):
    """equilibrium_offset is eq. 25 inverted: a pendulum of length l at those angles has its COM
    at the pattern's lateral offset (x = z tan θy, y = −z tan θx, z = l / sqrt(1 + tan²θx + tan²θy)).
    """
    p = Short()
    length_m = 0.3355
    system = WalkInPlacePattern(p, 0.001, feet, length_m)
    context = system.CreateDefaultContext()
    seen = 0.0
    for t in np.linspace(0.0, p.total_duration_s(), 97):
        context.get_mutable_discrete_state(0).SetFromVector([round(t / 0.001)])
        angles = system.GetOutputPort("equilibrium_offset").Eval(context)
        offset = system.GetOutputPort("com_offset").Eval(context)
        tan_x, tan_y = np.tan(angles)
        z = length_m / np.sqrt(1.0 + tan_x ** 2 + tan_y ** 2)
        np.testing.assert_allclose([z * tan_y, -z * tan_x], offset[:2], atol=1e-12)
        seen = max(seen, abs(angles[0]))
    assert seen > 0.1  # the sway was exercised (≈ asin(0.058 / 0.3355))
    with pytest.raises(ValueError, match="pendulum_length_m"):
        WalkInPlacePattern(p, 0.001, feet, 0.1)


# --- the walking additions (README "Walking in place"); every expected value is recomputed
# here from the stated equations, not read from the blocks.
# ---------------------------------------------------------------------------------------------
# The planned support weight.

def Pattern(**kwargs):
    values = dict(step_time_s=1.0, double_support_fraction=0.3, num_steps=4, start_time_s=1.0,
                  start_ramp_s=1.6, stop_ramp_s=1.6, first_swing="right")
    values.update(kwargs)
    return WalkInPlaceParams(**values)


def test_planned_weight_is_half_standing_one_or_zero_on_one_foot():
    """The planned weight share is ½ standing, 1 or 0 in single support, within [0, 1]."""
    p = Pattern()
    feet = np.tile([1.0, 0, 0, 0, 0, 0, 0], (2, 1))
    for t in np.arange(0.0, p.total_duration_s() + 1.0, 0.005):
        w = PlannedLeftSupportWeight(p, t)
        phase = WalkInPlaceSample(p, feet, t)["support_phase"]
        assert 0.0 <= w <= 1.0
        if phase == 1.0:  # left stance (right swings)
            assert w == 1.0
        elif phase == 2.0:
            assert w == 0.0
        if t < p.walk_start_s() or t >= p.walk_end_s():
            assert w == 0.5


def test_planned_weight_is_smooth_and_moves_across_double_support():
    """The planned weight moves smoothly across each double support, ½ half-way through."""
    p = Pattern()
    t = np.arange(p.walk_start_s() - 0.5, p.total_duration_s(), 1e-4)
    w = np.array([PlannedLeftSupportWeight(p, s) for s in t])
    assert np.max(np.abs(np.diff(w))) < 5e-3  # continuous (quintic smoothstep, no jump)
    # Half-way through the double support between step 0 (left stance) and step 1 (right):
    t_mid = 0.5 * (p.touch_down_s(0) + p.lift_off_s(1))
    assert PlannedLeftSupportWeight(p, t_mid) == pytest.approx(0.5)
    # Before the first lift-off it rises from 0.5 towards the first stance foot (left).
    assert PlannedLeftSupportWeight(p, p.walk_start_s() + 0.5 * 0.5 * p.double_support_s()) \
        == pytest.approx(0.75)


def test_pattern_block_outputs_the_planned_weight():
    """The block's support_weight_l at tick n is PlannedLeftSupportWeight at n·period_s."""
    p = Pattern(first_swing="left")
    feet = StandingFootPoses(StandingJointPositions(MakeComanPlant(), StandingPose()))
    block = WalkInPlacePattern(p, WALK_PERIOD_S, feet)
    context = block.CreateDefaultContext()
    for n in (0, 2700, 3200, 3500, 4200):
        context.SetDiscreteState([float(n)])
        assert block.GetOutputPort("support_weight_l").Eval(context)[0] == pytest.approx(
            PlannedLeftSupportWeight(p, n * WALK_PERIOD_S))


def test_swing_weights_rise_in_the_swing_hold_to_touch_down_and_fall_in_double_support():
    """PlannedSwingWeights: only the swinging foot's weight is non-zero; 0 → 1 over the first half
    of its swing, 1 at the planned touch-down, 1 → 0 over the double support that follows; 0 for
    both while standing; continuous.
    """
    p = Pattern()
    feet = np.tile([1.0, 0, 0, 0, 0, 0, 0], (2, 1))
    t = np.arange(0.0, p.total_duration_s() + 0.5, 1e-3)
    w = np.array([PlannedSwingWeights(p, s) for s in t])
    assert np.all((w >= 0.0) & (w <= 1.0))
    assert np.max(np.abs(np.diff(w, axis=0))) < 1e-2  # no jump (quintic smoothsteps)
    assert np.all(np.min(w, axis=1) == 0.0)  # never both feet at once
    standing = (t < p.walk_start_s()) | (t > p.walk_end_s() + p.double_support_s())
    assert np.all(w[standing] == 0.0)
    for k in range(p.num_steps):
        side = 0 if p.swing_side(k) == "left" else 1
        t_off, t_down = p.lift_off_s(k), p.touch_down_s(k)
        half = 0.5 * p.single_support_s()
        assert PlannedSwingWeights(p, t_off)[side] == 0.0
        assert PlannedSwingWeights(p, t_off + 0.5 * half)[side] == pytest.approx(0.5)
        assert PlannedSwingWeights(p, t_off + half)[side] == pytest.approx(1.0, abs=1e-9)
        assert PlannedSwingWeights(p, t_down - 1e-6)[side] == 1.0
        assert PlannedSwingWeights(p, t_down + 0.5 * p.double_support_s())[side] == \
            pytest.approx(0.5)
        assert PlannedSwingWeights(p, t_down + p.double_support_s())[side] == 0.0
        # While the foot is up its weight is the one non-zero one, and its phase says so.
        phase = WalkInPlaceSample(p, feet, t_off + half)["support_phase"]
        assert phase == (RIGHT_SUPPORT if side == 0 else LEFT_SUPPORT)
    assert all(PlannedSwingWeights(Pattern(num_steps=0), s) == (0.0, 0.0) for s in t[::100])
