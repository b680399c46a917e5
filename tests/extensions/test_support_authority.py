"""Tests of coman_drake.extensions.support_authority: the admittance law's action about q0 scaled
per axis by the planned support, full in double support and g_ss on one foot (eq. A1; the
admittance block's ``support_gain`` strategy).
"""

import math
import types

import numpy as np
import pytest
from admittance_helpers import ComFromAngles, FixInputs, Tick

from coman_drake.extensions.support_authority import (
    SupportAuthority,
    SupportAuthorityExtension,
    SupportAuthorityParams,
)
from coman_drake.scenario import LoadScenario, ScenarioError
from coman_drake.stabilizer.admittance_controller import AdmittanceController, AdmittanceParams

WALK_PERIOD_S = 0.001  # the control period of the walking-block tests, s


def _Measured(support_gain=None, **kwargs):
    """The walking law (measured form, 5 Hz rate filter, the paper's walking gains)."""
    params = AdmittanceParams(discretization="measured", rate_filter_hz=5.0,
                              desired_stiffness=[800.0, 110.0], desired_damping=[400.0, 80.0],
                              **kwargs)
    return AdmittanceController(params, WALK_PERIOD_S, support_gain=support_gain)


def _ThetaAfterTicks(block, w, q0):
    """θ_d after three ticks of a moving measured COM, with the planned weight share w."""
    context = block.CreateDefaultContext()
    com = ComFromAngles(np.radians([3.0, 1.5]), 0.33)
    for _ in range(3):
        FixInputs(block, context, q0=q0, com=com + [0.001, 0.0, 0.0])
        if block.HasInputPort("support_weight_l"):
            block.GetInputPort("support_weight_l").FixValue(context, [w])
        out, _ = Tick(block, context)
        com = com + [0.001, -0.0005, 0.0]
    return out["pendulum_angle"]


@pytest.mark.parametrize("w", [1.0, 0.75, 0.5])
def test_single_support_authority_per_axis(w):
    """[g_x, g_y] scales each axis by its own g(w) = g_ss + (1 − g_ss)(1 − |2w − 1|) (eq. A1):
    axis k as with the same g_ss on both axes; an authority out of [0, 1] or not a pair is
    refused naming the field.
    """
    full = _Measured()
    assert not full.HasInputPort("support_weight_l")
    per_axis = _Measured(SupportAuthority([0.14, 0.34]))
    assert per_axis.GetInputPort("support_weight_l").size() == 1
    q0 = np.radians([1.0, -2.0])
    theta_full = _ThetaAfterTicks(full, w, q0)
    theta = _ThetaAfterTicks(per_axis, w, q0)
    for k, g_ss in enumerate((0.14, 0.34)):
        g = g_ss + (1.0 - g_ss) * (1.0 - abs(2.0 * w - 1.0))
        assert theta[k] == pytest.approx(q0[k] + g * (theta_full[k] - q0[k]), rel=1e-12)
        same = _ThetaAfterTicks(_Measured(SupportAuthority([g_ss, g_ss])), w, q0)
        assert theta[k] == pytest.approx(same[k], rel=1e-12)
    for bad in ([0.2, 1.2], [-0.1, 0.5], [0.2], [0.2, math.nan]):
        with pytest.raises(ValueError, match="authority_xy"):
            SupportAuthorityParams(authority_xy=bad)
    assert SupportAuthorityParams(authority_xy=(0.1, 1)).authority_xy == [0.1, 1.0]
    with pytest.raises(ScenarioError, match=r"controller\.support_authority\.authority_xy\[0\] = "
                                            r"1\.5: accepted range \[0, 1\]"):
        LoadScenario("controller: {support_authority: {authority_xy: [1.5, 0.3]}}")


@pytest.mark.parametrize("w, g", [(0.0, 0.4), (1.0, 0.4), (-0.5, 0.4), (1.5, 0.4),
                                  (float("nan"), 1.0)])
def test_a_weight_outside_the_unit_interval_is_clamped_and_a_nan_is_double_support(w, g):
    """A weight share below 0 or above 1 acts as 0 or 1 (one foot); a NaN one as ½ (both)."""
    q0 = np.radians([1.0, -2.0])
    theta_full = _ThetaAfterTicks(_Measured(), 0.5, q0)
    theta = _ThetaAfterTicks(_Measured(SupportAuthority([0.4, 0.4])), w, q0)
    np.testing.assert_allclose(theta, q0 + g * (theta_full - q0), rtol=1e-12, atol=1e-15)


def test_single_support_authority_needs_a_measured_law():
    """The block refuses a support gain unless a measured form of eq. 5 runs (enabled and
    elastic); the extension gives none where the law does not read the measured COM (the
    no-stabiliser baseline) or with full authority on both axes.
    """
    for kwargs in (dict(discretization="consistent"), dict(discretization="paper"),
                   dict(elastic=False, discretization="measured"),
                   dict(enabled=False, discretization="measured")):
        with pytest.raises(ValueError, match="support gain.*one-foot authority"):
            AdmittanceController(AdmittanceParams(**kwargs), WALK_PERIOD_S,
                                 support_gain=SupportAuthority([0.5, 0.5]))
    extension = SupportAuthorityExtension(SupportAuthorityParams(authority_xy=[0.2, 0.34]))
    for kwargs, given in ((dict(discretization="measured"), True),
                          (dict(discretization="measured_rate"), True),
                          (dict(enabled=False, discretization="measured"), False),
                          (dict(discretization="consistent"), False)):
        loop = types.SimpleNamespace(admittance_params=AdmittanceParams(**kwargs))
        strategies = extension.AdmittanceStrategies(loop)
        assert ("support_gain" in strategies) is given, kwargs
        if given:
            assert strategies["support_gain"].authority == (0.2, 0.34)
    full = SupportAuthorityExtension(SupportAuthorityParams(authority_xy=[1.0, 1.0]))
    assert full.AdmittanceStrategies(types.SimpleNamespace(
        admittance_params=AdmittanceParams(discretization="measured"))) == {}
