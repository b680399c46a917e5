"""The DCM stabiliser's estimator (coman_drake.controllers.dcm.estimator) against its
equations: the COM and the ankles in the gravity-aligned frame G from a consistent pose, the
measured ZMP, the LIPM observer's poles and its tracking of a LIPM trajectory, ξ = c + ċ/ω, and
the AutoDiff form.
"""

import math

import numpy as np
import pytest
from pydrake.math import RollPitchYaw, RotationMatrix

from coman_drake.controllers.dcm.estimator import (
    GRAVITY_M_S2,
    INPUTS,
    DcmEstimator,
    DcmEstimatorParams,
)

ANKLE = [[0.0, 0.0, 0.09], [0.0, 0.0, 0.09]]
T = 0.001


def _Quaternion(R):
    q = R.ToQuaternion()
    return np.array([q.w(), q.x(), q.y(), q.z()])


def _Pose(roll, pitch, com_G, half_width=0.07, cop=(0.0, 0.0), forces=(100.0, 100.0)):
    """Sensor readings of a robot whose waist has the given roll and pitch in W (yaw 0), its
    soles flat in W at ±half_width, its COM at ``com_G`` from the ankles' midpoint, in W.
    """
    R_W_waist = RotationMatrix(RollPitchYaw(roll, pitch, 0.0))
    R_waist_W = R_W_waist.inverse()
    waist_W = np.array([0.0, 0.0, 0.5])
    ankles_W = [np.array([0.0, y, 0.09]) for y in (half_width, -half_width)]
    mid_W = 0.5 * (ankles_W[0] + ankles_W[1])
    com_W = mid_W + np.asarray(com_G)
    values = {"imu_rpy": np.array([roll, pitch, 0.0]),
              "support_pose_in_waist": np.concatenate([[1.0, 0.0, 0.0, 0.0], np.zeros(3)]),
              "com_B": R_waist_W.multiply(com_W - waist_W),  # Σ_B at the waist, unrotated
              "cop_l": np.asarray(cop, float), "cop_r": np.asarray(cop, float),
              "force_z_l": [forces[0]], "force_z_r": [forces[1]]}
    for side, ankle in zip("lr", ankles_W):
        sole_W = ankle - [0.0, 0.0, 0.09]
        values[f"sole_position_{side}"] = R_waist_W.multiply(sole_W - waist_W)
        values[f"foot_orientation_{side}"] = _Quaternion(R_waist_W)
    return values


def _Estimator(**kw):
    params = DcmEstimatorParams(com_height_m=0.26, **kw)
    return DcmEstimator(params, T, ANKLE)


def _Evaluate(system, values):
    context = system.CreateDefaultContext()
    for name, _ in INPUTS:
        system.GetInputPort(name).FixValue(context, values[name])
    return {name: system.GetOutputPort(name).Eval(context) for name in
            ("com_G", "com_velocity_G", "dcm_G", "zmp_G", "zmp_valid", "ankles_G")}


@pytest.mark.parametrize("roll, pitch", [(0.0, 0.0), (0.1, -0.2), (-0.25, 0.15)])
def test_the_com_and_the_ankles_in_the_gravity_aligned_frame(roll, pitch):
    """Whatever the waist's attitude, the COM comes out at its place from the ankles' midpoint
    in a frame with z along gravity; at the first tick ξ = c (at rest).
    """
    com = [0.02, -0.01, 0.26]
    out = _Evaluate(_Estimator(), _Pose(roll, pitch, com))
    assert out["com_G"] == pytest.approx(com, abs=1e-12)
    assert out["ankles_G"] == pytest.approx([0, 0.07, 0, 0, -0.07, 0], abs=1e-12)
    assert out["com_velocity_G"] == pytest.approx([0, 0], abs=1e-15)
    assert out["dcm_G"] == pytest.approx(com[:2], abs=1e-12)


def test_the_measured_zmp_is_the_force_weighted_cop():
    """COPs at (0.03, 0.01) in each sole; forces 300 / 100 N: the ZMP at x 0.03 m and y
    (300·0.08 + 100·(−0.06)) / 400 below the ankles' midpoint's projection; unloaded feet give
    no ZMP (zmp_valid 0).
    """
    out = _Evaluate(_Estimator(), _Pose(0.05, 0.1, [0, 0, 0.26], cop=(0.03, 0.01),
                                        forces=(300.0, 100.0)))
    assert out["zmp_G"] == pytest.approx([0.03, (300 * 0.08 + 100 * -0.06) / 400], abs=1e-12)
    assert out["zmp_valid"][0] == 1.0
    out = _Evaluate(_Estimator(), _Pose(0, 0, [0, 0, 0.26], forces=(5.0, 5.0)))
    assert out["zmp_valid"][0] == 0.0


