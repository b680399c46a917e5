"""The metrics of DESIGN.md §5 (coman_drake.runs.metrics) on hand-made logs and polygons."""

import numpy as np
import pytest

from coman_drake.runs.metrics import SettleTime, SupportMargin, _convex_hull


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
