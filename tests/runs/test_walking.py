"""Walking in place (Exp. V): scenarios, the closed loop with the pattern, and its metrics."""

import numpy as np
import pytest

from coman_drake.extensions import EXTENSIONS
from coman_drake.extensions.stopping_step import SettleStep
from coman_drake.runs.experiments import (
    EXPERIMENTS,
    ApplyBaseline,
    LoadExperiment,
    RunExperiment,
)
from coman_drake.runs.metrics import (
    LandingRegularity,
    MeasuredSteps,
    PhaseAveragedForce,
    WalkingMetrics,
)
from coman_drake.scenario import LoadScenario, Scenario, ScenarioError
from coman_drake.stabilizer.gait import StepsLifted


def test_exp5_scenarios_load_with_the_papers_walking_gains():
    """The three exp5 scenarios walk with §3.5's gains and cut-off and the walking preset."""
    for name, platform_axis, extreme_deg in (("exp5", None, 0.0), ("exp5-sagittal", "pitch", -20.0),
                                             ("exp5-lateral", "roll", -15.0)):
        assert EXPERIMENTS[name][1] == "no_stabilizer"
        sc = LoadExperiment(name)
        assert sc.walking.enabled
        assert sc.controller.admittance.desired_stiffness == [800.0, 110.0]  # §3.5
        assert sc.controller.admittance.desired_damping == [400.0, 80.0]
        assert sc.controller.terrain.cutoff_hz[0] == 2.0  # lateral cut-off, §3.5
        # Ours: every extension on (the walking preset).
        active = sc.controller.ActiveExtensions()
        assert sc.controller.extensions == ["walking"] and active == tuple(EXTENSIONS)
        # The COM filter: eq. 5 meets the measurement with q0 through the same 3 Hz low-pass.
        assert "com_filter" in active and sc.controller.com_filter.cutoff_hz == 3.0
        assert sc.controller.com_filter.match_equilibrium
        assert sc.duration_s >= sc.walking.pattern.total_duration_s()
        assert sc.walking.pattern.num_steps >= 20
        # The swing-sole levelling, and the stopping step (whose glide ends inside the run:
        # total_duration_s() <= duration_s, above).
        assert "swing_levelling" in active and "stopping_step" in active
        assert StepsLifted(sc.walking.pattern, SettleStep()) == sc.walking.pattern.num_steps + 1
        if platform_axis is not None:
            motion = getattr(sc.platform, platform_axis)
            assert min(motion.angles_deg) == extreme_deg


def test_walking_configuration_errors_name_the_field():
    """A walking field out of range or an unknown walking key is refused, naming the field."""
    with pytest.raises(ScenarioError, match="walking.pattern.step_time_s"):
        LoadScenario("walking: {enabled: true, pattern: {step_time_s: -1.0}}")
    with pytest.raises(ScenarioError, match="walking.pattern.double_support_fraction"):
        LoadScenario("walking: {pattern: {double_support_fraction: 1.5}}")
    with pytest.raises(ScenarioError):
        LoadScenario("walking: {enabled: true, stride_m: 0.1}")  # unknown key


