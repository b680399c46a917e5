"""Tests of coman_drake.extensions.sag_compensation: the offsets hold the IK's posture
statically, flat and on a slope, on both feet and on one.
"""

import types

import numpy as np
import pytest
from pydrake.autodiffutils import AutoDiffXd, InitializeAutoDiff
from pydrake.math import RigidTransform
from pydrake.multibody.tree import JacobianWrtVariable

from coman_drake.diagram import AdmittanceParamsOf
from coman_drake.extensions.sag_compensation import (
    PendulumGravity,
    SagCompensation,
    SagCompensationTable,
    SagCompensator,
    SagOffset,
    SagTableSpecOf,
    SlopePosture,
    SupportSagTables,
)
from coman_drake.robot.model import (
    LEG_JOINT_NAMES,
    LegJoints,
    MakeComanPlant,
    SetStandingState,
    StandingJointPositions,
    StandingPose,
    StaticStandingState,
)
from coman_drake.robot.series_elastic_actuators import JointStiffness, SeaParams
from coman_drake.runs.experiments import LoadExperiment
from coman_drake.scenario import LoadScenario, Scenario, ScenarioError

WALK_PERIOD_S = 0.001  # the control period of the walking-block tests, s

PITCH_JOINTS = [0, 3, 5, 6, 9, 11]  # HipSag, KneeSag, AnkSag of both legs


def Spec(scenario):
    """The tables' configuration (``SagTableSpecOf``) in the stabiliser ``scenario`` builds:
    its control period, the SEA's joint stiffnesses and the resolved admittance parameters.
    """
    loop = types.SimpleNamespace(
        scenario=scenario, period_s=scenario.control_period_s,
        joint_stiffness_Nm_per_rad=JointStiffness(scenario.robot.actuators),
        admittance_params=AdmittanceParamsOf(scenario))
    return SagTableSpecOf(loop)


@pytest.fixture(scope="module")
def setup():
    scenario = Scenario()
    plant = MakeComanPlant()
    standing_q = StandingJointPositions(plant)
    return scenario, plant, standing_q


def test_pendulum_gravity_is_along_minus_b():
    """Gravity in Σ_B is −g·b of eq. 21: vertical at q0 = 0, tilted by q0 about each axis."""
    g = PendulumGravity([0.0, 0.0])
    np.testing.assert_allclose(g, [0.0, 0.0, -9.81])
    g = PendulumGravity([0.0, np.radians(8.0)])  # leaning forward: gravity has −x... along −b
    np.testing.assert_allclose(np.linalg.norm(g), 9.81)
    np.testing.assert_allclose(np.degrees(np.arctan2(-g[0], -g[2])), 8.0)
    g = PendulumGravity([np.radians(5.0), 0.0])
    np.testing.assert_allclose(np.degrees(np.arctan2(g[1], -g[2])), 5.0)


def test_flat_offset_holds_the_standing_pose(setup):
    """The flat offset τ/K holds the standing pose statically, each pitch joint's by hand statics."""
    scenario, plant, standing_q = setup
    k = JointStiffness(scenario.robot.actuators)
    offset = SagCompensation(standing_q, Spec(scenario))
    q, _, tau = StaticStandingState(standing_q + offset, k, plant=plant)
    np.testing.assert_allclose(q, standing_q, atol=1e-8)
    # The offset is the deflection τ/K of each joint (K (q_ref − q) = τ).
    np.testing.assert_allclose(offset, tau / k, atol=1e-8)
    # Independently of the static solver: standing symmetric on flat ground, each sole carries
    # half the weight with its COP under the COM (in x), so each pitch joint's torque balances
    # the moment about its axis of that reaction and of the weights of the bodies outboard of it.
    context = plant.CreateDefaultContext()
    SetStandingState(plant, context, standing_q, RigidTransform())
    g = 9.81
    com = plant.CalcCenterOfMassPositionInWorld(context)
    weight = plant.CalcTotalMass(context) * g
    for i in PITCH_JOINTS:
        joint = plant.GetJointByName(LEG_JOINT_NAMES[i])
        X_WJ = joint.frame_on_child().CalcPoseInWorld(context)
        axis, p_J = X_WJ.rotation().multiply(joint.revolute_axis()), X_WJ.translation()
        side = "l" if LEG_JOINT_NAMES[i].startswith("L") else "r"
        sole = plant.GetBodyByName(f"{side}_foot_plate").EvalPoseInWorld(context).translation()
        moment = np.cross([com[0], sole[1], 0.0] - p_J, [0.0, 0.0, weight / 2])
        for b in plant.GetBodiesKinematicallyAffectedBy([joint.index()]):
            body = plant.get_body(b)
            p_com = body.EvalPoseInWorld(context).multiply(body.default_com())
            moment += np.cross(p_com - p_J, [0.0, 0.0, -body.default_mass() * g])
        assert offset[i] == pytest.approx(-(moment @ axis) / k[i], rel=1e-6, abs=1e-9)


