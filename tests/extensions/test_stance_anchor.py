"""Tests of coman_drake.extensions.stance_anchor: Σ_B kept on the stance sole while a foot
swings (every expected value recomputed here from the block's stated equations).
"""

import math

import numpy as np
import pytest

from coman_drake.extensions.stance_anchor import StanceAnchor

WALK_PERIOD_S = 0.001  # the control period of the walking-block tests, s


def _Anchor(release_s=0.1):
    block = StanceAnchor(WALK_PERIOD_S, release_s)
    return block, block.CreateDefaultContext()


def _Step(block, context, com, s_l, s_r, phase):
    for name, value in (("com_B", com), ("sensor_position_l", s_l), ("sensor_position_r", s_r),
                        ("support_phase", [phase])):
        block.GetInputPort(name).FixValue(context, np.asarray(value, dtype=float))
    out = {n: block.GetOutputPort(n).Eval(context).copy()
           for n in ("com_B", "sensor_position_l", "sensor_position_r")}
    context.SetDiscreteState(block.EvalUniquePeriodicDiscreteUpdate(context).get_vector()
                             .CopyToVector())
    return out


def test_anchor_passes_double_support_and_holds_the_stance_sole():
    """Double support passes through; left stance cancels the frame's shift; δ decays after."""
    block, context = _Anchor()
    com = np.array([0.01, 0.02, 0.33])
    s_l, s_r = np.array([0.0, 0.07, -0.06]), np.array([0.0, -0.07, -0.06])
    out = _Step(block, context, com, s_l, s_r, 0.0)
    np.testing.assert_allclose(out["com_B"], com)
    out = _Step(block, context, com, s_l, s_r, 0.0)
    np.testing.assert_allclose(out["sensor_position_l"], s_l)
    # Left stance: the sensors' Σ_B moves by d (the swing foot lifts): every input shifts by −d.
    d = np.array([0.004, -0.002, 0.01])
    for _ in range(5):
        out = _Step(block, context, com - d, s_l - d, s_r - d + [0, 0, 0.02], 1.0)
        np.testing.assert_allclose(out["sensor_position_l"], s_l, atol=1e-15)
        np.testing.assert_allclose(out["com_B"], com, atol=1e-15)
        np.testing.assert_allclose(out["sensor_position_r"], s_r + [0, 0, 0.02], atol=1e-15)
    # Touch-down: the offset decays as exp(−T/τ) per tick instead of stepping.
    decay = math.exp(-WALK_PERIOD_S / 0.1)
    for n in range(1, 4):
        out = _Step(block, context, com - d, s_l - d, s_r - d, 0.0)
        np.testing.assert_allclose(out["com_B"], com - d + d * decay ** n, atol=1e-15)


def test_anchor_right_stance_autodiff_and_parameters():
    """Right stance anchors on the right sole; AutoDiffXd converts; a bad release_s is refused."""
    block, context = _Anchor(0.05)
    s_l, s_r = np.array([0.0, 0.07, -0.06]), np.array([0.0, -0.07, -0.06])
    _Step(block, context, [0, 0, 0.33], s_l, s_r, 0.0)
    out = _Step(block, context, [0.0, 0.0, 0.33], s_l + 0.01, s_r + 0.003, 2.0)
    np.testing.assert_allclose(out["sensor_position_r"], s_r, atol=1e-15)
    np.testing.assert_allclose(out["com_B"], [-0.003, -0.003, 0.327], atol=1e-15)
    ad = block.ToAutoDiffXd()
    assert ad.CreateDefaultContext().get_discrete_state_vector().size() == 10
    for bad in (0.0, -1.0, float("nan")):
        with pytest.raises(ValueError, match="release_s"):
            StanceAnchor(WALK_PERIOD_S, bad)


def test_anchor_keeps_its_state_through_a_nan_reading():
    """A NaN position (a sensor fault) passes to the outputs but leaves the latched stance sole
    and the offset as they were: the next finite reading continues as if it had not happened.
    """
    block, context = _Anchor()
    com = np.array([0.01, 0.02, 0.33])
    s_l, s_r = np.array([0.0, 0.07, -0.06]), np.array([0.0, -0.07, -0.06])
    _Step(block, context, com, s_l, s_r, 0.0)
    d = np.array([0.004, -0.002, 0.01])
    _Step(block, context, com - d, s_l - d, s_r - d, 1.0)
    before = context.get_discrete_state_vector().CopyToVector()
    nan3 = np.full(3, np.nan)
    out = _Step(block, context, nan3, nan3, nan3, 1.0)
    assert np.all(np.isnan(out["com_B"]))
    np.testing.assert_array_equal(context.get_discrete_state_vector().CopyToVector(), before)
    out = _Step(block, context, com - d, s_l - d, s_r - d, 1.0)
    np.testing.assert_allclose(out["com_B"], com, atol=1e-15)