def test_walking_metrics_on_a_synthetic_log():
    """grf_z_oscillation_N is the spread about the cycle average: a periodic force plus noise of
    known standard deviation gives that deviation; a purely periodic force gives ~0.
    """
    sc = Scenario()
    sc.walking.enabled = True
    p = sc.walking.pattern
    t = np.arange(0.0, p.total_duration_s(), 0.005)
    cycle = 2.0 * p.step_time_s
    periodic = 78.0 + 60.0 * np.sin(2 * np.pi * (t - p.walk_start_s()) / cycle)
    rng = np.random.default_rng(3)
    noise = rng.normal(0.0, 4.0, size=(2, t.size))
    log = {"t": t, "imu_rpy": np.column_stack([0.01 * np.sin(t), -0.02 * np.cos(t), 0 * t]),
           "step_count": np.minimum(np.floor(np.maximum(t - p.walk_start_s(), 0) /
                                             p.step_time_s), p.num_steps)[:, None]}
    log["force_z_l"], log["force_z_r"] = periodic[:, None], (156.0 - periodic)[:, None]
    # COPs: the left sole's at its centre, the right one's at x = 2 cm, except one sample in
    # ten of the walking phase on its toe edge (x = 12.8 cm, within 5 mm of SOLE_X_RANGE_M).
    walking = (t >= p.walk_start_s()) & (t < p.walk_end_s())
    cop_r = np.tile([0.02, 0.0], (t.size, 1))
    toe = walking & (np.arange(t.size) % 10 == 0)
    cop_r[toe, 0] = 0.128
    log["cop_l"], log["cop_r"] = np.zeros((t.size, 2)), cop_r
    log["sensor_position_l"] = np.tile([0.0, 0.07, -0.065], (t.size, 1))
    log["sensor_position_r"] = np.tile([0.0, -0.07, -0.065], (t.size, 1))
    log["true_platform_pose_W"] = np.tile([1.0, 0, 0, 0, 0, 0, 0], (t.size, 1))
    log["true_sole_pose_l_W"] = np.tile([1.0, 0, 0, 0, 0, 0.07, 0], (t.size, 1))
    log["true_sole_pose_r_W"] = np.tile([1.0, 0, 0, 0, 0, -0.07, 0], (t.size, 1))
    m = WalkingMetrics(log, sc)
    loaded = [log[f"force_z_{s}"][walking, 0] > 10.0 for s in "lr"]
    assert m["cop_at_sole_edge_fraction"] == pytest.approx(
        np.sum(toe[walking] & loaded[1]) / (np.sum(loaded[0]) + np.sum(loaded[1])))
    net_x = (156.0 - periodic) * cop_r[:, 0] / 156.0  # Σ f_k x_k / Σ f_k, left at x = 0
    assert m["cop_x_range_m"] == pytest.approx([net_x[walking].min(), net_x[walking].max()])
    assert m["grf_z_oscillation_N"] < 0.5
    assert m["grf_z_gait_amplitude_N"] == pytest.approx(60.0, rel=0.02)  # the sine's amplitude
    assert m["steps_planned"] == p.num_steps
    assert m["steps"] == 0  # the plan counts steps; this log never unloads a foot (F_z ≥ 18 N)
    log["force_z_l"] = (periodic + noise[0])[:, None]
    log["force_z_r"] = (156.0 - periodic + noise[1])[:, None]
    assert WalkingMetrics(log, sc)["grf_z_oscillation_N"] == pytest.approx(4.0, rel=0.1)
    np.testing.assert_allclose(m["torso_roll_range_deg"], np.degrees([np.min(0.01 * np.sin(t)),
                                                                       np.max(0.01 * np.sin(t))]))


def _impact_walk_log(sc, spike_N):
    """A walking log at 5 ms with a 1 ms tick log beside it: a periodic load transfer plus, in
    every cycle at the same phase, a one-tick impact of ``spike_N`` on the left foot.
    """
    p = sc.walking.pattern
    dt_tick = sc.control_period_s
    t_tick = np.round(np.arange(0.0, p.total_duration_s(), dt_tick), 9)
    cycle = 2.0 * p.step_time_s
    f_l = 78.0 + 60.0 * np.sin(2 * np.pi * (t_tick - p.walk_start_s()) / cycle)
    n_cycle = int(round(cycle / dt_tick))
    k0 = int(round(p.walk_start_s() / dt_tick)) + n_cycle // 3
    f_l[k0::n_cycle] += spike_N  # the impact: the same tick of every cycle
    f_r = 156.0 - f_l + spike_N * (np.arange(t_tick.size) % n_cycle == (k0 % n_cycle))
    every = int(round(sc.analysis.log_period_s / dt_tick))
    t = t_tick[::every]
    log = {"t": t, "imu_rpy": np.zeros((t.size, 3)),
           "step_count": np.minimum(np.floor(np.maximum(t - p.walk_start_s(), 0) /
                                             p.step_time_s), p.num_steps)[:, None],
           "force_z_l": f_l[::every, None], "force_z_r": f_r[::every, None],
           "force_z_tick": np.column_stack([f_l, f_r]), "t_tick": t_tick,
           "cop_l": np.zeros((t.size, 2)), "cop_r": np.zeros((t.size, 2)),
           "sensor_position_l": np.tile([0.0, 0.07, -0.065], (t.size, 1)),
           "sensor_position_r": np.tile([0.0, -0.07, -0.065], (t.size, 1)),
           "true_platform_pose_W": np.tile([1.0, 0, 0, 0, 0, 0, 0], (t.size, 1)),
           "true_sole_pose_l_W": np.tile([1.0, 0, 0, 0, 0, 0.07, 0], (t.size, 1)),
           "true_sole_pose_r_W": np.tile([1.0, 0, 0, 0, 0, -0.07, 0], (t.size, 1))}
    return log