@pytest.mark.parametrize("q0_deg", [(0.0, 8.0), (0.0, -8.0), (4.0, 0.0)])
def test_slope_offset_holds_the_slope_posture(setup, q0_deg):
    """On a slope the offset holds the IK's slope posture, and differs from the flat one by > 0.3°."""
    scenario, plant, standing_q = setup
    q0 = np.radians(q0_deg)
    posture = SlopePosture(standing_q, Spec(scenario), q0)
    assert posture is not None
    k = JointStiffness(scenario.robot.actuators)
    offset = SagOffset(posture, k, q0, plant)
    q, _, _ = StaticStandingState(posture + offset, k, PendulumGravity(q0), plant=plant)
    np.testing.assert_allclose(q, posture, atol=1e-8)
    # On a slope the load differs from flat ground: the flat offset would leave the joints
    # deflected by more than 0.3° somewhere.
    flat = SagCompensation(standing_q, Spec(scenario))
    assert np.max(np.abs(np.degrees(offset - flat))) > 0.3


def test_slope_posture_is_unreachable_far_out_laterally(setup):
    """The COM IK cannot reach the posture of a 12° lateral equilibrium: None."""
    scenario, _, standing_q = setup
    assert SlopePosture(standing_q, Spec(scenario), np.radians([12.0, 0.0])) is None


def test_table_and_compensator(setup):
    """The table spans ±20°, the block interpolates it per axis, superposes, holds, and AutoDiffs."""
    scenario, plant, standing_q = setup
    grid, table = SagCompensationTable(standing_q, Spec(scenario))
    assert grid[0] == pytest.approx(-np.radians(20.0)) and grid[-1] == pytest.approx(
        np.radians(20.0))
    centre = grid.size // 2
    # At q0 = 0 the table holds the offset of the IK's own flat posture, within 0.1° of the
    # fixed flat-ground offset of the standing pose.
    flat = table[1, centre]
    np.testing.assert_allclose(table[0, centre], flat, atol=1e-12)
    k = JointStiffness(scenario.robot.actuators)
    np.testing.assert_allclose(flat, SagOffset(SlopePosture(standing_q, Spec(scenario), [0.0, 0.0]), k),
                               atol=1e-8)
    np.testing.assert_allclose(flat, SagCompensation(standing_q, Spec(scenario)), atol=np.radians(0.1))
    assert SagCompensationTable(standing_q, Spec(scenario))[1] is table  # cached
    sag = SagCompensator(grid, table)
    context = sag.CreateDefaultContext()

    def offset(q0):
        sag.GetInputPort("equilibrium").FixValue(context, q0)
        return np.array(sag.GetOutputPort("joint_offset").Eval(context))

    np.testing.assert_allclose(offset([0.0, 0.0]), flat, atol=1e-12)
    np.testing.assert_allclose(offset([0.0, grid[centre + 2]]), table[1, centre + 2], atol=1e-12)
    mid = 0.5 * (grid[centre + 1] + grid[centre + 2])
    np.testing.assert_allclose(offset([0.0, mid]),
                               0.5 * (table[1, centre + 1] + table[1, centre + 2]), atol=1e-12)
    # The axes superpose: Δ(q0x, q0y) = Δx(q0x) + Δy(q0y) − Δ(0).
    np.testing.assert_allclose(offset([grid[centre - 1], grid[centre + 3]]),
                               table[0, centre - 1] + table[1, centre + 3] - flat, atol=1e-12)
    # Held beyond the range.
    np.testing.assert_allclose(offset([0.0, 1.0]), table[1, -1], atol=1e-12)
    # AutoDiff: the value matches and the derivative is the table's slope.
    ad = sag.ToAutoDiffXd()
    ad_context = ad.CreateDefaultContext()
    ad.GetInputPort("equilibrium").FixValue(ad_context, InitializeAutoDiff(
        np.array([0.0, mid])).reshape(-1))
    out = ad.GetOutputPort("joint_offset").Eval(ad_context)
    assert isinstance(out[0], AutoDiffXd)
    values = np.array([v.value() for v in out])
    derivs = np.array([v.derivatives() for v in out])
    np.testing.assert_allclose(values, offset([0.0, mid]), atol=1e-12)
    slope = (table[1, centre + 2] - table[1, centre + 1]) / (grid[centre + 2] - grid[centre + 1])
    np.testing.assert_allclose(derivs[:, 1], slope, atol=1e-9)


