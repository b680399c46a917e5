"""LowPassFilter: the first-order discrete low-pass of the DESIGN §3 estimator filter."""

import math

import numpy as np
import pytest
from pydrake.autodiffutils import AutoDiffXd
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, LogVectorOutput

from coman_drake.stabilizer.filters import LowPassFilter


def test_step_response_is_the_difference_equation():
    """The first tick takes the input; then y ← y + a (u − y), a = 1 − exp(−2π f_c T)."""
    period, fc = 0.001, 3.0
    a = 1.0 - math.exp(-2 * math.pi * fc * period)
    lp = LowPassFilter(2, fc, period)
    assert lp.gain() == pytest.approx(a)
    context = lp.CreateDefaultContext()
    # First tick: the filter takes the input; then y ← y + a (u − y).
    y = np.array([0.2, -1.0])
    lp.get_input_port().FixValue(context, y)
    np.testing.assert_allclose(lp.get_output_port().Eval(context), y)
    context.SetDiscreteState(0, np.r_[y, 1.0])
    u = np.array([1.2, 1.0])
    lp.get_input_port().FixValue(context, u)
    expected = y
    for _ in range(50):
        expected = expected + a * (u - expected)
        np.testing.assert_allclose(lp.get_output_port().Eval(context), expected, rtol=1e-12)
        context.SetDiscreteState(0, np.r_[lp.get_output_port().Eval(context), 1.0])


def test_cutoff_in_a_simulation_and_nan_held():
    """Simulated at the period, a step reaches 1 − 1/e after about 1/(2π f_c)."""
    period, fc = 0.001, 3.0
    b = DiagramBuilder()
    src = b.AddSystem(ConstantVectorSource([1.0]))
    lp = b.AddSystem(LowPassFilter(1, fc, period))
    b.Connect(src.get_output_port(), lp.get_input_port())
    log = LogVectorOutput(lp.get_output_port(), b, period)
    d = b.Build()
    ctx = d.CreateDefaultContext()
    lp.GetMyMutableContextFromRoot(ctx).SetDiscreteState(0, [0.0, 1.0])  # started at y = 0
    Simulator(d, ctx).AdvanceTo(0.5)
    data = log.FindLog(ctx)
    t, y = data.sample_times(), data.data()[0]
    t63 = t[np.argmax(y >= 1.0 - math.exp(-1.0))]
    assert t63 == pytest.approx(1.0 / (2 * math.pi * fc), rel=0.02)
    context = lp.CreateDefaultContext()
    context.SetDiscreteState(0, [0.5, 1.0])
    lp.get_input_port().FixValue(context, [np.nan])
    assert lp.get_output_port().Eval(context)[0] == 0.5


def test_autodiff_and_bad_parameters():
    """AutoDiffXd gives the value and the derivative 1 − a; a bad cut-off or size is refused."""
    ad = LowPassFilter(1, 5.0, 0.001).ToAutoDiffXd()
    context = ad.CreateDefaultContext()
    context.SetDiscreteState(0, [AutoDiffXd(0.0, [1.0]), AutoDiffXd(1.0, [0.0])])
    ad.get_input_port().FixValue(context, [AutoDiffXd(1.0, [0.0])])
    out = ad.get_output_port().Eval(context)[0]
    a = 1.0 - math.exp(-2 * math.pi * 5.0 * 0.001)
    assert out.value() == pytest.approx(a) and out.derivatives()[0] == pytest.approx(1.0 - a)
    with pytest.raises(ValueError, match="cutoff_hz"):
        LowPassFilter(1, 0.0, 0.001)
    with pytest.raises(ValueError, match="cutoff_hz"):
        LowPassFilter(1, 600.0, 0.001)
    with pytest.raises(ValueError, match="size"):
        LowPassFilter(0, 3.0, 0.001)
