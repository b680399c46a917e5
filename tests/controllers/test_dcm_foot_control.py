"""The DCM stabiliser's foot-level force control (coman_drake.controllers.dcm.foot_control)
against its equations: foot damping's signs, rate limit, leak and unloaded-foot hold; the force
difference control's rate, leak, limit and the split ±Δz/2; both in AutoDiff.
"""

import math

import numpy as np
import pytest

from coman_drake.controllers.dcm.foot_control import (
    FootDamping,
    FootDampingParams,
    ForceDifferenceControl,
    ForceDifferenceParams,
)

T = 0.001


def _Run(system, inputs, ticks):
    context = system.CreateDefaultContext()
    for name, value in inputs.items():
        system.GetInputPort(name).FixValue(context, np.asarray(value, float))
    out = None
    for _ in range(ticks):
        out = system.get_output_port(0).Eval(context).copy()
        context.SetDiscreteState(system.EvalUniquePeriodicDiscreteUpdate(context).get_vector()
                                 .CopyToVector())
    return out


def _Damping(**kw):
    return FootDamping(FootDampingParams(**kw), T)


def _Feet(cop_error_l=(0.0, 0.0), force=(100.0, 100.0)):
    return {"cop_desired_l": cop_error_l, "cop_desired_r": [0.0, 0.0], "cop_l": [0.0, 0.0],
            "cop_r": [0.0, 0.0], "force_z_l": [force[0]], "force_z_r": [force[1]]}


def test_foot_damping_turns_the_ankle_the_way_that_moves_the_cop():
    """A COP wanted 1 cm forward on the left foot: +LAnkSag at K·0.01 rad/s; 1 cm to +y: −LAnkLat.
    The right foot, without error, stays still.
    """
    block = _Damping(cop_gain_rad_per_m_s=[4.0, 6.0], leak_time_constant_s=100.0)
    out = _Run(block, _Feet((0.01, 0.0)), 100)
    assert out[1] == pytest.approx(4.0 * 0.01 * 0.1, rel=2e-3) and out[0] == 0.0
    assert list(out[2:]) == [0.0, 0.0]
    out = _Run(block, _Feet((0.0, 0.01)), 100)
    assert out[0] == pytest.approx(-6.0 * 0.01 * 0.1, rel=2e-3) and out[1] == 0.0


def test_foot_damping_is_rate_limited_leaks_and_ignores_an_unloaded_foot():
    block = _Damping(cop_gain_rad_per_m_s=[100.0, 100.0], velocity_max_rad_s=0.2,
                     leak_time_constant_s=0.5)
    out = _Run(block, _Feet((0.05, 0.0)), 5001)
    # the rate limit against the leak: the offset settles at θ̇_max·τ
    assert out[1] == pytest.approx(0.2 * 0.5, rel=1e-3)
    assert list(_Run(block, _Feet((0.05, 0.0), force=(5.0, 100.0)), 100)) == [0.0] * 4


def test_force_difference_control_lowers_the_foot_that_carries_too_little():
    """Wanted 100 / 60 N, measured 80 / 80: the left carries 20 N too little, so Δz = z_l − z_r
    falls at K·40 N: the left foot goes down (its offset +Δz/2 < 0), the right up.
    """
    block = ForceDifferenceControl(ForceDifferenceParams(gain_m_per_N_s=1e-4,
                                                         leak_time_constant_s=100.0), T)
    out = _Run(block, {"force_z_desired": [100.0, 60.0], "force_z_l": [80.0],
                       "force_z_r": [80.0]}, 100)
    dz = -1e-4 * 40.0 * 0.1
    assert out == pytest.approx([0.5 * dz, -0.5 * dz], rel=2e-3)


def test_force_difference_control_is_limited_and_leaks():
    params = ForceDifferenceParams(gain_m_per_N_s=1e-2, height_max_m=0.01,
                                   leak_time_constant_s=100.0)
    out = _Run(ForceDifferenceControl(params, T), {"force_z_desired": [100.0, 0.0],
                                                   "force_z_l": [0.0], "force_z_r": [0.0]}, 2000)
    assert out == pytest.approx([-0.005, 0.005])
    params = ForceDifferenceParams(gain_m_per_N_s=1e-5, leak_time_constant_s=0.2)
    out = _Run(ForceDifferenceControl(params, T), {"force_z_desired": [10.0, 0.0],
                                                   "force_z_l": [0.0], "force_z_r": [0.0]}, 5000)
    assert out[0] - out[1] == pytest.approx(-1e-5 * 10.0 * 0.2, rel=1e-2)  # −K·Δf·τ


def test_both_convert_to_autodiff():
    for system, inputs in ((_Damping(), _Feet((0.01, 0.0))),
                           (ForceDifferenceControl(ForceDifferenceParams(), T),
                            {"force_z_desired": [100.0, 60.0], "force_z_l": [80.0],
                             "force_z_r": [80.0]})):
        ad = system.ToAutoDiffXd()
        context = ad.CreateDefaultContext()
        for name, value in inputs.items():
            ad.GetInputPort(name).FixValue(context, np.asarray(value, float))
        assert len(ad.get_output_port(0).Eval(context)) in (2, 4)


def test_a_lost_force_reading_drives_nothing_and_keeps_the_state_finite():
    """An F/T dropout (NaN COP and force) leaves foot damping and the force difference control
    leaking, never NaN.
    """
    lost = _Feet(cop_error_l=(0.02, 0.01))
    lost["cop_l"], lost["force_z_l"] = [math.nan, math.nan], [math.nan]
    assert np.all(np.isfinite(_Run(_Damping(), lost, 50)))
    control = ForceDifferenceControl(ForceDifferenceParams(), T)
    out = _Run(control, {"force_z_desired": [100.0, 100.0], "force_z_l": [math.nan],
                         "force_z_r": [100.0]}, 50)
    assert np.all(np.isfinite(out))
