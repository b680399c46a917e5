"""The metrics of DESIGN.md §5 (coman_drake.runs.metrics) on hand-made logs and polygons."""

import json

import numpy as np
import pytest

from coman_drake.runs.metrics import (
    ComputeMetrics,
    MeasuredSteps,
    SettleTime,
    StrictJson,
    SupportMargin,
)
from coman_drake.runs.support import _convex_hull
from coman_drake.scenario import LoadScenario, Scenario


def test_support_margin_inside_outside():
    """The signed distance to a convex polygon is positive inside and negative outside."""
    hull = _convex_hull(np.array([[0, 0], [1, 0], [1, 1], [0, 1], [0.5, 0.5]]))
    assert len(hull) == 4
    assert SupportMargin(np.array([0.5, 0.5]), hull) == pytest.approx(0.5)
    assert SupportMargin(np.array([0.9, 0.5]), hull) == pytest.approx(0.1)
    assert SupportMargin(np.array([1.3, 0.5]), hull) == pytest.approx(-0.3)


def test_settle_time_of_a_decaying_signal():
    """The settle time is the last time the COP leaves the 10 mm band about its final mean."""
    t = np.arange(0, 6, 0.005)
    cop = np.zeros((len(t), 2))
    cop[:, 0] = np.where(t > 1, 0.05 * np.exp(-(t - 1)) * np.cos(20 * (t - 1)), 0.0)
    s = SettleTime(t, cop, 1.0, 0.01)
    # 0.05 e^{-τ} < 0.01 for τ > ln 5 = 1.61; the cosine lets it settle a little earlier.
    assert 1.3 < s <= np.log(5) + 1e-9


def test_settle_time_without_data_after_the_event_is_not_settled():
    """No log sample between the event and the run's last second: not settled (NaN), never
    "settled at once" (0) — e.g. ``run exp2 --duration 1.0`` with the release at 2.5 s.
    """
    t = np.arange(0, 1.0, 0.005)
    cop = np.zeros((len(t), 2))
    assert np.isnan(SettleTime(t, cop, 2.5, 0.01))
    assert np.isnan(SettleTime(t, cop, 0.5, 0.01))  # the event inside the final second
    t = np.arange(0, 3.0, 0.005)
    assert SettleTime(t, np.zeros((len(t), 2)), 0.5, 0.01) == 0.0  # still, with data: at once


class _Outcome:
    """A monitor's outcome, for ComputeMetrics."""

    def __init__(self, fell=False, diverged=False, reason="", time_s=None):
        self.fell, self.diverged, self.reason, self.time_s = fell, diverged, reason, time_s


def _StandingLog(duration_s=3.0, period_s=0.005):
    """A hand-made log of the robot standing still on the flat plate: soles flat at y = ±7 cm,
    78 N on each, the COM 0.35 m above their midpoint.
    """
    t = np.arange(0.0, duration_s, period_s)
    n = len(t)

    def tile(v):
        return np.tile(np.asarray(v, dtype=float), (n, 1))
    log = {"t": t, "terrain_inclination": tile([0, 0]), "true_platform_angles": tile([0, 0]),
           "foot_inclination_l": tile([0, 0]), "foot_inclination_r": tile([0, 0]),
           "force_z_l": tile([78.0]), "force_z_r": tile([78.0]),
           "true_sole_pose_l_W": tile([1, 0, 0, 0, 0, 0.07, 0]),
           "true_sole_pose_r_W": tile([1, 0, 0, 0, 0, -0.07, 0]),
           "true_platform_pose_W": tile([1, 0, 0, 0, 0, 0, 0]),
           "true_com_W": tile([0.02, 0, 0.35]), "sensor_position_l": tile([0, 0.07, -0.065]),
           "sensor_position_r": tile([0, -0.07, -0.065]), "cop_l": tile([0.02, 0]),
           "cop_r": tile([0.02, 0]), "true_torso_tilt": tile([0.0]),
           "true_foot_tilt": tile([0.0]), "ik_residual": tile([1e-6])}
    return log


def test_no_support_is_counted_not_dropped():
    """Samples with no foot loaded have no support polygon: they make ``support_margin_min_m``
    None (not the margin of the other samples), ``no_support_s`` says for how long, and the
    metrics are strict JSON.
    """
    log = _StandingLog()
    m = ComputeMetrics(log, Scenario(), _Outcome(), 1.0)
    assert m["no_support_s"] == 0.0 and m["support_margin_min_m"] > 0.04  # 5 cm to the heel
    gap = (log["t"] >= 1.0) & (log["t"] < 1.2)
    log["force_z_l"][gap] = log["force_z_r"][gap] = 0.0
    m = ComputeMetrics(log, Scenario(), _Outcome(), 1.0)
    assert m["no_support_s"] == pytest.approx(0.2, abs=0.006)
    assert m["support_margin_min_m"] is None
    assert m["support_margin_min_with_support_m"] > 0.04
    assert m["com_outside_support_s"] == pytest.approx(0.2, abs=0.006)
    json.loads(json.dumps(m, allow_nan=False), parse_constant=_refuse)


