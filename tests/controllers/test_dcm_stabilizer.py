"""The DCM stabiliser as a kind (coman_drake.controllers.dcm): its targets in Σ_B from the
sensors, its parameters validated as controller.params, and a short closed-loop run.
"""

import math

import numpy as np
import pytest
from pydrake.math import RollPitchYaw, RotationMatrix

from coman_drake.controllers import CheckController, ResolveKind
from coman_drake.controllers.dcm.kind import DcmStabilizer
from coman_drake.controllers.dcm.targets import SupportTargets
from coman_drake.runs.experiments import RunExperiment
from coman_drake.scenario import LoadScenario

FEET = np.array([[1.0, 0, 0, 0, 0.0, 0.07, 0.0], [1.0, 0, 0, 0, 0.0, -0.07, 0.0]])
ANKLE = [[0.0, 0.0, 0.09], [0.0, 0.0, 0.09]]


def _Quaternion(R):
    q = R.ToQuaternion()
    return np.array([q.w(), q.x(), q.y(), q.z()])


@pytest.mark.parametrize("plate_roll, plate_pitch, waist_pitch", [(0.0, 0.0, 0.0),
                                                                   (0.05, 0.1, -0.2)])
def test_the_com_target_is_straight_above_the_support_centre_along_gravity(
        plate_roll, plate_pitch, waist_pitch):
    """The support tilted (roll, pitch) in W, the waist pitched anyhow: the COM target in Σ_B
    is H along gravity; ξ_d is that point's horizontal place from the ankles' midpoint in G; the
    torso target is the waist upright in G; the waist's own tilt cancels.
    """
    R_W_B = RotationMatrix(RollPitchYaw(plate_roll, plate_pitch, 0.0))
    R_W_waist = RotationMatrix(RollPitchYaw(0.0, waist_pitch, 0.0))
    R_waist_B = R_W_waist.inverse().multiply(R_W_B)
    block = SupportTargets(0.35, FEET, ANKLE)
    context = block.CreateDefaultContext()
    block.GetInputPort("imu_rpy").FixValue(context, [0.0, waist_pitch, 0.0])
    block.GetInputPort("support_pose_in_waist").FixValue(
        context, np.concatenate([_Quaternion(R_waist_B), np.zeros(3)]))
    block.GetInputPort("foot_height_offsets").FixValue(context, [0.004, -0.004])
    up_B = R_W_B.inverse().multiply(np.array([0.0, 0.0, 1.0]))
    com = block.GetOutputPort("com_position").Eval(context)
    assert com == pytest.approx(0.35 * up_B, abs=1e-12)
    xi = block.GetOutputPort("dcm_target_G").Eval(context)
    expected = R_W_B.multiply(0.35 * up_B - np.array([0.0, 0.0, 0.09]))[:2]
    assert xi == pytest.approx(expected, abs=1e-12)
    q = block.GetOutputPort("torso_orientation").Eval(context)
    assert q == pytest.approx(_Quaternion(R_W_B.inverse()), abs=1e-12)
    assert block.GetOutputPort("foot_pose_l").Eval(context)[4:] == pytest.approx([0, 0.07, 0.004])
    assert block.GetOutputPort("foot_pose_r").Eval(context)[4:] == pytest.approx([0, -0.07, -0.004])


def test_dcm_is_a_kind_of_this_package_with_its_params_checked():
    assert isinstance(ResolveKind("dcm"), DcmStabilizer)
    scenario = LoadScenario("controller:\n  kind: dcm\n  params: {dcm_gain: 2.5}\n")
    assert CheckController(scenario).dcm_gain == 2.5
    with pytest.raises(ValueError, match=r"controller.params.dcm_gain = -1.0: accepted range"):
        CheckController(LoadScenario("controller:\n  kind: dcm\n  params: {dcm_gain: -1.0}\n"))
    with pytest.raises(ValueError, match=r"controller.params.zmp_gain: unknown parameter"):
        CheckController(LoadScenario("controller:\n  kind: dcm\n  params: {zmp_gain: 1.0}\n"))


