"""The walking additions of issue 6, block by block (README, "Walking in place").

- PlannedLeftSupportWeight / the pattern's ``support_weight_l``;
- single-support sag offsets (SagOffset ``support``, SupportSagTables, SagCompensator blend);
- StanceAnchor (Σ_B kept on the stance sole);
- the admittance law's ``filter_equilibrium_rate`` and ``single_support_authority``;
- the estimator's ``fresh_feet_only``.
Every expected value is recomputed here from the stated equations, not read from the blocks.
"""

import math

import numpy as np
import pytest
from admittance_helpers import L_COM, ComFromAngles, FixInputs, Tick
from pydrake.autodiffutils import AutoDiffXd
from pydrake.multibody.tree import JacobianWrtVariable

from coman_drake.diagram import SagTableSpecOf
from coman_drake.robot.model import (
    LEG_JOINT_NAMES,
    LegJoints,
    MakeComanPlant,
    StandingFootPoses,
    StandingJointPositions,
    StandingPose,
)
from coman_drake.robot.series_elastic_actuators import JointStiffness, SeaParams
from coman_drake.runs.experiments import LoadExperiment
from coman_drake.stabilizer.admittance_controller import AdmittanceController, AdmittanceParams
from coman_drake.stabilizer.filters import StanceAnchor
from coman_drake.stabilizer.gait import (
    PlannedLeftSupportWeight,
    WalkInPlaceParams,
    WalkInPlacePattern,
    WalkInPlaceSample,
)
from coman_drake.stabilizer.sag_compensation import SagCompensator, SagOffset, SupportSagTables
from coman_drake.stabilizer.terrain_estimator import TerrainEstimator, TerrainEstimatorParams

PERIOD_S = 0.001


# ---------------------------------------------------------------------------------------------
# The planned support weight.

def Pattern(**kwargs):
    values = dict(step_time_s=1.0, double_support_fraction=0.3, num_steps=4, start_time_s=1.0,
                  start_ramp_s=1.6, stop_ramp_s=1.6, first_swing="right")
    values.update(kwargs)
    return WalkInPlaceParams(**values)


def test_planned_weight_is_half_standing_one_or_zero_on_one_foot():
    p = Pattern()
    feet = np.tile([1.0, 0, 0, 0, 0, 0, 0], (2, 1))
    for t in np.arange(0.0, p.total_duration_s() + 1.0, 0.005):
        w = PlannedLeftSupportWeight(p, t)
        phase = WalkInPlaceSample(p, feet, t)["support_phase"]
        assert 0.0 <= w <= 1.0
        if phase == 1.0:  # left stance (right swings)
            assert w == 1.0
        elif phase == 2.0:
            assert w == 0.0
        if t < p.walk_start_s() or t >= p.walk_end_s():
            assert w == 0.5


def test_planned_weight_is_smooth_and_moves_across_double_support():
    p = Pattern()
    t = np.arange(p.walk_start_s() - 0.5, p.total_duration_s(), 1e-4)
    w = np.array([PlannedLeftSupportWeight(p, s) for s in t])
    assert np.max(np.abs(np.diff(w))) < 5e-3  # continuous (quintic smoothstep, no jump)
    # Half-way through the double support between step 0 (left stance) and step 1 (right):
    t_mid = 0.5 * (p.touch_down_s(0) + p.lift_off_s(1))
    assert PlannedLeftSupportWeight(p, t_mid) == pytest.approx(0.5)
    # Before the first lift-off it rises from 0.5 towards the first stance foot (left).
    assert PlannedLeftSupportWeight(p, p.walk_start_s() + 0.5 * 0.5 * p.double_support_s()) \
        == pytest.approx(0.75)


def test_pattern_block_outputs_the_planned_weight():
    p = Pattern(first_swing="left")
    feet = StandingFootPoses(StandingJointPositions(MakeComanPlant(), StandingPose()))
    block = WalkInPlacePattern(p, PERIOD_S, feet)
    context = block.CreateDefaultContext()
    for n in (0, 2700, 3200, 3500, 4200):
        context.SetDiscreteState([float(n)])
        assert block.GetOutputPort("support_weight_l").Eval(context)[0] == pytest.approx(
            PlannedLeftSupportWeight(p, n * PERIOD_S))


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
    from coman_drake.stabilizer.sag_compensation import PendulumGravity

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
    from coman_drake.stabilizer.sag_compensation import SagCompensationTable

    grid, table = SagCompensationTable(standing_q, SagTableSpecOf(scenario))
    grid_s, support = SupportSagTables(standing_q, SagTableSpecOf(scenario))
    return grid, table, grid_s, support, scenario, standing_q


def test_support_tables_shape_cache_and_blend(support_tables):
    grid, table, grid_s, support, scenario, standing_q = support_tables
    np.testing.assert_array_equal(grid, grid_s)
    assert support.shape == (2, 2, grid.size, 12)
    assert SupportSagTables(standing_q, SagTableSpecOf(scenario))[1] is support  # cached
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