def test_grf_oscillation_does_not_alias_an_identical_impact_in_every_cycle():
    """The same one-tick impact in every cycle is no cycle-to-cycle variability. With a cycle of
    1733 ticks (not a multiple of the 5 ms log period) one logged sample per bin catches the
    impact in some cycles and not in others: the former measure reads 6 N, the
    window mean of the tick log reads none (the beat every 5 cycles on training
    seed 3 was this).
    """
    sc = Scenario()
    sc.walking.enabled = True
    sc.walking.pattern.step_time_s = 0.8665
    m = WalkingMetrics(_impact_walk_log(sc, 400.0), sc)
    assert m["grf_z_oscillation_N"] < 1e-6
    assert m["grf_z_oscillation_sampled_N"] > 5.0  # 6.1 N: 400 N in one bin of 347, 1 cycle in 5
    # Without a tick log the same 5 ms samples give the sampled figure's aliasing back.
    log = _impact_walk_log(sc, 400.0)
    del log["force_z_tick"], log["t_tick"]
    assert WalkingMetrics(log, sc)["grf_z_oscillation_N"] > 3.0
    # Without the impact both measures agree that the force repeats.
    m0 = WalkingMetrics(_impact_walk_log(sc, 0.0), sc)
    assert m0["grf_z_oscillation_N"] < 1e-6 and m0["grf_z_oscillation_sampled_N"] < 0.5
    assert m["grf_z_gait_amplitude_N"] > m0["grf_z_gait_amplitude_N"] == pytest.approx(60.0, rel=0.01)