def test_the_dcm_stabiliser_stands_on_the_still_platform():
    """One second on the flat platform: no fall, the DCM near its target, every block's
    diagnostic logged, the IK's residual small.
    """
    scenario = LoadScenario("base: exp4\nduration_s: 1.0\ncontroller: {kind: dcm}\n"
                            "platform: {roll: {type: constant}, pitch: {type: constant}}\n")
    metrics, log = RunExperiment(scenario)
    assert metrics["controller"] == "dcm" and metrics["extensions"] == []
    assert not metrics["fell"] and metrics["torso_tilt_max_deg"] < 2.0
    assert np.max(np.abs(log["dcm_G"][-1])) < 0.01  # m, from the ankles' midpoint
    for name in ("zmp_G", "zmp_desired_G", "ankle_offsets", "foot_height_offsets"):
        assert np.all(np.isfinite(log[name]))
    assert metrics["ik_residual_max"] < 1e-5
    assert not math.isnan(metrics["support_margin_min_m"])


def test_a_walking_scenario_with_the_dcm_stabiliser_is_refused_with_the_reason():
    """The DCM stabiliser does not walk here: the pattern plans joint-space support phases, not
    a ZMP; a walking scenario of kind dcm fails before anything is built, saying so.
    """
    scenario = LoadScenario("base: exp5\ncontroller: {kind: dcm}\n")
    with pytest.raises(ValueError, match=r"controller.kind = 'dcm' with walking.enabled: this "
                                         r"stabiliser does not walk \(the walking pattern plans"):
        CheckController(scenario)



def test_the_fault_suite_refuses_a_walking_experiment_for_the_dcm_stabiliser_before_running():
    from coman_drake.runs.faults import SuiteConfig, SuiteRuns

    with pytest.raises(ValueError, match=r"faults: exp5: controller.kind = 'dcm' with "
                                         r"walking.enabled: this stabiliser does not walk"):
        SuiteRuns(SuiteConfig(experiments=["exp4", "exp5"], controller="dcm"))
    runs = SuiteRuns(SuiteConfig(experiments=["exp4"], controller="dcm", classes=["imu_bias"]))
    assert runs and all(r.scenario.controller.kind == "dcm" or r.baseline for r in runs)


def test_the_sag_offset_is_the_shared_block_and_holds_the_standing_pose_at_rest():
    """With ``sag_compensation`` the references at rest are the standing pose plus the paper's
    flat-ground sag offset Δ = τ_j / K_j (the shared ``SagCompensation``), a constant block
    added to the IK's references; without it no such block.
    """
    from pydrake.systems.framework import DiagramBuilder

    from coman_drake.diagram import AddComanOnPlatform, AddStabilizer
    from coman_drake.extensions.sag_compensation import SagCompensation, SagTableSpec
    from coman_drake.robot.model import StandingStartOf
    from coman_drake.robot.series_elastic_actuators import JointStiffness

    def Parts(text):
        scenario = LoadScenario(text).validate()
        builder = DiagramBuilder()
        coman = AddComanOnPlatform(builder, scenario)
        return scenario, AddStabilizer(builder, coman, scenario)

    on, parts = Parts("base: exp4\ncontroller: {kind: dcm, params: {sag_compensation: true}}\n")
    standing_q = StandingStartOf(on.robot.standing).standing_q
    sag = SagCompensation(standing_q, SagTableSpec(tuple(JointStiffness(on.robot.actuators)),
                                                   slope_range_deg=0.0))
    assert np.max(np.abs(sag)) > 1e-3  # rad: the weight bends the joints measurably
    assert parts.reference_q == pytest.approx(standing_q + sag, abs=1e-12)
    assert "sag_offset" in parts.systems
    _, off = Parts("base: exp4\ncontroller: {kind: dcm}\n")
    assert "sag_offset" not in off.systems
    assert off.reference_q == pytest.approx(standing_q, abs=1e-12)