def test_compensator_float_path_equals_generic_path():
    """The float block's interpolation (bisect, precomputed slopes) gives bit for bit the values
    of the scalar-generic one (its AutoDiffXd conversion), inside, at and beyond the grid, on
    both axes and with the walking blend; a NaN equilibrium gives NaN offsets on both.
    """
    rng = np.random.default_rng(7)
    grid = np.sort(rng.uniform(-0.3, 0.3, 9))
    table, support = rng.normal(size=(2, 9, 12)), rng.normal(size=(2, 2, 9, 12))
    for tables in ((table,), (table, support)):
        sag = SagCompensator(grid, *tables)
        ad = sag.ToAutoDiffXd()
        contexts = sag.CreateDefaultContext(), ad.CreateDefaultContext()
        cases = [[grid[0], grid[-1]], [grid[3], grid[4]], [-1.0, 1.0], [0.0, np.nan]] + \
            rng.uniform(-0.35, 0.35, (20, 2)).tolist()
        for q0 in cases:
            for weight in ([0.2, 0.5, 0.9] if len(tables) == 2 else [None]):
                out = []
                for system, context in zip((sag, ad), contexts):
                    system.GetInputPort("equilibrium").FixValue(context, np.array(q0))
                    if weight is not None:
                        system.GetInputPort("support_weight_l").FixValue(context, [weight])
                    value = system.GetOutputPort("joint_offset").Eval(context)
                    out.append(np.array([getattr(v, "value", lambda: v)() for v in value],
                                        dtype=float))
                if np.isnan(q0[1]):
                    assert np.all(np.isnan(out[0])) and np.all(np.isnan(out[1]))
                else:
                    np.testing.assert_array_equal(out[0], out[1])


def test_compensator_rejects_bad_tables():
    """A grid not strictly increasing or offsets of the wrong shape are refused, naming them."""
    with pytest.raises(ValueError, match="grid_rad"):
        SagCompensator([0.0, 0.0], np.zeros((2, 2, 12)))
    with pytest.raises(ValueError, match="offsets"):
        SagCompensator([0.0, 1.0], np.zeros((2, 3, 12)))


def test_range_is_validated():
    """A slope range out of [0, 30] deg is refused naming its field and range."""
    with pytest.raises(ScenarioError, match=r"controller\.sag_compensation\.slope_range_deg = "
                                            r"-1\.0: accepted range \[0, 30\] deg"):
        LoadScenario("controller: {sag_compensation: {slope_range_deg: -1.0}}")


# --- the walking additions (README "Walking in place"); every expected value is recomputed
# here from the stated equations, not read from the blocks.
# ---------------------------------------------------------------------------------------------
# Single-support sag offsets.

@pytest.fixture(scope="module")
def walking_setup():
    plant = MakeComanPlant()
    q = StandingJointPositions(plant, StandingPose(knee_rad=0.8))
    return plant, q, JointStiffness(SeaParams())


