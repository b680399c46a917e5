"""Tests of coman_drake.extensions.fresh_feet: eq. 19 averages only the feet whose α_t was
refreshed since they landed (the terrain estimator's ``foot_selection`` strategy).
"""

import math
import types

import numpy as np
import pytest

from coman_drake.extensions.fresh_feet import FreshFeetExtension, FreshFeetOnly
from coman_drake.stabilizer.terrain_estimator import LoadedFeet

from .terrain_helpers import WALK_PERIOD_S, AssertAutoDiffMatches, Estimator


def _Foot(pitch_rad):
    """Quaternion [w, x, y, z] of a sole pitched by ``pitch_rad`` in the (level) waist frame."""
    return [math.cos(pitch_rad / 2), 0.0, math.sin(pitch_rad / 2), 0.0]


def _Inputs(pitch_l, pitch_r, f_l, f_r, cop_l=(0.0, 0.0), cop_r=(0.0, 0.0)):
    """One tick's inputs on a level IMU, by port name."""
    return {"imu_rpy": [0.0, 0.0, 0.0], "foot_orientation_l": _Foot(pitch_l),
            "foot_orientation_r": _Foot(pitch_r), "cop_l": cop_l, "cop_r": cop_r,
            "force_z_l": [f_l], "force_z_r": [f_r]}


def _Estimate(block, context, *args, **kwargs):
    """One tick (inputs as :func:`_Inputs`); returns the raw α̂ about y (eq. 19)."""
    for name, value in _Inputs(*args, **kwargs).items():
        block.GetInputPort(name).FixValue(context, np.asarray(value, dtype=float))
    raw = block.GetOutputPort("terrain_inclination_raw").Eval(context)[1]
    context.SetDiscreteState(block.EvalUniquePeriodicDiscreteUpdate(context).get_vector()
                             .CopyToVector())
    return raw


@pytest.mark.parametrize("fresh", [False, True])
def test_a_landing_foot_counts_once_refreshed(fresh):
    """A foot landing on its heel with a stale α_t is left out of eq. 19 until it is a probe
    again; the paper's eq. 19 averages it in at once.
    """
    block = Estimator(fresh)
    context = block.CreateDefaultContext()
    old, new = 0.05, 0.10
    _Estimate(block, context, old, old, 80.0, 80.0)  # both feet valid on the old slope
    for _ in range(3):  # the right foot lifts: the left alone, on the new slope
        assert _Estimate(block, context, new, 0.0, 150.0, 0.0) == pytest.approx(new)
    # Heel strike of the right foot: loaded, COP at the heel (outside X), α_t still the old one.
    raw = _Estimate(block, context, new, 0.0, 130.0, 20.0, cop_r=(-0.06, 0.0))
    if fresh:
        assert raw == pytest.approx(new)  # eq. 19 keeps to the refreshed left foot
    else:
        assert raw == pytest.approx(0.5 * (new + old))  # the paper's average, stale α_t^r
    # Once the right foot is flat (valid), it counts again in both variants.
    assert _Estimate(block, context, new, new, 80.0, 80.0) == pytest.approx(new)


def test_the_freshness_flags_are_state_set_by_a_probe_and_cleared_on_unloading():
    """The strategy adds ``fresh_l``, ``fresh_r`` after the paper's 8 states: 1 once the foot was a
    probe (X∩Y∩F), 0 once it unloads; the paper's estimator has no such state.
    """
    assert len(Estimator().state_names()) == 8
    block = Estimator(fresh=True)
    names = block.state_names()
    assert names[8:] == ("fresh_l", "fresh_r")
    context = block.CreateDefaultContext()

    def flags():
        return context.get_discrete_state_vector().CopyToVector()[8:]

    _Estimate(block, context, 0.05, 0.05, 80.0, 80.0)
    np.testing.assert_array_equal(flags(), [1.0, 1.0])
    _Estimate(block, context, 0.05, 0.05, 150.0, 0.0)  # the right foot lifts
    np.testing.assert_array_equal(flags(), [1.0, 0.0])
    _Estimate(block, context, 0.05, 0.05, 130.0, 20.0, cop_r=(-0.06, 0.0))  # heel strike
    np.testing.assert_array_equal(flags(), [1.0, 0.0])
    _Estimate(block, context, 0.05, 0.05, 80.0, 80.0)  # flat again: a probe
    np.testing.assert_array_equal(flags(), [1.0, 1.0])


def test_fresh_feet_convert_to_autodiff_with_identical_values():
    """The estimator with fresh feet only gives the same state in float and AutoDiffXd through
    landings, heel strikes and lifts.
    """
    inputs = [_Inputs(0.1 * k, 0.05 * k, 80.0, [80.0, 0.0, 20.0][k % 3],
                      cop_r=(-0.06, 0.0) if k % 3 == 2 else (0.0, 0.0)) for k in range(8)]
    z = AssertAutoDiffMatches(Estimator(fresh=True), inputs)
    assert len(z) == 10


def test_the_extension_gives_the_estimator_its_foot_selection():
    """``fresh_feet`` gives the estimator FreshFeetOnly, a ``foot_selection`` strategy."""
    strategies = FreshFeetExtension().TerrainStrategies(types.SimpleNamespace(
        period_s=WALK_PERIOD_S, active=("fresh_feet",)))
    assert list(strategies) == ["foot_selection"]
    assert isinstance(strategies["foot_selection"], FreshFeetOnly)
    assert isinstance(strategies["foot_selection"], LoadedFeet)
