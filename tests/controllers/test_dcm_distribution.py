"""The DCM stabiliser's wrench distribution (coman_drake.controllers.dcm.distribution): the
lateral-ratio rule, the COPs clipped to the soles exactly where the feedback's support box ends,
and the block's outputs in float and AutoDiff.
"""

import numpy as np
import pytest

from coman_drake.controllers.dcm.distribution import Distribute, WrenchDistribution
from coman_drake.controllers.dcm.feedback import SupportBox

SOLE_X, SOLE_Y = (-0.06, 0.13), (-0.05, 0.05)
ANKLES = np.array([0.0, 0.07, 0.0, 0.0, -0.07, 0.0])
W = 15.95 * 9.81


@pytest.mark.parametrize("p_y, alpha", [(0.0, 0.5), (0.07, 1.0), (-0.07, 0.0), (0.035, 0.75),
                                        (0.2, 1.0), (-0.2, 0.0)])
def test_the_lateral_ratio(p_y, alpha):
    a, forces, _, _ = Distribute([0.0, p_y], ANKLES, W, SOLE_X, SOLE_Y)
    assert a == pytest.approx(alpha)
    assert forces == pytest.approx([alpha * W, (1 - alpha) * W])
    assert sum(forces) == pytest.approx(W)


def test_the_cops_follow_the_zmp_and_are_clipped_to_the_soles():
    _, _, cop_l, cop_r = Distribute([0.05, 0.0], ANKLES, W, SOLE_X, SOLE_Y)
    assert cop_l == pytest.approx([0.05, 0.0]) and cop_r == pytest.approx([0.05, 0.0])
    _, _, cop_l, cop_r = Distribute([0.3, 0.1], ANKLES, W, SOLE_X, SOLE_Y)  # past toes, left
    assert cop_l == pytest.approx([0.13, 0.03]) and cop_r == pytest.approx([0.13, 0.0])
    _, _, cop_l, _ = Distribute([0.0, 0.5], ANKLES, W, SOLE_X, SOLE_Y)
    assert cop_l == pytest.approx([0.0, 0.05])


def test_the_clipping_begins_where_the_support_box_ends():
    """A ZMP on the box's edge (no margin) is produced without clipping; past it, it is not."""
    (x_lo, x_hi), (y_lo, y_hi) = SupportBox(ANKLES, SOLE_X, SOLE_Y, 0.0)
    for p, clipped in (([x_hi, y_hi], False), ([x_lo, y_lo], False),
                       ([x_hi + 0.01, 0.0], True), ([0.0, y_hi + 0.01], True)):
        a, forces, cop_l, cop_r = Distribute(p, ANKLES, W, SOLE_X, SOLE_Y)
        # the ZMP the COPs and forces make
        made = (np.array([ANKLES[0] + cop_l[0], ANKLES[1] + cop_l[1]]) * forces[0]
                + np.array([ANKLES[3] + cop_r[0], ANKLES[4] + cop_r[1]]) * forces[1]) / W
        assert (not np.allclose(made, p, atol=1e-12)) == clipped


def test_the_block_in_float_and_autodiff():
    block = WrenchDistribution(15.95, SOLE_X, SOLE_Y)
    for system in (block, block.ToAutoDiffXd()):
        context = system.CreateDefaultContext()
        system.GetInputPort("zmp_desired_G").FixValue(context, np.array([0.02, 0.035]))
        system.GetInputPort("ankles_G").FixValue(context, ANKLES)
        share = system.GetOutputPort("left_share").Eval(context)[0]
        cop = system.GetOutputPort("cop_desired_l").Eval(context)
        value = (lambda v: v.value()) if system is not block else float
        assert value(share) == pytest.approx(0.75)
        assert [value(c) for c in cop] == pytest.approx([0.02, 0.0])
    with pytest.raises(ValueError, match="mass_kg"):
        WrenchDistribution(0.0, SOLE_X, SOLE_Y)