def _BelowKneeGravityTorque(plant, q, side):
    """The gravity torque (N·m) of shank + foot of ``side`` about its knee axis, soles flat:
    Σ m_i g · (moment arm of body i's COM about the knee axis), written out from the bodies.
    """
    context = plant.CreateDefaultContext()
    for joint, value in zip(LegJoints(plant), q):
        joint.set_angle(context, value)
    sole = plant.GetFrameByName(f"{side}_sole")
    # Orient the robot so that the sole is flat (its frame parallel to the world).
    waist = plant.GetBodyByName("waist")
    X_WSole = sole.CalcPoseInWorld(context)
    plant.SetFreeBodyPose(context, waist, X_WSole.inverse() @ plant.EvalBodyPoseInWorld(
        context, waist))
    knee = plant.GetJointByName(f"{side.upper()}KneeSag")
    X_WK = knee.frame_on_child().CalcPoseInWorld(context)
    axis_W = X_WK.rotation() @ knee.revolute_axis()
    prefix = "L" if side == "l" else "R"
    torque = 0.0
    for name in (f"{prefix}LowLeg", f"{prefix}FootMot", f"{prefix}Foot", f"{side}_foot_plate"):
        body = next(b for b in (plant.get_body(i) for i in plant.GetBodyIndices(
            plant.GetModelInstanceByName("coman"))) if b.name().lower() == name.lower())
        p_com = plant.EvalBodyPoseInWorld(context, body).multiply(
            body.CalcCenterOfMassInBodyFrame(context))
        f = np.array([0.0, 0.0, -9.81 * body.get_mass(context)])
        torque += np.cross(p_com - X_WK.translation(), f) @ axis_W
    return torque


def test_single_support_swing_knee_carries_only_its_shank(walking_setup):
    """On one foot the swing knee's offset holds only its shank and foot, against the double-support sign."""
    plant, q, k = walking_setup
    knee_r = LEG_JOINT_NAMES.index("RKneeSag")
    offset = SagOffset(q, k, (0.0, 0.0), plant, support="left")
    # The swing knee's joint torque holds the shank and foot against gravity: τ = −(gravity
    # torque about the axis), so Δ = τ/K.
    expected = -_BelowKneeGravityTorque(plant, q, "r") / k[knee_r]
    assert offset[knee_r] == pytest.approx(expected, rel=0.02, abs=1e-4)
    # ...much less than in double support, where it carries half the robot (opposite sign).
    double = SagOffset(q, k, (0.0, 0.0), plant)
    assert abs(offset[knee_r]) < 0.5 * abs(double[knee_r])
    assert np.sign(offset[knee_r]) != np.sign(double[knee_r])


def test_single_support_stance_leg_carries_the_robot(walking_setup):
    """On one foot the stance knee carries about twice its double-support load; left and right mirror."""
    plant, q, k = walking_setup
    knee_l = LEG_JOINT_NAMES.index("LKneeSag")
    left = SagOffset(q, k, (0.0, 0.0), plant, support="left")
    right = SagOffset(q, k, (0.0, 0.0), plant, support="right")
    double = SagOffset(q, k, (0.0, 0.0), plant)
    assert abs(left[knee_l]) > 1.8 * abs(double[knee_l])  # about twice the load
    # Mirror symmetry: pitch joints swap legs, roll and yaw joints swap and change sign.
    sign = np.array([1.0 if n.endswith("Sag") else -1.0 for n in LEG_JOINT_NAMES[:6]])
    np.testing.assert_allclose(right[6:], sign * left[:6], atol=2e-4)
    np.testing.assert_allclose(right[:6], sign * left[6:], atol=2e-4)
    with pytest.raises(ValueError, match="support"):
        SagOffset(q, k, (0.0, 0.0), plant, support="both")