# ---------------------------------------------------------------------------------------------
# StanceAnchor.

def _Anchor(release_s=0.1):
    block = StanceAnchor(PERIOD_S, release_s)
    return block, block.CreateDefaultContext()


def _Step(block, context, com, s_l, s_r, phase):
    for name, value in (("com_B", com), ("sensor_position_l", s_l), ("sensor_position_r", s_r),
                        ("support_phase", [phase])):
        block.GetInputPort(name).FixValue(context, np.asarray(value, dtype=float))
    out = {n: block.GetOutputPort(n).Eval(context).copy()
           for n in ("com_B", "sensor_position_l", "sensor_position_r")}
    context.SetDiscreteState(block.EvalUniquePeriodicDiscreteUpdate(context).get_vector()
                             .CopyToVector())
    return out


def test_anchor_passes_double_support_and_holds_the_stance_sole():
    block, context = _Anchor()
    com = np.array([0.01, 0.02, 0.33])
    s_l, s_r = np.array([0.0, 0.07, -0.06]), np.array([0.0, -0.07, -0.06])
    out = _Step(block, context, com, s_l, s_r, 0.0)
    np.testing.assert_allclose(out["com_B"], com)
    out = _Step(block, context, com, s_l, s_r, 0.0)
    np.testing.assert_allclose(out["sensor_position_l"], s_l)
    # Left stance: the sensors' Σ_B moves by d (the swing foot lifts): every input shifts by −d.
    d = np.array([0.004, -0.002, 0.01])
    for _ in range(5):
        out = _Step(block, context, com - d, s_l - d, s_r - d + [0, 0, 0.02], 1.0)
        np.testing.assert_allclose(out["sensor_position_l"], s_l, atol=1e-15)
        np.testing.assert_allclose(out["com_B"], com, atol=1e-15)
        np.testing.assert_allclose(out["sensor_position_r"], s_r + [0, 0, 0.02], atol=1e-15)
    # Touch-down: the offset decays as exp(−T/τ) per tick instead of stepping.
    decay = math.exp(-PERIOD_S / 0.1)
    for n in range(1, 4):
        out = _Step(block, context, com - d, s_l - d, s_r - d, 0.0)
        np.testing.assert_allclose(out["com_B"], com - d + d * decay ** n, atol=1e-15)


def test_anchor_right_stance_autodiff_and_parameters():
    block, context = _Anchor(0.05)
    s_l, s_r = np.array([0.0, 0.07, -0.06]), np.array([0.0, -0.07, -0.06])
    _Step(block, context, [0, 0, 0.33], s_l, s_r, 0.0)
    out = _Step(block, context, [0.0, 0.0, 0.33], s_l + 0.01, s_r + 0.003, 2.0)
    np.testing.assert_allclose(out["sensor_position_r"], s_r, atol=1e-15)
    np.testing.assert_allclose(out["com_B"], [-0.003, -0.003, 0.327], atol=1e-15)
    ad = block.ToAutoDiffXd()
    assert ad.CreateDefaultContext().get_discrete_state_vector().size() == 10
    for bad in (0.0, -1.0, float("nan")):
        with pytest.raises(ValueError, match="release_s"):
            StanceAnchor(PERIOD_S, bad)


# ---------------------------------------------------------------------------------------------
# The admittance law while walking.

def _Measured(**kwargs):
    params = AdmittanceParams(discretization="measured", rate_filter_hz=5.0,
                              desired_stiffness=[800.0, 110.0], desired_damping=[400.0, 80.0],
                              **kwargs)
    return AdmittanceController(params, PERIOD_S)


def test_equilibrium_rate_goes_through_the_rate_filter():
    """A step Δ of q0: the raw law kicks θ_d by (B_d − B)/K_s·Δ/T; filtered, by a·Δ/T."""
    delta = math.radians(1.0)
    results = {}
    for flag in (False, True):
        block = _Measured(filter_equilibrium_rate=flag)
        context = block.CreateDefaultContext()
        com = ComFromAngles([0.0, 0.0], L_COM)
        FixInputs(block, context, q0=(0.0, 0.0), com=com)
        Tick(block, context)
        FixInputs(block, context, q0=(0.0, delta), com=com)
        out, _ = Tick(block, context)
        results[flag] = out["pendulum_angle"][1]
        if flag:
            assert block.state_names()[-3:] == ("q0dot_filt_x", "q0dot_filt_y", "initialised")
    p = AdmittanceParams()
    Kd, Bd, Ks, B = 110.0, 80.0, p.physical_stiffness[1], p.physical_damping[1]
    a = 1.0 - math.exp(-2.0 * math.pi * 5.0 * PERIOD_S)
    static = Kd / Ks * delta  # q = 0, α = 0: τ_g = 0
    assert results[False] == pytest.approx(static + (Bd - B) / Ks * delta / PERIOD_S, rel=1e-9)
    assert results[True] == pytest.approx(static + (Bd - B) / Ks * a * delta / PERIOD_S,
                                          rel=1e-9)


