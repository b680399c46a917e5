"""The DCM stabiliser's feedback law (coman_drake.controllers.dcm.feedback) against its
equations: p_d = ξ_d + (1 + k_ξ) e + k_i I, the error's decay at ω·k_ξ on the LIPM's DCM
dynamics, the integral's rejection of a constant push, the clamp to the support box and the
integral held while clamped, and the AutoDiff form.
"""

import math

import numpy as np
import pytest

from coman_drake.controllers.dcm.feedback import DcmFeedback, DcmFeedbackParams, SupportBox

T = 0.001
SOLE_X, SOLE_Y = (-0.06, 0.13), (-0.05, 0.05)
ANKLES = np.array([0.0, 0.07, 0.0, 0.0, -0.07, 0.0])
OMEGA = math.sqrt(9.81 / 0.26)


def _Block(**kw):
    return DcmFeedback(DcmFeedbackParams(**kw), T, SOLE_X, SOLE_Y)


def _Step(block, context, xi, target=(0.0, 0.0)):
    block.GetInputPort("dcm_G").FixValue(context, np.asarray(xi, float))
    block.GetInputPort("dcm_target_G").FixValue(context, np.asarray(target, float))
    block.GetInputPort("ankles_G").FixValue(context, ANKLES)
    out = {n: block.GetOutputPort(n).Eval(context).copy() for n in
           ("zmp_desired_G", "zmp_clamped", "dcm_error_G", "dcm_integral_G")}
    context.SetDiscreteState(block.EvalUniquePeriodicDiscreteUpdate(context).get_vector()
                             .CopyToVector())
    return out


def test_the_support_box_is_both_soles_shrunk_by_the_margin():
    box = SupportBox(ANKLES, SOLE_X, SOLE_Y, 0.01)
    assert box[0] == pytest.approx((-0.05, 0.12)) and box[1] == pytest.approx((-0.11, 0.11))


def test_the_proportional_law():
    block = _Block(dcm_gain=2.0, integral_gain_per_s=0.0)
    out = _Step(block, block.CreateDefaultContext(), xi=[0.01, -0.004], target=[0.002, 0.0])
    assert out["dcm_error_G"] == pytest.approx([0.008, -0.004])
    assert out["zmp_desired_G"] == pytest.approx([0.002 + 3.0 * 0.008, 3.0 * -0.004])
    assert list(out["zmp_clamped"]) == [0.0, 0.0]


def test_on_the_lipm_the_dcm_error_decays_at_omega_times_the_gain():
    """ξ(k+1) = ξ + T ω (ξ − p_d): after 0.2 s the error is e0·exp(−ω k_ξ t) within 2 %."""
    k = 1.5
    block = _Block(dcm_gain=k, integral_gain_per_s=0.0)
    context = block.CreateDefaultContext()
    xi = 0.01
    for _ in range(200):
        p = _Step(block, context, [xi, 0.0])["zmp_desired_G"][0]
        xi = xi + T * OMEGA * (xi - p)
    assert xi == pytest.approx(0.01 * math.exp(-OMEGA * k * 0.2), rel=0.02)


def test_the_integral_rejects_a_constant_push():
    """A constant push d on the DCM (ξ̇ = ω(ξ − p) + d): the proportional law leaves
    d/(ω k_ξ); with the integral (slow leak) the error falls below a tenth of that in 10 s.
    """
    d, k = 0.02, 1.0

    def settle(ki):
        block = _Block(dcm_gain=k, integral_gain_per_s=ki, integrator_time_constant_s=1000.0)
        context, xi = block.CreateDefaultContext(), 0.0
        for _ in range(10000):
            p = _Step(block, context, [xi, 0.0])["zmp_desired_G"][0]
            xi = xi + T * (OMEGA * (xi - p) + d)
        return xi

    assert settle(0.0) == pytest.approx(d / (OMEGA * k), rel=0.01)
    assert abs(settle(2.0)) < 0.1 * d / (OMEGA * k)


def test_the_clamp_holds_the_zmp_in_the_support_box_and_the_integral_still():
    block = _Block(dcm_gain=1.0, integral_gain_per_s=1.0)
    context = block.CreateDefaultContext()
    _Step(block, context, [0.01, 0.0])  # integrate a little
    before = context.get_discrete_state_vector().CopyToVector()
    out = _Step(block, context, [0.5, 0.0])  # far ahead: the law wants p_d past the toes
    assert out["zmp_desired_G"][0] == pytest.approx(0.12) and out["zmp_clamped"][0] == 1.0
    after = context.get_discrete_state_vector().CopyToVector()
    assert after[0] == pytest.approx(before[0]) and after[1] == pytest.approx(before[1])


def test_bad_settings_are_refused():
    with pytest.raises(ValueError, match="dcm_gain"):
        DcmFeedbackParams(dcm_gain=0.0)
    with pytest.raises(ValueError, match="integrator_time_constant_s"):
        DcmFeedbackParams(integrator_time_constant_s=0.0)


def test_the_feedback_converts_to_autodiff():
    ad = _Block(dcm_gain=2.0).ToAutoDiffXd()
    context = ad.CreateDefaultContext()
    ad.GetInputPort("dcm_G").FixValue(context, np.array([0.01, 0.0]))
    ad.GetInputPort("dcm_target_G").FixValue(context, np.zeros(2))
    ad.GetInputPort("ankles_G").FixValue(context, ANKLES)
    out = ad.GetOutputPort("zmp_desired_G").Eval(context)
    assert [v.value() for v in out] == pytest.approx([0.03, 0.0])


def test_a_lost_reading_holds_the_integral_and_repeats_the_last_desired_zmp():
    """A non-finite ξ (a lost IMU or encoder reading upstream) holds I and repeats the last
    finite p_d; the next finite tick goes on from there.
    """
    block = _Block(dcm_gain=1.0, integral_gain_per_s=1.0)
    context = block.CreateDefaultContext()
    for _ in range(5):
        before = _Step(block, context, [0.01, -0.005])
    held = _Step(block, context, [math.nan, 0.0])
    assert held["zmp_desired_G"] == pytest.approx(before["zmp_desired_G"])
    assert np.all(np.isfinite(context.get_discrete_state_vector().CopyToVector()))
    after = _Step(block, context, [0.01, -0.005])
    assert after["dcm_integral_G"] == pytest.approx(held["dcm_integral_G"])
    assert np.all(np.isfinite(after["zmp_desired_G"]))
