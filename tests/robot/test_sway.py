"""The COMTEST body sway angle (coman_drake.robot.sway): its geometry on vectors with known
angles, the true and estimated readings of one pose agreeing when the sensors are exact, its
AutoDiff form, and the 100 Hz log of a short closed-loop run on a PRTS.
"""

import math

import numpy as np
import pytest
from pydrake.autodiffutils import AutoDiffXd
from pydrake.math import RollPitchYaw, RotationMatrix

from coman_drake.robot.sway import ESTIMATE_INPUTS, TRUTH_INPUTS, SwayAngle, SwayFromVector

ANKLE_IN_SOLE_M = [[0.01, 0.0, 0.09], [0.01, 0.0, 0.09]]


@pytest.mark.parametrize("d, expected_deg", [
    ([0.0, 0.0, 1.0], [0.0, 0.0]),
    ([1.0, 0.0, 1.0], [0.0, 45.0]),       # COM ahead (+x): positive about y (a positive pitch)
    ([0.0, -1.0, 1.0], [45.0, 0.0]),      # COM towards −y: positive about x (a positive roll)
    ([-math.sqrt(3.0), 0.0, 1.0], [0.0, -60.0]),
])
def test_sway_from_vector_has_the_known_angles(d, expected_deg):
    assert SwayFromVector(np.array(d)) == pytest.approx(expected_deg, abs=1e-12)


def _Quaternion(R):
    q = R.ToQuaternion()
    return np.array([q.w(), q.x(), q.y(), q.z()])


def _Pose(R, p):
    return np.concatenate([_Quaternion(R), p])


def _ConsistentInputs(rng):
    """One random pose of waist, support frame, COM and soles, given both as the ground truth in
    W and as exact sensor readings in the waist frame; and the sway it must give, from d.
    """
    R_W_waist = RotationMatrix(RollPitchYaw(*(rng.uniform(-0.3, 0.3, 2)), 0.0))
    p_W_waist = rng.uniform(-0.2, 0.2, 3) + [0.0, 0.0, 0.5]
    R_waist_support = RotationMatrix(RollPitchYaw(*rng.uniform(-0.2, 0.2, 3)))
    p_waist_support = rng.uniform(-0.1, 0.1, 3) + [0.0, 0.0, -0.4]
    com_support = rng.uniform(-0.05, 0.05, 3) + [0.0, 0.0, 0.35]
    com_waist = p_waist_support + R_waist_support.multiply(com_support)
    soles = {}
    for side, y in (("l", 0.07), ("r", -0.07)):
        R_waist_sole = RotationMatrix(RollPitchYaw(*rng.uniform(-0.2, 0.2, 3)))
        p_waist_sole = np.array([0.0, y, -0.45]) + rng.uniform(-0.02, 0.02, 3)
        soles[side] = (R_waist_sole, p_waist_sole)
    values = {"imu_rpy": RollPitchYaw(R_W_waist).vector(),
              "support_pose_in_waist": _Pose(R_waist_support, p_waist_support),
              "com_B": com_support,
              "true_com_W": p_W_waist + R_W_waist.multiply(com_waist)}
    ankles_W = []
    for side, (R, p) in soles.items():
        values[f"sole_position_{side}"] = p
        values[f"foot_orientation_{side}"] = _Quaternion(R)
        values[f"true_sole_pose_{side}_W"] = _Pose(R_W_waist.multiply(R),
                                                   p_W_waist + R_W_waist.multiply(p))
        ankles_W.append(p_W_waist + R_W_waist.multiply(p + R.multiply(ANKLE_IN_SOLE_M[0])))
    d = values["true_com_W"] - 0.5 * (ankles_W[0] + ankles_W[1])
    expected = [math.degrees(math.atan2(-d[1], d[2])), math.degrees(math.atan2(d[0], d[2]))]
    return values, expected


def _Evaluate(system, values):
    context = system.CreateDefaultContext()
    for name, _ in TRUTH_INPUTS + ESTIMATE_INPUTS:
        system.GetInputPort(name).FixValue(context, values[name])
    return (system.GetOutputPort("sway_true_deg").Eval(context),
            system.GetOutputPort("sway_estimated_deg").Eval(context))


