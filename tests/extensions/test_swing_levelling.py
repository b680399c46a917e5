"""Tests of coman_drake.extensions.swing_levelling: the swing sole levelled against the measured
stance leg (eqs. E1-E2 of the module docstring).
"""

import numpy as np
import pytest
from pydrake.autodiffutils import AutoDiffXd
from pydrake.common.eigen_geometry import Quaternion
from pydrake.math import RigidTransform, RollPitchYaw, RotationMatrix

from coman_drake.extensions.swing_levelling import SwingSoleLevelling, SwingSoleLevelling_
from coman_drake.robot.model import (
    LEG_JOINT_NAMES,
    LegJoints,
    MakeComanPlant,
    SetStandingState,
    StandingJointPositions,
)
from coman_drake.stabilizer.com_inverse_kinematics import ComInverseKinematics

PERIOD_S = 0.001
FLAT = np.array([1.0, 0.0, 0.0, 0.0])


def _R(q):
    q = np.asarray(q, dtype=float)
    return RotationMatrix(Quaternion(q / np.linalg.norm(q)))


def _Q(R):
    return R.ToQuaternion().wxyz()


def _Run(block, feet, torso, measured, weights):
    """One evaluation: (corrected foot_pose_l, foot_pose_r, levelling_angle)."""
    context = block.CreateDefaultContext()
    for side, pose in zip("lr", feet):
        block.GetInputPort(f"foot_pose_{side}").FixValue(context, pose)
    block.GetInputPort("torso_orientation").FixValue(context, torso)
    for side, q in zip("lr", measured):
        block.GetInputPort(f"foot_orientation_{side}").FixValue(context, q)
    block.GetInputPort("swing_weights").FixValue(context, weights)
    return tuple(block.GetOutputPort(name).Eval(context).copy()
                 for name in ("foot_pose_l", "foot_pose_r", "levelling_angle"))


def _Feet(lift_r_m=0.01):
    return [np.concatenate([FLAT, [0.0, 0.0726, 0.0]]),
            np.concatenate([FLAT, [0.0, -0.0726, lift_r_m]])]


def test_ports_and_difference_equation():
    """The block's ports have the names and sizes of its docstring; it is a difference equation."""
    block = SwingSoleLevelling(PERIOD_S)
    assert block.IsDifferenceEquationSystem() == (True, PERIOD_S)
    assert [(block.get_input_port(i).get_name(), block.get_input_port(i).size())
            for i in range(block.num_input_ports())] == [
        ("foot_pose_l", 7), ("foot_pose_r", 7), ("torso_orientation", 4),
        ("foot_orientation_l", 4), ("foot_orientation_r", 4), ("swing_weights", 2)]
    assert [(block.get_output_port(i).get_name(), block.get_output_port(i).size())
            for i in range(block.num_output_ports())] == [
        ("foot_pose_l", 7), ("foot_pose_r", 7), ("levelling_angle", 2)]
    with pytest.raises(ValueError, match="period"):
        SwingSoleLevelling(-0.001)


def test_no_deflection_or_zero_weight_passes_the_targets_through():
    """Measured waist = commanded waist: C = I; a zero weight: no correction at all."""
    block = SwingSoleLevelling(PERIOD_S)
    feet = _Feet()
    torso = _Q(RotationMatrix(RollPitchYaw(0.02, -0.05, 0.0)))
    # The IK's waist at R_BC with flat soles: each sole in the waist frame is R_BCᵀ.
    in_waist = _Q(_R(torso).inverse())
    left, r, angle = _Run(block, feet, torso, [in_waist, in_waist], [0.0, 1.0])
    np.testing.assert_allclose(left, feet[0], atol=1e-12)
    np.testing.assert_allclose(r, feet[1], atol=1e-12)
    np.testing.assert_allclose(angle, [0.0, 0.0], atol=1e-9)
    deflected = _Q(RotationMatrix(RollPitchYaw(0.0, 0.04, 0.0)))
    left, r, angle = _Run(block, feet, FLAT, [deflected, deflected], [0.0, 0.0])
    np.testing.assert_array_equal(left, feet[0])
    np.testing.assert_array_equal(r, feet[1])
    np.testing.assert_array_equal(angle, [0.0, 0.0])


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_full_weight_puts_the_swing_sole_where_planned_with_the_measured_waist(seed):
    """Eqs. E1-E2 with w = 1, arbitrary rotations: a waist at its *measured* orientation
    (the stance sole at its target) that realises the corrected target relative to the
    commanded waist carries the swing sole exactly to the planned orientation; the stance sole's
    target is unchanged; the angle output is the correction's angle.
    """
    rng = np.random.default_rng(seed)

    def random_rotation(scale):
        return RotationMatrix(RollPitchYaw(*(scale * rng.standard_normal(3))))

    R_BO, R_BS = random_rotation(0.05), random_rotation(0.05)  # stance (left), swing (right)
    R_BC = random_rotation(0.05)  # commanded waist
    R_BWa = R_BC.multiply(random_rotation(0.04))  # the measured waist: turned by a deflection
    R_WaO = R_BWa.inverse().multiply(R_BO)  # the stance sole as the encoders see it
    feet = [np.concatenate([_Q(R_BO), [0.0, 0.07, 0.0]]),
            np.concatenate([_Q(R_BS), [0.0, -0.07, 0.01]])]
    block = SwingSoleLevelling(PERIOD_S)
    left, r, angle = _Run(block, feet, _Q(R_BC), [_Q(R_WaO), FLAT], [0.0, 1.0])
    np.testing.assert_array_equal(left, feet[0])
    np.testing.assert_array_equal(r[4:], feet[1][4:])
    # The swing leg realises R_BCᵀ·R_BS' relative to the waist; the waist is at R_BWa.
    realised = R_BWa.multiply(R_BC.inverse()).multiply(_R(r[:4]))
    assert realised.InvertAndCompose(R_BS).ToAngleAxis().angle() < 1e-9
    C = R_BC.multiply(R_BWa.inverse())
    assert angle[1] == pytest.approx(C.ToAngleAxis().angle(), abs=1e-9)
    assert angle[0] == 0.0