def test_the_observer_gains_put_both_error_poles_at_minus_lambda():
    est = _Estimator(observer_bandwidth_hz=3.0)
    omega, lam = math.sqrt(GRAVITY_M_S2 / 0.26), 2 * math.pi * 3.0
    assert est.omega() == pytest.approx(omega)
    l1, l2 = est.observer_gains()
    A = np.array([[-l1, 1.0], [omega ** 2 - l2, 0.0]])  # error dynamics
    assert np.linalg.eigvals(A) == pytest.approx([-lam, -lam], rel=1e-6)


class _LipmSource:
    """A LIPM trajectory about a fixed ZMP p: c(t) = p + (c0 − p)·cosh(ωt) + v0/ω·sinh(ωt)."""

    def __init__(self, omega, c0, v0, p):
        self.omega, self.c0, self.v0, self.p = omega, c0, v0, p

    def c(self, t):
        w = self.omega
        return self.p + (self.c0 - self.p) * math.cosh(w * t) + self.v0 / w * math.sinh(w * t)

    def v(self, t):
        w = self.omega
        return (self.c0 - self.p) * w * math.sinh(w * t) + self.v0 * math.cosh(w * t)


def test_the_observer_tracks_a_lipm_trajectory_and_the_dcm_is_c_plus_v_over_omega():
    """A COM moving on the LIPM about a ZMP at the ankles' midpoint (its COP under each ankle):
    after 1 s the estimated velocity is within 1 % of the true one (it started at 0), and the
    DCM output is c + ċ/ω of the true trajectory within 1 %.
    """
    est = _Estimator(observer_bandwidth_hz=4.0)
    context = est.CreateDefaultContext()
    lipm = _LipmSource(est.omega(), c0=0.002, v0=0.01, p=0.0)
    ticks = 1000
    for k in range(ticks + 1):
        t = k * T
        values = _Pose(0.0, 0.0, [lipm.c(t), 0.0, 0.26])
        for name, _ in INPUTS:
            est.GetInputPort(name).FixValue(context, values[name])
        out_v = est.GetOutputPort("com_velocity_G").Eval(context)
        out_xi = est.GetOutputPort("dcm_G").Eval(context)
        if k < ticks:
            state = est.EvalUniquePeriodicDiscreteUpdate(context)
            context.SetDiscreteState(state.get_vector().CopyToVector())
    t = ticks * T
    assert out_v[0] == pytest.approx(lipm.v(t), rel=0.01)
    c_hat = out_xi[0] - out_v[0] / est.omega()  # ξ = ĉ + v̂/ω, so ĉ is what ξ carries
    assert c_hat == pytest.approx(lipm.c(t), rel=1e-3)
    assert out_xi[0] == pytest.approx(lipm.c(t) + lipm.v(t) / est.omega(), rel=0.01)


def test_bad_settings_are_refused():
    with pytest.raises(ValueError, match="observer_bandwidth_hz"):
        DcmEstimatorParams(com_height_m=0.26, observer_bandwidth_hz=0.0)
    with pytest.raises(ValueError, match="com_height_m must be resolved"):
        DcmEstimator(DcmEstimatorParams(), T, ANKLE)


def test_the_estimator_converts_to_autodiff():
    est = _Estimator()
    ad = est.ToAutoDiffXd()
    context = ad.CreateDefaultContext()
    values = _Pose(0.1, -0.1, [0.01, 0.0, 0.26])
    for name, _ in INPUTS:
        ad.GetInputPort(name).FixValue(context, [v for v in np.asarray(values[name], float)])
    out = ad.GetOutputPort("com_G").Eval(context)
    assert [v.value() for v in out] == pytest.approx([0.01, 0.0, 0.26], abs=1e-12)


def test_a_lost_imu_reading_holds_the_observer_and_the_last_ankles():
    """After a finite tick, a NaN IMU reading holds ĉ, v̂ and reports the last finite ankles;
    a foot with a NaN force counts as unloaded.
    """
    system = _Estimator()
    context = system.CreateDefaultContext()
    values = _Pose(0.0, 0.0, [0.01, 0.0, 0.26])
    for name, _ in INPUTS:
        system.GetInputPort(name).FixValue(context, values[name])
    first = {n: system.GetOutputPort(n).Eval(context).copy() for n in ("ankles_G", "dcm_G")}
    context.SetDiscreteState(system.EvalUniquePeriodicDiscreteUpdate(context).get_vector()
                             .CopyToVector())
    system.GetInputPort("imu_rpy").FixValue(context, [math.nan, 0.0, 0.0])
    system.GetInputPort("force_z_l").FixValue(context, [math.nan])
    held = {n: system.GetOutputPort(n).Eval(context).copy() for n in ("ankles_G", "dcm_G",
                                                                      "zmp_valid")}
    assert held["ankles_G"] == pytest.approx(first["ankles_G"])
    assert np.all(np.isfinite(held["dcm_G"])) and held["zmp_valid"][0] == 0.0
    state = system.EvalUniquePeriodicDiscreteUpdate(context).get_vector().CopyToVector()
    assert np.all(np.isfinite(state))
