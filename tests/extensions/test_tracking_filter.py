"""Tests of coman_drake.extensions.tracking_filter: a critically damped second-order filter on α̂
with the first-order filter's −3 dB bandwidth and no lag on a ramp (the terrain estimator's
``inclination_filter``).
"""

import math
import types

import numpy as np
import pytest

from coman_drake.extensions.roll_probe import DoubleSupportRollProbe
from coman_drake.extensions.tracking_filter import (
    BANDWIDTH_RATIO,
    TrackingFilter,
    TrackingFilterExtension,
)
from coman_drake.scenario import LoadScenario

from .terrain_helpers import WALK_PERIOD_S, AssertAutoDiffMatches, Estimator, PlateScene, Step

_FILTERED_Y = 7  # α̂^filter about y in the state (state_names()[7])


def _FilterResponse(block, alpha_hat_of_t, duration_s):
    """α̂^filter about y over time for a raw α̂ about y given by ``alpha_hat_of_t`` (both feet
    flat and centred on a plate pitched by it, level IMU); returns (t, filtered, raw).
    """
    context = block.CreateDefaultContext()
    ts, out, raw = [], [], []
    for k in range(int(round(duration_s / WALK_PERIOD_S))):
        t = k * WALK_PERIOD_S
        pitch = alpha_hat_of_t(t)
        r = Step(block, context, ((0.0, pitch), (0.0, pitch)), (80.0, 80.0),
                 ((0.0, 0.0), (0.0, 0.0)))
        ts.append(t)
        raw.append(r[1])
        out.append(context.get_discrete_state_vector().CopyToVector()[_FILTERED_Y])
    return np.array(ts), np.array(out), np.array(raw)


def test_tracking_filter_follows_a_ramp_without_lag_and_overshoots_a_step_by_13_percent():
    """A ramp of 0.3 rad/s: the first-order filter settles 1/(2π f_c) behind (its lag), the
    tracking filter on the ramp itself; a step of 0.05 rad: the first-order filter does not
    overshoot, the tracking filter peaks 13.5 % above (critically damped, with the zero of
    its proportional path) and settles; a sinusoid at the cut-off passes both at 1/√2 of its
    amplitude.
    """
    f_c = 5.0

    def first():
        return Estimator(cutoff_hz=(f_c, f_c))

    def tracking():
        return Estimator(cutoff_hz=(f_c, f_c),
                         inclination_filter=TrackingFilter([f_c, f_c], WALK_PERIOD_S))

    assert tracking().state_names()[_FILTERED_Y] == "alpha_hat_filtered_y"
    assert tracking().state_names()[-2:] == ("alpha_hat_rate_x", "alpha_hat_rate_y")
    rate = 0.3
    for make, lag_s in ((first, 1.0 / (2.0 * math.pi * f_c)), (tracking, 0.0)):
        t, y, raw = _FilterResponse(make(), lambda t: rate * t, 1.5)
        np.testing.assert_allclose(raw, rate * t, atol=1e-9)  # eq. 19: the plate itself
        assert (raw[-1] - y[-1]) / rate == pytest.approx(lag_s, abs=2e-3)
    step = 0.05
    _, y1, _ = _FilterResponse(first(), lambda t: step, 1.0)
    _, y2, _ = _FilterResponse(tracking(), lambda t: step, 1.0)
    assert y1.max() <= step + 1e-12
    assert y2.max() / step - 1.0 == pytest.approx(0.135, abs=0.01)
    assert y2[-1] == pytest.approx(step, rel=1e-3)
    for make in (first, tracking):  # the same −3 dB point
        t, y, _ = _FilterResponse(make(), lambda t: 0.05 * math.sin(2 * math.pi * f_c * t), 2.0)
        late = t > 1.0
        assert np.max(np.abs(y[late])) / 0.05 == pytest.approx(1 / math.sqrt(2), abs=0.02)


def test_tracking_filter_validation_and_autodiff():
    """The extension's filter takes the scenario's cut-offs as its −3 dB points, ω = 2π f_c /
    √(3 + √10) per axis; with every terrain strategy the estimator converts to AutoDiffXd with
    identical values, the filter's rates last in the state.
    """
    scenario = LoadScenario("controller: {terrain: {cutoff_hz: [2.0, 5.0]}}")
    loop = types.SimpleNamespace(scenario=scenario, period_s=WALK_PERIOD_S)
    strategy = TrackingFilterExtension().TerrainStrategies(loop)["inclination_filter"]
    assert BANDWIDTH_RATIO == pytest.approx(math.sqrt(3.0 + math.sqrt(10.0)))
    np.testing.assert_allclose(strategy.omega, [2.0 * math.pi * f / BANDWIDTH_RATIO
                                                for f in (2.0, 5.0)], rtol=1e-15)
    assert strategy.period_s == WALK_PERIOD_S
    inputs = [PlateScene(0.03 * k, 0.02 * k, (0.02, -0.01, 0.0))[0] for k in range(6)]
    z = AssertAutoDiffMatches(Estimator(
        True, DoubleSupportRollProbe(edge_pitch=True), TrackingFilter([5.0, 5.0], WALK_PERIOD_S),
        cutoff_hz=(5.0, 5.0)), inputs)
    assert len(z) == 8 + 2 + 2 and z[-2] != 0.0  # the rates last (about x: the probe's roll)