def test_half_weight_turns_about_half_way_and_the_left_foot_is_levelled_the_same_way():
    """A weight of ½ turns the left swing sole about half the stance leg's deflection."""
    block = SwingSoleLevelling(PERIOD_S)
    feet = _Feet()
    deflection = RotationMatrix(RollPitchYaw(0.0, 0.035, 0.0))  # the waist pitched 2° forward
    measured = _Q(deflection.inverse())  # a flat stance sole seen from the pitched waist
    _, _, full = _Run(block, feet, FLAT, [FLAT, measured], [1.0, 0.0])
    _, _, half = _Run(block, feet, FLAT, [FLAT, measured], [0.5, 0.0])
    assert full[0] == pytest.approx(0.035, rel=1e-9)
    assert half[0] == pytest.approx(0.0175, rel=1e-3)  # normalised lerp: ~half the angle
    assert full[1] == half[1] == 0.0


def test_faulty_measurements_pass_the_target_through():
    """A NaN encoder reading (DESIGN.md §7) or a zero quaternion: that foot is not corrected."""
    block = SwingSoleLevelling(PERIOD_S)
    feet = _Feet()
    for bad in ([np.nan, 0, 0, 0], [0.0, 0.0, 0.0, 0.0]):
        left, r, angle = _Run(block, feet, FLAT, [bad, bad], [1.0, 1.0])
        np.testing.assert_array_equal(left, feet[0])
        np.testing.assert_array_equal(r, feet[1])
        np.testing.assert_array_equal(angle, [0.0, 0.0])
    _, r, _ = _Run(block, feet, [np.nan] * 4, [FLAT, FLAT], [0.0, 1.0])
    np.testing.assert_array_equal(r, feet[1])
    tilted = _Q(RotationMatrix(RollPitchYaw(0.0, 0.04, 0.0)))
    for weight in (np.nan, 1.5, -0.5):  # outside (0, 1]: not a planned swing weight
        _, r, angle = _Run(block, feet, FLAT, [tilted, FLAT], [0.0, weight])
        np.testing.assert_array_equal(r, feet[1])
        np.testing.assert_array_equal(angle, [0.0, 0.0])
    _, r, angle = _Run(block, feet, FLAT, [tilted, FLAT], [0.0, 1.0])
    assert angle[1] == pytest.approx(0.04)  # the same inputs, a valid weight: corrected