def test_grf_drift_diagnostics_separate_a_slow_drift_from_cycle_to_cycle_noise():
    """The acceptance measure reads any slow change between cycles as variability; the
    diagnostics tell it apart (README). A plate pitching steadily scales the normal
    force by cos: the measure sees it, the plate part explains all of it and the neighbouring-
    cycle measure, which removes a drift linear over three cycles, reads none. Cycle-to-cycle
    noise instead is read alike by the measure and the neighbouring-cycle measure, and not at
    all by the plate part.
    """
    sc = Scenario()
    sc.walking.enabled = True
    sc.walking.pattern.step_time_s = 0.8665
    p = sc.walking.pattern
    flat = _impact_walk_log(sc, 0.0)
    t, t_tick = flat["t"], flat["t_tick"]
    pitch = np.radians(20.0) * np.clip((t - p.walk_start_s()) / (p.walk_end_s() - p.walk_start_s()), 0, 1)
    tilted = dict(flat, true_platform_angles=np.column_stack([np.zeros_like(t), pitch]))
    cos = np.cos(np.interp(t_tick, t, pitch))
    tilted["force_z_tick"] = flat["force_z_tick"] * cos[:, None]
    m = WalkingMetrics(tilted, sc)
    cycles = len(m["grf_z_oscillation_per_cycle_N"])
    assert cycles == int((p.walk_end_s() - p.walk_start_s()) // (2 * p.step_time_s)) >= 3
    assert m["grf_z_oscillation_N"] > 1.0  # 78 N mean, 0-20° of cos over the walk: 1.6 N
    assert m["grf_z_oscillation_plate_N"] == pytest.approx(m["grf_z_oscillation_N"], rel=0.02)
    assert m["grf_z_oscillation_local_N"] < 0.05 * m["grf_z_oscillation_N"]
    # The first and last cycles sit furthest from the average cycle.
    per = m["grf_z_oscillation_per_cycle_N"]
    assert per[0] > per[cycles // 2] < per[-1]
    # Flat plate, independent noise on every cycle: both measures read it, the plate none.
    rng = np.random.default_rng(1)
    noisy = dict(flat, true_platform_angles=np.zeros((t.size, 2)))
    n_cycle = int(round(2 * p.step_time_s / sc.control_period_s))
    jitter = np.repeat(rng.normal(0.0, 3.0, (t_tick.size // n_cycle + 1, 2)), n_cycle, axis=0)
    noisy["force_z_tick"] = flat["force_z_tick"] + jitter[:t_tick.size]
    m = WalkingMetrics(noisy, sc)
    assert m["grf_z_oscillation_plate_N"] < 1e-9
    assert m["grf_z_oscillation_local_N"] == pytest.approx(m["grf_z_oscillation_N"], rel=0.2)
    # Without the plate's angles there is no plate part; with two cycles no neighbours.
    assert WalkingMetrics(flat, sc)["grf_z_oscillation_plate_N"] is None


def _landing_log(lag_ms, impact_N, pitch_rad, step_s=1.0, steps=24):
    """Steps alternating left / right, each single support [0.15, 0.85) of a step; the swing
    foot lands ``lag_ms[i]`` after its planned end with a one-tick ``impact_N[i]``, then
    carries 80 N. 5 ms log, 1 ms ticks; the plate pitches by ``pitch_rad[i]`` at step i.
    """
    ts = np.round(np.arange(0.0, steps * step_s + 1.0, 0.001), 9)
    t = ts[::5]
    phase = np.zeros(t.size)
    force = np.full((ts.size, 2), 80.0)
    pitch = np.zeros(t.size)
    for i in range(steps):
        k = i % 2  # the left foot swings on even steps (support_phase 2: the right stands)
        on = (t >= i * step_s + 0.15 * step_s) & (t < i * step_s + 0.85 * step_s)
        phase[on] = 2 if k == 0 else 1
        end = t[np.flatnonzero(on)[-1]]
        touch = end + 1e-3 * lag_ms[i]
        force[(ts >= i * step_s + 0.15 * step_s) & (ts < touch), k] = 0.0
        force[np.searchsorted(ts, touch - 1e-9), k] = impact_N[i]
        pitch[t >= i * step_s] = pitch_rad[i]
    return {"t": t, "t_tick": ts, "force_z_tick": force, "support_phase": phase[:, None],
            "true_platform_angles": np.column_stack([np.zeros(t.size), pitch])}


def test_landing_regularity_is_measured_about_a_smooth_function_of_the_plate_angle():
    """Landings whose lag and impact follow the plate's pitch smoothly are regular (residuals
    ~0 however far they move); a random jitter on top is read as its own size; a still plate
    gives the plain spread, not an overfit on the angles' noise.
    """
    steps = 24
    pitch = np.radians(np.linspace(0.0, -20.0, steps))
    deg = np.degrees(pitch)
    lag = -100.0 + 1.1 * deg - 0.02 * deg ** 2  # -100 ms on flat ground, -130 ms at -20°
    impact = 320.0 + 5.0 * deg  # 320 N to 220 N
    m = LandingRegularity(_landing_log(lag, impact, pitch), 0.0, float(steps))
    assert m["landing_lag_residual_ms"] == [pytest.approx(0.0, abs=0.5)] * 2
    assert m["landing_impact_residual_N"] == [pytest.approx(0.0, abs=1e-6)] * 2
    assert m["landing_impact_range_N"][0] == pytest.approx([220.0 + 5.0 * 20 / 23, 320.0], abs=1.0)
    rng = np.random.default_rng(3)
    jitter = rng.normal(0.0, 6.0, steps)
    shocks = rng.normal(0.0, 40.0, steps)
    m = LandingRegularity(_landing_log(lag + jitter, impact + shocks, pitch), 0.0, float(steps))
    for k in range(2):  # 12 landings per foot, 6 terms fitted: the residual reads less
        assert 2.0 < m["landing_lag_residual_ms"][k] < 8.0
        assert 15.0 < m["landing_impact_residual_N"][k] < 50.0
    still = _landing_log(lag + jitter, impact + shocks, 1e-7 * rng.normal(size=steps))
    m = LandingRegularity(still, 0.0, float(steps))
    for k in range(2):
        assert m["landing_impact_residual_N"][k] == pytest.approx(
            np.std((impact + shocks)[k::2]), rel=1e-6)
    assert LandingRegularity(still, 0.0, 5.0)["landing_lag_residual_ms"] == [None, None]
    del still["force_z_tick"]
    assert LandingRegularity(still, 0.0, float(steps))["landing_impact_range_N"] == [None, None]

def test_phase_averaged_force_means_and_errors():
    """Each window holds the force's mean over it (a tick-held signal, exactly); white noise at
    the tick rate averages down by the square root of the ticks per window; bad input fails.
    """
    t = np.arange(0.0, 4.0, 0.001)
    ramp = PhaseAveragedForce(t, t, 0.5, 1.0, 3, 0.25)  # f = t held over each tick
    assert ramp.shape == (3, 4)
    np.testing.assert_allclose(ramp[0], [0.6245, 0.8745, 1.1245, 1.3745], atol=1e-9)
    noise = np.random.default_rng(0).normal(0.0, 4.0, t.size)
    avg = PhaseAveragedForce(t, noise, 0.0, 1.0, 4, 0.005)
    assert np.std(avg) == pytest.approx(4.0 / np.sqrt(5), rel=0.1)
    with pytest.raises(ValueError, match="outside the log"):
        PhaseAveragedForce(t, t, 0.5, 1.0, 4, 0.25)
    with pytest.raises(ValueError, match="period_s"):
        PhaseAveragedForce(t, t, 0.0, -1.0, 1, 0.25)
    with pytest.raises(ValueError, match="same length"):
        PhaseAveragedForce(t, t[:-1], 0.0, 1.0, 1, 0.25)


@pytest.fixture(scope="module")
def short_walk():
    sc = LoadExperiment("exp5")
    p = sc.walking.pattern
    sc.duration_s = p.touch_down_s(2) + 0.3  # three steps
    return sc, RunExperiment(sc)


def test_exp5_short_run_takes_steps_without_falling(short_walk):
    """A short exp5 run takes its three planned steps, each lifted, without falling."""
    sc, (metrics, log) = short_walk
    assert not metrics["fell"], metrics["fall_reason"]
    # Measured from the plant (unload, lift ≥ 5 mm, reload), as planned; each swing lifted.
    assert metrics["steps"] == metrics["steps_planned"] == 3
    assert metrics["swings"] == 3 and metrics["swing_clearance_min_m"] > 0.010
    for key in ("torso_roll_range_deg", "torso_pitch_range_deg"):
        assert metrics[key] is not None
    # One and a half step pairs: a single complete cycle is its own average, so there is no
    # cycle-to-cycle variability to report (a fallen run's single cycle used to read 0.0 N).
    assert metrics["grf_z_oscillation_N"] is None and metrics["grf_z_oscillation_sampled_N"] is None
    # The tick-rate force log (for the GRF variability) holds the same forces as the 5 ms log.
    every = int(round(sc.analysis.log_period_s / sc.control_period_s))
    assert log["force_z_tick"].shape == (log["t_tick"].size, 2)
    np.testing.assert_allclose(log["t_tick"][::every][:log["t"].size], log["t"], atol=1e-9)
    np.testing.assert_allclose(log["force_z_tick"][::every][:log["t"].size, 0],
                               log["force_z_l"][:, 0])
    # The weight shifts onto the stance sole and the swing sole rises: unloaded, at least 1 cm
    # (measured ~18 mm of the planned 2 cm; with the double-support sag offset on the swing leg
    # it rose 3-4 mm and still carried ~20 N, README).
    p = sc.walking.pattern
    t = log["t"]
    for k in range(3):
        mid = 0.5 * (p.lift_off_s(k) + p.touch_down_s(k))
        i = int(np.searchsorted(t, mid))
        swing = "r" if p.swing_side(k) == "right" else "l"
        stance = "l" if swing == "r" else "r"
        assert log[f"force_z_{swing}"][i, 0] < 2.0
        assert log[f"force_z_{stance}"][i, 0] > 140.0
        assert log[f"true_sole_pose_{swing}_W"][i, 6] > 0.010
    # The measured COM sways with the plan (toward the stance foot, most of the amplitude).
    lateral = log["com_B"][:, 1]
    assert np.max(lateral) > 0.6 * p.sway_amplitude_m
    assert np.min(lateral) < -0.6 * p.sway_amplitude_m


def test_walking_figure_is_written(short_walk, tmp_path):
    """PlotWalking draws a walking run's figure."""
    from coman_drake.plotting import PlotWalking

    sc, (metrics, log) = short_walk
    path = PlotWalking([(sc.name, log, metrics)], tmp_path / "exp5.png", title="exp5")
    assert path.stat().st_size > 20000


@pytest.mark.parametrize("name, axis", [("exp5-sagittal", 1), ("exp5-lateral", 0)])
def test_exp5_slope_runs_shortened(name, axis):
    """The first 9 s of the slope runs (the platform at −16.7° about y / −12.5° about x): the
    stabilised robot walks on without falling — every planned step measured on the plant, the
    soles lifted clear of the tilting plate — the torso stays upright within the acceptance
    (pitch ±5° / roll ±10°, here well inside) and the estimate follows the platform.
    """
    sc = LoadExperiment(name)
    sc.duration_s = 9.0
    metrics, log = RunExperiment(sc)
    assert not metrics["fell"], metrics["fall_reason"]
    walking = WalkingMetrics(log, sc)
    assert walking["steps"] >= 6 and walking["steps"] == walking["steps_planned"]
    assert walking["swing_clearance_min_m"] >= 0.005
    key = "torso_pitch_range_deg" if axis == 1 else "torso_roll_range_deg"
    assert max(abs(v) for v in walking[key]) < 5.0
    platform = log["true_platform_angles"][:, axis]
    assert np.min(platform) < np.radians(-12.0)  # the slope really changed
    lag = np.abs(log["terrain_inclination"][:, axis] - platform)
    assert np.degrees(np.max(lag[log["t"] > 2.0])) < 2.0


def test_exp5_sagittal_baseline_steps_are_measured():
    """The unstabilised baseline on the pitching slope (first 9 s): its steps too are counted
    from the plant, and its swing clearance is measured against the tilting plate.
    """
    sc = ApplyBaseline(LoadExperiment("exp5-sagittal"), "no_stabilizer")
    sc.duration_s = 9.0
    metrics, log = RunExperiment(sc)
    walking = WalkingMetrics(log, sc)
    assert metrics["steps"] == walking["steps"]
    assert walking["swings"] >= walking["steps"] >= 1
    # Independent check of the count: the reload times of the steps are touch-downs of a sole
    # that was at least 5 mm above the plate within the preceding swing.
    assert walking["steps"] == len(MeasuredSteps(log, sc.analysis.contact_force_min_N)[
        "step_times_s"])
    if not metrics["fell"]:
        assert walking["steps"] == walking["steps_planned"]


@pytest.mark.slow  # a long check (30 s of walking, twice): `python -m pytest -m slow`
def test_exp5_flat_stabiliser_reduces_the_grf_oscillation_and_the_edge_loading():
    """Exp. V's headline (Fig. 16): on the flat platform the stabiliser lowers the cycle-to-cycle
    oscillation of the vertical GRF below the unstabilised baseline's, both walking every step
    (the first 9 s: three complete step pairs). It loads the sole edges less than the baseline
    too, and that is the matched equilibrium's doing (the COM filter's ``match_equilibrium``):
    with eq. 5's q0 raw (the former walking law) the stabilised soles sit on an edge more often
    than the baseline's (measured with the swing-sole levelling 24 % / 25 %, former law 37 %;
    GRF 2.23 / 3.86 N).
    """
    sc = LoadExperiment("exp5")
    sc.duration_s = 9.0
    m, _ = RunExperiment(sc)
    mb, _ = RunExperiment(ApplyBaseline(sc, "no_stabilizer"))
    assert not m["fell"] and not mb["fell"]
    assert m["steps"] == m["steps_planned"] and mb["steps"] == mb["steps_planned"]
    assert m["grf_z_oscillation_N"] < mb["grf_z_oscillation_N"]
    assert m["grf_z_oscillation_sampled_N"] < mb["grf_z_oscillation_sampled_N"]
    assert m["cop_at_sole_edge_fraction"] < mb["cop_at_sole_edge_fraction"]
    raw = LoadExperiment("exp5")
    raw.duration_s = 9.0
    raw.controller.com_filter.match_equilibrium = False
    mr, _ = RunExperiment(raw.validate())
    assert not mr["fell"] and mr["steps"] == mr["steps_planned"]
    assert mr["cop_at_sole_edge_fraction"] > mb["cop_at_sole_edge_fraction"]
    # The gait-locked amplitude is the load transfer itself (about half the weight per foot),
    # the same with and without the stabiliser within 20 %.
    assert m["grf_z_gait_amplitude_N"] == pytest.approx(mb["grf_z_gait_amplitude_N"], rel=0.2)


def test_touchdown_timing_measures_each_landing_against_the_planned_end_of_its_swing():
    """Phases 0, 1 (left stance: the right foot swings), 0, 2 of 0.5 s each; the right foot
    lands 40 ms before each of its planned swing ends, the left one alternately 10 and 50 ms
    after (its swings end at 2, 4, 6, 8 s): mean −40 / +30 ms, std 0 / 20 ms.
    """
    from coman_drake.runs.metrics import TouchdownTiming
    dt = 0.001
    t = np.arange(0.0, 9.0, dt)
    phase = np.array([0, 1, 0, 2])[((t + 1e-9) // 0.5).astype(int) % 4]
    f_l, f_r = np.full(t.size, 80.0), np.full(t.size, 80.0)
    ends = {"l": [], "r": []}
    for k in range(16):
        side = "r" if k % 4 == 1 else "l" if k % 4 == 3 else None
        if side is None:
            continue
        begin, end = 0.5 * k, 0.5 * (k + 1)
        lag = -0.04 if side == "r" else (0.01 if (k // 4) % 2 == 0 else 0.05)
        force = f_r if side == "r" else f_l
        force[(t >= begin) & (t < end + lag)] = 0.0
        ends[side].append(end)
    log = {"t": t, "support_phase": phase[:, None].astype(float),
           "force_z_l": f_l[:, None], "force_z_r": f_r[:, None]}
    m = TouchdownTiming(log, 1.0, 8.5)
    assert m["touchdown_lag_mean_ms"][1] == pytest.approx(-40.0, abs=1.5)
    assert m["touchdown_lag_std_ms"][1] == pytest.approx(0.0, abs=0.5)
    assert m["touchdown_lag_mean_ms"][0] == pytest.approx(30.0, abs=1.5)
    assert m["touchdown_lag_std_ms"][0] == pytest.approx(20.0, abs=0.5)
    assert m["touchdown_rebound_fraction"] == [0.0, 0.0]
    assert m["first_contact_lag_mean_ms"] == pytest.approx(m["touchdown_lag_mean_ms"], abs=1e-9)
    # A rebound: the left foot, whose swing ends at 4 s and which lands firmly at 4.05 s,
    # touches at 3.99 s (20 N for 10 ms) and lifts off again: first-contact lags 10, −10, 10, 50.
    f_l[(t >= 3.99) & (t < 4.0)] = 20.0
    rebound = TouchdownTiming(log, 1.0, 8.5)
    assert rebound["touchdown_rebound_fraction"] == [0.25, 0.0]
    assert rebound["touchdown_lag_mean_ms"][0] == pytest.approx(30.0, abs=1.5)
    assert rebound["first_contact_lag_mean_ms"][0] == pytest.approx(15.0, abs=1.5)
    assert all(v == [None, None] for v in TouchdownTiming({"t": t}, 1.0, 8.5).values())