def _refuse(name):
    raise ValueError(f"non-strict JSON constant {name}")


def test_metrics_are_strict_json_when_values_are_missing():
    """A log whose IK residual is +inf (invalid inputs) and whose COP is undefined (no foot
    loaded) gives None with a sibling note, never NaN or Infinity.
    """
    log = _StandingLog()
    log["ik_residual"][10] = np.inf
    log["force_z_l"][:] = log["force_z_r"][:] = 0.0
    m = ComputeMetrics(log, Scenario(), _Outcome(), 1.0)
    text = json.dumps(m, allow_nan=False)
    json.loads(text, parse_constant=_refuse)
    assert m["ik_residual_max"] is None and "invalid inputs" in m["ik_residual_note"]
    assert m["cop_range_m"] == [[None, None], [None, None]]
    assert "cop_range_m_note" in m
    assert StrictJson({"a": float("nan"), "b": [1.0, float("inf")], "c": {"d": np.float64(2)}}) \
        == {"a": None, "a_note": "non-finite value(s) replaced by null", "b": [1.0, None],
            "b_note": "non-finite value(s) replaced by null", "c": {"d": 2.0}}


def test_settle_note_and_fall_timing():
    """After the event with no data the settle metrics say so; a fall is timed from the push
    it follows; a divergence is not a fall.
    """
    sc = Scenario()
    sc.analysis.event_time_s = 2.5
    m = ComputeMetrics(_StandingLog(duration_s=3.0), sc, _Outcome(), 1.0)
    assert m["settled"] is False and m["settle_time_s"] is None
    assert m["settle_window_s"] == 0.0 and "no log sample" in m["settle_note"]
    sc = LoadScenario("pushes: [{start_s: 0.5, duration_s: 0.2, force_N: [30.0, 0, 0]}, "
                      "{start_s: 1.5, duration_s: 0.2, force_N: [0, 30.0, 0]}]")
    m = ComputeMetrics(_StandingLog(), sc, _Outcome(True, False, "torso tilt", 1.75), 1.0)
    assert m["fell"] and m["fall_event"] == "pushes[1] onset"
    assert m["fall_time_after_event_s"] == pytest.approx(0.25)
    m = ComputeMetrics(_StandingLog(), sc, _Outcome(False, True, "non-finite state", 1.0), 1.0)
    assert not m["fell"] and m["diverged"] and m["divergence_reason"] == "non-finite state"
    assert m["fall_time_s"] is None and m["divergence_time_s"] == 1.0


def _StepLog(lift_m, period_s=0.005):
    """One swing of the left foot from 1.0 to 1.6 s, the sole raised by ``lift_m`` in the middle,
    with a touch-down bounce at the threshold (loaded 30 ms, unloaded 20 ms) before it reloads.
    """
    log = _StandingLog(duration_s=3.0, period_s=period_s)
    t = log["t"]
    swing = (t >= 1.0) & (t < 1.6)
    bounce = (t >= 1.63) & (t < 1.65)
    log["force_z_l"][swing | bounce] = 2.0
    log["force_z_r"][swing | bounce] = 154.0
    lift = np.where(swing, lift_m * np.sin(np.pi * (t - 1.0) / 0.6), 0.0)
    log["true_sole_pose_l_W"][:, 6] = lift
    return log


def test_steps_are_measured_from_contact_and_clearance():
    """A step: the foot unloads, its sole rises ≥ 5 mm, it reloads (a bounce at touch-down is
    part of the swing). Unloading without lifting is a swing, not a step.
    """
    m = MeasuredSteps(_StepLog(0.02), force_min_N=10.0)
    assert m["steps"] == 1 and m["swings"] == 1
    assert m["swing_clearance_min_m"] == pytest.approx(0.02, abs=1e-4)
    assert m["step_times_s"] == [pytest.approx(1.65)]
    m = MeasuredSteps(_StepLog(0.004), force_min_N=10.0)  # shuffled: 4 mm < 5 mm
    assert m["steps"] == 0 and m["swings"] == 1
    assert m["swing_clearance_mean_m"] == pytest.approx(0.004, abs=1e-4)
    log = _StepLog(0.02)
    log["force_z_l"][(log["t"] >= 0.8) & (log["t"] < 0.81)] = 8.0  # a 10 ms dip at 0.8 s
    m = MeasuredSteps(log, force_min_N=10.0)
    assert m["steps"] == m["swings"] == 1 and m["brief_unloads"] == 1
    log["force_z_l"][log["t"] >= 1.3] = 2.0  # never reloads: no step
    assert MeasuredSteps(log, force_min_N=10.0)["steps"] == 0