def test_autodiff_gives_the_same_values_and_the_derivative_of_the_correction():
    """AutoDiffXd gives the float values; the correction's angle follows the stance turn one for one."""
    block = SwingSoleLevelling(PERIOD_S)
    ad_block = block.ToAutoDiffXd()
    assert isinstance(ad_block, SwingSoleLevelling_[AutoDiffXd])
    feet = _Feet()
    pitch_rad = 0.03
    measured = _Q(RotationMatrix(RollPitchYaw(0.0, -pitch_rad, 0.0)))
    _, r, angle = _Run(block, feet, FLAT, [measured, FLAT], [0.0, 1.0])
    context = ad_block.CreateDefaultContext()
    for side, pose in zip("lr", feet):
        ad_block.GetInputPort(f"foot_pose_{side}").FixValue(
            context, [AutoDiffXd(v) for v in pose])
    ad_block.GetInputPort("torso_orientation").FixValue(context, [AutoDiffXd(v) for v in FLAT])
    # d/dθ of the measured stance sole's pitch.
    half = 0.5 * -pitch_rad
    ad_measured = [AutoDiffXd(np.cos(half), [-0.5 * np.sin(half)]), AutoDiffXd(0.0, [0.0]),
                   AutoDiffXd(np.sin(half), [0.5 * np.cos(half)]), AutoDiffXd(0.0, [0.0])]
    ad_block.GetInputPort("foot_orientation_l").FixValue(context, ad_measured)
    ad_block.GetInputPort("foot_orientation_r").FixValue(context, [AutoDiffXd(v) for v in FLAT])
    ad_block.GetInputPort("swing_weights").FixValue(context, [AutoDiffXd(0.0), AutoDiffXd(1.0)])
    ad_r = ad_block.GetOutputPort("foot_pose_r").Eval(context)
    np.testing.assert_allclose([x.value() for x in ad_r], r, atol=1e-12)
    ad_angle = ad_block.GetOutputPort("levelling_angle").Eval(context)
    assert ad_angle[1].value() == pytest.approx(angle[1], abs=1e-12)
    # The correction's angle grows one for one with the stance leg's measured turn.
    assert ad_angle[1].derivatives()[0] == pytest.approx(np.sign(angle[1]) * -1.0, rel=1e-6)
    assert ad_block.EvalUniquePeriodicDiscreteUpdate(context).get_vector(0).size() == 16


def test_the_ik_with_a_deflected_stance_leg_lands_the_swing_sole_level():
    """Through the real COM IK and the model's kinematics: the stance (left) ankle deflected by
    2° in pitch, as its series-elastic actuator lets it, turns the waist; the swing sole solved
    without the block comes out 2° off the stance sole, with it level to < 0.01°.
    """
    plant = MakeComanPlant()
    context = plant.CreateDefaultContext()
    SetStandingState(plant, context, StandingJointPositions(plant), RigidTransform())
    com = plant.CalcCenterOfMassPositionInWorld(context)
    feet = [np.concatenate([_Q(plant.GetFrameByName(f"{s}_sole").CalcPoseInWorld(context)
                                .rotation()),
                            plant.GetFrameByName(f"{s}_sole").CalcPoseInWorld(context)
                            .translation()]) for s in "lr"]
    feet[1][6] += 0.01  # the right foot swings, 1 cm up
    ik = ComInverseKinematics(plant, PERIOD_S)

    def solve(foot_r):
        ik_context = ik.CreateDefaultContext()
        for port, value in zip(("com_position", "torso_orientation", "foot_pose_l",
                                "foot_pose_r"), (com, FLAT, feet[0], foot_r)):
            ik.GetInputPort(port).FixValue(ik_context, value)
        for _ in range(5):
            q = ik.GetOutputPort("joint_position_reference").Eval(ik_context).copy()
            ik_context.SetDiscreteState(ik.EvalUniquePeriodicDiscreteUpdate(ik_context).value())
        return q

    def pose(q_legs):  # the soles' relative orientation for these joint angles
        for joint, angle in zip(LegJoints(plant), q_legs):
            joint.set_angle(context, angle)
        X_l = plant.GetFrameByName("l_sole").CalcPoseInWorld(context)
        X_r = plant.GetFrameByName("r_sole").CalcPoseInWorld(context)
        waist = plant.GetBodyByName("waist").EvalPoseInWorld(context)
        return X_l.rotation().InvertAndCompose(X_r.rotation()), \
            waist.rotation().InvertAndCompose(X_l.rotation())

    q_cmd = solve(feet[1])
    deflection = np.zeros(12)
    deflection[LEG_JOINT_NAMES.index("LAnkSag")] = np.radians(2.0)
    R_lr, R_WaL = pose(q_cmd + deflection)  # the stance leg as its encoders read it
    assert np.degrees(R_lr.ToAngleAxis().angle()) == pytest.approx(2.0, abs=0.05)
    block = SwingSoleLevelling(PERIOD_S)
    _, foot_r, angle = _Run(block, feet, FLAT, [_Q(R_WaL), FLAT], [0.0, 1.0])
    assert np.degrees(angle[1]) == pytest.approx(2.0, abs=0.05)
    q_lev = solve(foot_r)
    right = slice(6, 12)
    q_real = q_cmd + deflection
    q_real[right] = q_lev[right]  # the swing leg follows the levelled solution
    R_lr, _ = pose(q_real)
    assert np.degrees(R_lr.ToAngleAxis().angle()) < 0.01