@pytest.mark.parametrize("seed", range(5))
def test_true_and_estimated_sway_agree_when_the_sensors_are_exact(seed):
    """The estimate (IMU attitude, Σ_B, com_B and the soles in the waist frame) and the truth
    (COM and soles in W) of one consistent pose give the same sway, equal to the angles of the
    ankle-midpoint-to-COM vector computed here independently.
    """
    values, expected = _ConsistentInputs(np.random.default_rng(seed))
    true_deg, estimated_deg = _Evaluate(SwayAngle(ANKLE_IN_SOLE_M), values)
    assert true_deg == pytest.approx(expected, abs=1e-10)
    assert estimated_deg == pytest.approx(expected, abs=1e-10)


def test_an_imu_error_moves_only_the_estimate():
    """A 1° error in the IMU's pitch reading shifts the estimated sway about y by 1° (to first
    order) and leaves the truth alone.
    """
    values, expected = _ConsistentInputs(np.random.default_rng(7))
    values = dict(values, imu_rpy=values["imu_rpy"] + [0.0, math.radians(1.0), 0.0])
    true_deg, estimated_deg = _Evaluate(SwayAngle(ANKLE_IN_SOLE_M), values)
    assert true_deg == pytest.approx(expected, abs=1e-10)
    assert estimated_deg[1] - expected[1] == pytest.approx(1.0, abs=0.05)


def test_the_sway_converts_to_autodiff_and_gives_the_same_values():
    values, expected = _ConsistentInputs(np.random.default_rng(3))
    system = SwayAngle(ANKLE_IN_SOLE_M).ToAutoDiffXd()
    context = system.CreateDefaultContext()
    for name, _ in TRUTH_INPUTS + ESTIMATE_INPUTS:
        system.GetInputPort(name).FixValue(context, [AutoDiffXd(v) for v in values[name]])
    out = system.GetOutputPort("sway_estimated_deg").Eval(context)
    assert [v.value() for v in out] == pytest.approx(expected, abs=1e-10)


def test_bad_ankle_offsets_are_refused():
    with pytest.raises(ValueError, match="ankle_in_sole_m"):
        SwayAngle([[0.0, 0.0, 0.09]])
    with pytest.raises(ValueError, match="ankle_in_sole_m"):
        SwayAngle([[0.0, 0.0, math.nan], [0.0, 0.0, 0.09]])


def test_a_short_prts_trial_logs_the_sway_at_100_hz_with_the_plate_40_ms_late():
    """A closed-loop run (3 s of the 8° p-p PRTS about pitch, ideal sensing, the shipped
    stabiliser): the sway and the plate's angle logged every 10 ms; the plate plays the stimulus
    4 samples late; the true and estimated sway agree (exact sensors); the robot stands.
    """
    from coman_drake._internal import comtest
    from coman_drake.bench.comtest import TrialScenario
    from coman_drake.runs.experiments import RunExperiment

    scenario = TrialScenario("prts", "pitch", 8.0)
    scenario.duration_s = 3.0
    metrics, log = RunExperiment(scenario)
    assert not metrics["fell"]
    t = log["t_sway"]
    assert np.diff(t) == pytest.approx(0.01, abs=1e-9) and t[-1] == pytest.approx(3.0, abs=0.011)
    stimulus = comtest.PrtsStimulus(8.0)
    plate = log["sway_platform_deg"][:, 1]  # the plate joint's true angle (its servo tracks)
    n = len(t)
    error = [np.max(np.abs(plate[lag:n] - stimulus[: n - lag])) for lag in range(8)]
    assert int(np.argmin(error)) == 4 and error[4] < 0.01  # deg, against a 1° excursion
    assert np.max(np.abs(log["sway_platform_deg"][:, 0])) < 1e-3  # roll held (reaction only)
    assert log["sway_estimated_deg"] == pytest.approx(log["sway_true_deg"], abs=1e-6)
    assert np.ptp(log["sway_true_deg"][:, 1]) > 0.05  # the body did sway
