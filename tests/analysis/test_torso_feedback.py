"""Tests of coman_drake.analysis.torso_feedback: the IMU torso loop's gain limit on the full
closed loop about quiet standing, and the shipped gain it gives.
"""

import pytest

from coman_drake.analysis.torso_feedback import (
    GAIN_MARGIN,
    StandingLoopScenario,
    TorsoFeedbackGainLimit,
    TorsoFeedbackRadius,
)
from coman_drake.extensions import EXTENSIONS
from coman_drake.runs.experiments import LoadExperiment


@pytest.fixture(scope="module")
def standing():
    return StandingLoopScenario(LoadExperiment("exp5"))


def test_standing_loop_scenario_keeps_the_controller_and_drops_the_pattern(standing):
    """The walking pattern and the extensions that act on it are off; the plate is still and
    flat; the law's gains and filters and the torso feedback are the walking scenario's.
    """
    walk = LoadExperiment("exp5")
    active = standing.controller.ActiveExtensions()
    assert not standing.walking.enabled
    assert "swing_levelling" not in active and "support_authority" not in active
    assert not any(EXTENSIONS[name].WALKING_ONLY for name in active)
    assert active == tuple(name for name in walk.controller.ActiveExtensions()
                           if not EXTENSIONS[name].WALKING_ONLY)
    assert "torso_feedback" in active and "com_filter" in active
    for axis in (standing.platform.roll, standing.platform.pitch):
        assert axis.type == "constant" and axis.offset_deg == 0.0
    assert standing.controller.admittance.desired_stiffness == \
        walk.controller.admittance.desired_stiffness
    assert standing.controller.com_filter == walk.controller.com_filter
    assert standing.controller.torso_feedback == walk.controller.torso_feedback


def test_pitch_gain_limit_and_margin(standing):
    """The pitch loop is stable at half its limit and grows at ≈ 8 Hz above it; the limit found
    by a coarse bisection lies in the bracket the fine one gives (2.54-2.58).
    """
    assert TorsoFeedbackRadius(standing, [0.0, 1.28])["spectral_radius"] < 1.0
    above = TorsoFeedbackRadius(standing, [0.0, 2.8])
    assert above["spectral_radius"] > 1.0
    assert 6.0 < above["frequency_hz"] < 10.0 and above["damping_ratio"] < 0.0
    r = TorsoFeedbackGainLimit(standing, "y", gain_max=3.0, tolerance=0.2)
    lo, hi = r["bracket"]
    assert hi - lo <= 0.2 and lo < 2.56 < hi + 0.05
    assert r["recommended"] == pytest.approx(r["limit"] / GAIN_MARGIN)
    assert [e[1] < 1.0 for e in r["evaluations"]] == [e[0] <= lo for e in r["evaluations"]]


def test_gain_limit_validation(standing):
    """An axis other than x or y, a search above the accepted gain or a too wide tolerance is refused."""
    with pytest.raises(ValueError, match="axis"):
        TorsoFeedbackGainLimit(standing, "z")
    with pytest.raises(ValueError, match="gain_max"):
        TorsoFeedbackGainLimit(standing, "y", gain_max=6.0)
    with pytest.raises(ValueError, match="tolerance"):
        TorsoFeedbackGainLimit(standing, "y", gain_max=1.0, tolerance=2.0)


def test_the_walking_scenarios_pitch_gain_is_half_the_limit():
    """exp5, exp5-sagittal and exp5-lateral ship k_y at half the pitch limit (a gain margin of 2,
    to the bisection's 0.02) and no roll feedback: the loop at twice the shipped gain less 0.04 is
    stable, at twice plus 0.04 it grows.
    """
    scenarios = {name: LoadExperiment(name) for name in ("exp5", "exp5-sagittal", "exp5-lateral")}
    assert all("torso_feedback" in sc.controller.ActiveExtensions() for sc in scenarios.values())
    gains = {name: sc.controller.torso_feedback.gain_xy for name, sc in scenarios.items()}
    assert len({tuple(g) for g in gains.values()}) == 1
    kx, ky = gains["exp5"]
    assert kx == 0.0 and ky > 0.0
    standing = StandingLoopScenario(LoadExperiment("exp5"))
    assert TorsoFeedbackRadius(standing, [0.0, GAIN_MARGIN * ky - 0.04])["spectral_radius"] < 1.0
    assert TorsoFeedbackRadius(standing, [0.0, GAIN_MARGIN * ky + 0.04])["spectral_radius"] > 1.0