@pytest.mark.parametrize("w, g", [(0.5, 1.0), (1.0, 0.4), (0.0, 0.4), (0.75, 0.7)])
def test_single_support_authority_scales_the_action(w, g):
    """θ_d = q0 + g (θ_law − q0), g = g_ss + (1 − g_ss)(1 − |2w − 1|), g_ss = 0.4."""
    full = _Measured()
    scheduled = _Measured(single_support_authority=0.4)
    assert not full.HasInputPort("support_weight_l")
    q0 = np.radians([1.0, -2.0])
    thetas = []
    for block in (full, scheduled):
        context = block.CreateDefaultContext()
        com = ComFromAngles(np.radians([3.0, 1.5]), 0.33)
        for _ in range(3):
            FixInputs(block, context, q0=q0, com=com + [0.001, 0.0, 0.0])
            if block.HasInputPort("support_weight_l"):
                block.GetInputPort("support_weight_l").FixValue(context, [w])
            out, _ = Tick(block, context)
            com = com + [0.001, -0.0005, 0.0]
        thetas.append(out["pendulum_angle"])
    np.testing.assert_allclose(thetas[1], q0 + g * (thetas[0] - q0), rtol=1e-12, atol=1e-15)


def test_single_support_authority_needs_a_measured_law():
    for kwargs in (dict(discretization="consistent"), dict(discretization="paper"),
                   dict(elastic=False, discretization="measured")):
        with pytest.raises(ValueError, match="single_support_authority"):
            AdmittanceController(AdmittanceParams(single_support_authority=0.5, **kwargs),
                                 PERIOD_S)
    with pytest.raises(ValueError, match="single_support_authority"):
        AdmittanceParams(single_support_authority=1.5)
    disabled = AdmittanceController(AdmittanceParams(
        enabled=False, discretization="measured", single_support_authority=0.5), PERIOD_S)
    assert not disabled.HasInputPort("support_weight_l")


# ---------------------------------------------------------------------------------------------
# The estimator's fresh feet.

def _Estimator(fresh):
    params = TerrainEstimatorParams(cutoff_hz=[1000.0, 1000.0], fresh_feet_only=fresh)
    block = TerrainEstimator(params, PERIOD_S)
    return block, block.CreateDefaultContext()


def _Foot(pitch_rad):
    """Quaternion [w, x, y, z] of a sole pitched by ``pitch_rad`` in the (level) waist frame."""
    return [math.cos(pitch_rad / 2), 0.0, math.sin(pitch_rad / 2), 0.0]


def _Estimate(block, context, pitch_l, pitch_r, f_l, f_r, cop_l=(0.0, 0.0), cop_r=(0.0, 0.0)):
    for name, value in (("imu_rpy", [0.0, 0.0, 0.0]), ("foot_orientation_l", _Foot(pitch_l)),
                        ("foot_orientation_r", _Foot(pitch_r)), ("cop_l", cop_l),
                        ("cop_r", cop_r), ("force_z_l", [f_l]), ("force_z_r", [f_r])):
        block.GetInputPort(name).FixValue(context, np.asarray(value, dtype=float))
    raw = block.GetOutputPort("terrain_inclination_raw").Eval(context)[1]
    context.SetDiscreteState(block.EvalUniquePeriodicDiscreteUpdate(context).get_vector()
                             .CopyToVector())
    return raw


@pytest.mark.parametrize("fresh", [False, True])
def test_a_landing_foot_counts_once_refreshed(fresh):
    block, context = _Estimator(fresh)
    old, new = 0.05, 0.10
    _Estimate(block, context, old, old, 80.0, 80.0)  # both feet valid on the old slope
    for _ in range(3):  # the right foot lifts: the left alone, on the new slope
        assert _Estimate(block, context, new, 0.0, 150.0, 0.0) == pytest.approx(new)
    # Heel strike of the right foot: loaded, COP at the heel (outside X), α_t still the old one.
    raw = _Estimate(block, context, new, 0.0, 130.0, 20.0, cop_r=(-0.06, 0.0))
    if fresh:
        assert raw == pytest.approx(new)  # eq. 19 keeps to the refreshed left foot
    else:
        assert raw == pytest.approx(0.5 * (new + old))  # the paper's average, stale α_t^r
    # Once the right foot is flat (valid), it counts again in both variants.
    assert _Estimate(block, context, new, new, 80.0, 80.0) == pytest.approx(new)


def test_scheduled_authority_without_walking_is_refused_before_simulation():
    from coman_drake.diagram import MakeStabilizationDiagram

    scenario = LoadExperiment("exp4")
    scenario.controller.admittance.single_support_authority = 0.5
    with pytest.raises(ValueError, match="single_support_authority.*walking.enabled"):
        MakeStabilizationDiagram(scenario)