def test_single_support_statics_balance_the_robot(walking_setup):
    """With the stance sole's wrench, the joint torques of SagOffset balance gravity: the
    generalized force balance τ_g + Jᵀλ + [0; τ] = 0 holds on every coordinate.
    """
    plant, q, k = walking_setup
    offset = SagOffset(q, k, (0.0, 0.1), plant, support="right")
    tau = offset * k
    from coman_drake.robot.model import WaistPoseForFlatSoles

    plant.mutable_gravity_field().set_gravity_vector(PendulumGravity((0.0, 0.1)))
    try:
        context = plant.CreateDefaultContext()
        joints = LegJoints(plant)
        soles = [plant.GetFrameByName("l_sole"), plant.GetFrameByName("r_sole")]
        waist = plant.GetBodyByName("waist")
        plant.SetFreeBodyPose(context, waist, WaistPoseForFlatSoles(
            plant, context, q, waist, joints, soles))
        tau_g = plant.CalcGravityGeneralizedForces(context)
        J = plant.CalcJacobianSpatialVelocity(context, JacobianWrtVariable.kV, soles[1],
                                              np.zeros(3), plant.world_frame(),
                                              plant.world_frame())
        wrench = np.linalg.lstsq(J[:, :6].T, -tau_g[:6], rcond=None)[0]
        generalized = tau_g + J.T @ wrench
        v_idx = [j.velocity_start() for j in joints]
        generalized[v_idx] += tau
        np.testing.assert_allclose(generalized, 0.0, atol=1e-9)
    finally:
        plant.mutable_gravity_field().set_gravity_vector([0.0, 0.0, -9.81])


@pytest.fixture(scope="module")
def support_tables():
    scenario = LoadExperiment("exp5")
    plant = MakeComanPlant()
    standing_q = StandingJointPositions(plant, scenario.robot.standing)
    grid, table = SagCompensationTable(standing_q, Spec(scenario))
    grid_s, support = SupportSagTables(standing_q, Spec(scenario))
    return grid, table, grid_s, support, scenario, standing_q


def test_support_tables_shape_cache_and_blend(support_tables):
    """The single-support tables are cached and blended with the double-support one by the weight share."""
    grid, table, grid_s, support, scenario, standing_q = support_tables
    np.testing.assert_array_equal(grid, grid_s)
    assert support.shape == (2, 2, grid.size, 12)
    assert SupportSagTables(standing_q, Spec(scenario))[1] is support  # cached
    sag = SagCompensator(grid, table, support)
    context = sag.CreateDefaultContext()
    centre = grid.size // 2

    def offset(q0, w):
        sag.GetInputPort("equilibrium").FixValue(context, q0)
        sag.GetInputPort("support_weight_l").FixValue(context, [w])
        return sag.GetOutputPort("joint_offset").Eval(context).copy()

    zero = np.zeros(2)
    np.testing.assert_allclose(offset(zero, 0.5), table[0, centre], atol=1e-12)
    np.testing.assert_allclose(offset(zero, 1.0), support[0, 0, centre], atol=1e-12)
    np.testing.assert_allclose(offset(zero, 0.0), support[1, 0, centre], atol=1e-12)
    np.testing.assert_allclose(offset(zero, 0.75),
                               0.5 * (table[0, centre] + support[0, 0, centre]), atol=1e-12)
    np.testing.assert_allclose(offset(zero, float("nan")), table[0, centre], atol=1e-12)
    # A slope about y: the stance table along q0_y, superposed as the double-support one.
    q0 = np.array([0.0, grid[centre + 2]])
    np.testing.assert_allclose(offset(q0, 1.0), support[0, 1, centre + 2], atol=1e-12)
    ad = sag.ToAutoDiffXd()
    ad_context = ad.CreateDefaultContext()
    ad.GetInputPort("equilibrium").FixValue(ad_context, [AutoDiffXd(0.0), AutoDiffXd(0.0)])
    ad.GetInputPort("support_weight_l").FixValue(ad_context, [AutoDiffXd(1.0)])
    values = [v.value() for v in ad.GetOutputPort("joint_offset").Eval(ad_context)]
    np.testing.assert_allclose(values, support[0, 0, centre], atol=1e-12)
    with pytest.raises(ValueError, match="support_offsets"):
        SagCompensator(grid, table, np.zeros((2, grid.size, 12)))
