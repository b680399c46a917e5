"""Tests of coman_drake.stabilizer.com_inverse_kinematics (COM-based IK block of Fig. 7)."""

import numpy as np
import pytest
from pydrake.autodiffutils import AutoDiffXd, ExtractGradient, ExtractValue, InitializeAutoDiff
from pydrake.common.eigen_geometry import Quaternion
from pydrake.common.yaml import yaml_dump_typed, yaml_load_typed
from pydrake.math import RigidTransform, RollPitchYaw, RotationMatrix
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import Adder, ConstantVectorSource, Sine, VectorLogSink

from coman_drake.robot.model import (
    LegJoints,
    MakeComanPlant,
    SetStandingState,
    StandingJointPositions,
)
from coman_drake.stabilizer.com_inverse_kinematics import (
    IK_STATUS_CONVERGED,
    IK_STATUS_UNREACHABLE,
    ComInverseKinematics,
    ComInverseKinematics_,
    ComInverseKinematicsParams,
)

PERIOD_S = 0.001
INPUT_SIZES = (3, 4, 7, 7)  # com_position, torso_orientation, foot_pose_l, foot_pose_r


@pytest.fixture(scope="module")
def plant():
    return MakeComanPlant()


@pytest.fixture(scope="module")
def ik(plant):
    return ComInverseKinematics(plant, PERIOD_S)


@pytest.fixture(scope="module")
def standing(plant):
    """Standing targets (COM, torso, sole poses) computed by forward kinematics of the pose."""
    context = plant.CreateDefaultContext()
    SetStandingState(plant, context, StandingJointPositions(plant), RigidTransform())
    com = plant.CalcCenterOfMassPositionInWorld(context)
    return dict(com=com, torso=np.array([1.0, 0.0, 0.0, 0.0]),
                foot_l=_Pose(plant.GetFrameByName("l_sole").CalcPoseInWorld(context)),
                foot_r=_Pose(plant.GetFrameByName("r_sole").CalcPoseInWorld(context)))


def _Pose(X):
    return np.concatenate([X.rotation().ToQuaternion().wxyz(), X.translation()])


def _Transform(pose):
    quaternion = np.asarray(pose[:4], dtype=float)
    return RigidTransform(Quaternion(quaternion / np.linalg.norm(quaternion)), pose[4:])


def _Inputs(targets):
    return np.concatenate([targets["com"], targets["torso"], targets["foot_l"],
                           targets["foot_r"]])


def _Fix(system, context, u):
    start = 0
    for index, size in enumerate(INPUT_SIZES):
        system.get_input_port(index).FixValue(context, u[start:start + size])
        start += size


def _Tick(system, context):
    """One control tick: returns (joint reference, residual, status) and stores the update."""
    q = system.GetOutputPort("joint_position_reference").Eval(context).copy()
    residual = system.GetOutputPort("ik_residual").Eval(context)[0]
    status = system.GetOutputPort("ik_status").Eval(context)[0]
    context.SetDiscreteState(system.EvalUniquePeriodicDiscreteUpdate(context).value())
    return q, residual, status


def _TaskErrors(plant, legs, targets):
    """Independent forward kinematics of ``legs`` with the waist oriented as commanded.

    The waist position is chosen so that l_sole lands on its target position; returns the COM
    position error (m), the left and right sole rotation errors (rad), the right sole position
    error (m) and the waist orientation error (rad).
    """
    context = plant.CreateDefaultContext()
    for joint, angle in zip(LegJoints(plant), legs):
        joint.set_angle(context, angle)
    waist = plant.GetBodyByName("waist")
    R_BWaist = _Transform(np.concatenate([targets["torso"], np.zeros(3)])).rotation()
    plant.SetFreeBodyPose(context, waist, RigidTransform(R_BWaist, np.zeros(3)))
    X_l = plant.GetFrameByName("l_sole").CalcPoseInWorld(context)
    X_l_target, X_r_target = _Transform(targets["foot_l"]), _Transform(targets["foot_r"])
    plant.SetFreeBodyPose(context, waist, RigidTransform(
        R_BWaist, X_l_target.translation() - X_l.translation()))
    X_l = plant.GetFrameByName("l_sole").CalcPoseInWorld(context)
    X_r = plant.GetFrameByName("r_sole").CalcPoseInWorld(context)

    def angle(R_a, R_b):
        return R_a.InvertAndCompose(R_b).ToAngleAxis().angle()

    return dict(
        com_m=np.linalg.norm(plant.CalcCenterOfMassPositionInWorld(context) - targets["com"]),
        sole_l_rad=angle(X_l.rotation(), X_l_target.rotation()),
        sole_r_rad=angle(X_r.rotation(), X_r_target.rotation()),
        sole_r_m=np.linalg.norm(X_r.translation() - X_r_target.translation()),
        waist_rad=angle(waist.EvalPoseInWorld(context).rotation(), R_BWaist))


def _Shifted(standing, dx=0.02, dy=0.01, pitch_deg=3.0):
    targets = dict(standing)
    targets["com"] = standing["com"] + [dx, dy, 0.0]
    targets["torso"] = RollPitchYaw(0.0, np.radians(pitch_deg), 0.0).ToQuaternion().wxyz()
    return targets


def _Limits(plant):
    indices = [j.position_start() for j in LegJoints(plant)]
    return plant.GetPositionLowerLimits()[indices], plant.GetPositionUpperLimits()[indices]


# ---- parameters and construction -----------------------------------------------------------

def test_params_defaults():
    """The parameter defaults are those of the brief (3 steps, 1e-6 m, 1e-5 rad, no margin)."""
    p = ComInverseKinematicsParams()
    assert (p.max_newton_steps, p.tolerance_m, p.tolerance_rad) == (3, 1e-6, 1e-5)
    assert p.joint_limit_margin_rad == 0.0 and 0.0 < p.damping <= 1e-6


@pytest.mark.parametrize("field, value", [
    ("max_newton_steps", 0), ("max_newton_steps", 2.5), ("max_newton_steps", True),
    ("min_newton_steps", 4), ("tolerance_m", 0.0), ("tolerance_rad", float("nan")),
    ("damping", -1e-6), ("error_damping_gain", -1.0), ("error_damping_threshold", 2.0),
    ("joint_limit_margin_rad", -0.01), ("joint_limit_margin_rad", 0.5),
    ("max_joint_step_rad", 0.0), ("max_waist_step_m", float("inf")), ("foot_weight", "x"),
])
def test_params_validation_names_the_field(field, value):
    """An out-of-range parameter is a ValueError naming the field."""
    with pytest.raises(ValueError, match=field):
        ComInverseKinematicsParams(**{field: value})


def test_params_load_from_yaml_and_are_checked_at_construction(plant):
    """The parameters load with yaml_load_typed; a bad loaded value fails when the block is made."""
    params = yaml_load_typed(schema=ComInverseKinematicsParams,
                             data="{damping: 1.0e-7, max_newton_steps: 2}")
    assert params.damping == 1e-7 and params.max_newton_steps == 2
    assert "foot_weight: 10.0" in yaml_dump_typed(params)
    bad = yaml_load_typed(schema=ComInverseKinematicsParams, data="{damping: -1.0}")
    with pytest.raises(ValueError, match="damping"):
        ComInverseKinematics(plant, PERIOD_S, bad)


def test_rejects_bad_plant_and_period():
    """Construction refuses an unfinalised or non-robot-only plant and a bad period."""
    with pytest.raises(ValueError, match="finalised"):
        ComInverseKinematics(MultibodyPlant(0.0), PERIOD_S)
    with pytest.raises(ValueError, match="period_s"):
        ComInverseKinematics(MakeComanPlant(), 0.0)
    with pytest.raises(ValueError, match="params"):
        ComInverseKinematics(MakeComanPlant(), PERIOD_S, params={"damping": 1e-6})


def test_is_difference_equation_system(plant):
    """The block is a difference equation with the control period."""
    for period in (0.001, 0.002):
        assert ComInverseKinematics(plant, period).IsDifferenceEquationSystem() == (True, period)


def test_ports(ik):
    """Port names and sizes follow DESIGN.md §3."""
    inputs = {ik.get_input_port(i).get_name(): ik.get_input_port(i).size()
              for i in range(ik.num_input_ports())}
    outputs = {ik.get_output_port(i).get_name(): ik.get_output_port(i).size()
               for i in range(ik.num_output_ports())}
    assert inputs == {"com_position": 3, "torso_orientation": 4, "foot_pose_l": 7,
                      "foot_pose_r": 7}
    assert outputs == {"joint_position_reference": 12, "ik_residual": 1, "ik_status": 1}


def test_default_state_is_the_standing_pose(plant, ik, standing):
    """The default warm start is the standing pose with the soles at y = ±0.0726 m, z = 0."""
    x0 = ik.DefaultWarmStart()
    np.testing.assert_allclose(x0[3:], StandingJointPositions(plant), atol=1e-12)
    np.testing.assert_allclose(standing["foot_l"], [1, 0, 0, 0, 0, 0.0726, 0], atol=1e-9)
    np.testing.assert_allclose(standing["foot_r"], [1, 0, 0, 0, 0, -0.0726, 0], atol=1e-9)
    context = ik.CreateDefaultContext()
    # State: the warm start, then the held-tick count (0 at start).
    np.testing.assert_array_equal(context.get_discrete_state(0).CopyToVector(), np.append(x0, 0))
    assert ik.HeldTicks(context) == 0 and ik.state_names()[-1] == "held_ticks"
    ik.SetWarmStart(context, StandingJointPositions(plant))
    np.testing.assert_allclose(context.get_discrete_state(0).CopyToVector(), np.append(x0, 0),
                               atol=1e-12)
    with pytest.raises(ValueError, match="leg_positions_rad"):
        ik.SetWarmStart(context, np.zeros(11))


def test_wrong_input_size_fails_at_connection(plant):
    """Connecting a 4-vector to com_position fails when the diagram is built."""
    builder = DiagramBuilder()
    source = builder.AddSystem(ConstantVectorSource(np.zeros(4)))
    block = builder.AddSystem(ComInverseKinematics(plant, PERIOD_S))
    with pytest.raises(RuntimeError, match="size"):
        builder.Connect(source.get_output_port(), block.GetInputPort("com_position"))


# ---- solving ----------------------------------------------------------------------------------

def test_standing_targets_give_standing_joints_on_the_first_tick(plant, ik, standing):
    """From the standing pose with the standing targets the first tick outputs the stance."""
    context = ik.CreateDefaultContext()
    _Fix(ik, context, _Inputs(standing))
    q, residual, status = _Tick(ik, context)
    np.testing.assert_allclose(q, StandingJointPositions(plant), atol=1e-9)
    assert residual < 1e-9 and status == IK_STATUS_CONVERGED


def test_converges_to_a_shifted_target(plant, ik, standing):
    """COM +2 cm forward, +1 cm sideways, torso pitched 3°: solved within three ticks."""
    targets = _Shifted(standing)
    context = ik.CreateDefaultContext()
    _Fix(ik, context, _Inputs(targets))
    history = [_Tick(ik, context) for _ in range(3)]
    q, residual, status = history[-1]
    errors = _TaskErrors(plant, q, targets)
    assert errors["com_m"] < 1e-5 and errors["sole_r_m"] < 1e-5
    assert max(errors["sole_l_rad"], errors["sole_r_rad"], errors["waist_rad"]) < 1e-4
    assert residual < 1e-6 and status == IK_STATUS_CONVERGED
    assert history[0][1] < 1e-3  # already close after the first tick (3 Newton steps)


@pytest.mark.parametrize("com_direction, tilt_axis", [
    ([1.0, 0.0, 0.0], [0.0, 1.0]),  # sagittal: COM 3 cm forward/back, torso pitch 5°
    ([0.0, 2.0 / 3.0, 0.0], [1.0, 0.0]),  # lateral: COM 2 cm sideways, torso roll 5°
    ([1.0, 1.0, 0.0], [0.0, 0.0]),  # COM 3 cm along both axes at once
])
def test_tracks_a_target_moving_at_the_papers_speeds(plant, ik, standing, com_direction,
                                                     tilt_axis):
    """COM sinusoid (3 cm, 1 Hz) and torso tilt (5°, 0.5 Hz): error < 1e-4 every tick."""
    context = ik.CreateDefaultContext()
    worst = dict(com_m=0.0, sole_r_m=0.0, sole_l_rad=0.0, sole_r_rad=0.0, waist_rad=0.0)
    for k in range(1000):
        t = k * PERIOD_S
        targets = dict(standing)
        targets["com"] = standing["com"] + 0.03 * np.sin(2 * np.pi * t) * np.array(com_direction)
        tilt = np.radians(5.0) * np.sin(np.pi * t) * np.array(tilt_axis)
        targets["torso"] = RollPitchYaw(tilt[0], tilt[1], 0.0).ToQuaternion().wxyz()
        _Fix(ik, context, _Inputs(targets))
        q, residual, status = _Tick(ik, context)
        if k >= 3:
            assert residual < 1e-4 and status != IK_STATUS_UNREACHABLE, k
            if k % 10 == 0:
                errors = _TaskErrors(plant, q, targets)
                worst = {key: max(worst[key], errors[key]) for key in worst}
    assert max(worst.values()) < 1e-4, worst


def test_no_delay_in_a_simulated_diagram(plant, standing):
    """In a simulated diagram, the joint reference logged at each tick solves that tick's COM."""
    builder = DiagramBuilder()
    block = builder.AddSystem(ComInverseKinematics(plant, PERIOD_S))
    sine = builder.AddSystem(Sine([0.02, 0.0, 0.0], [2 * np.pi] * 3, [0.0] * 3))
    adder = builder.AddSystem(Adder(2, 3))
    builder.Connect(builder.AddSystem(ConstantVectorSource(standing["com"])).get_output_port(),
                    adder.get_input_port(0))
    builder.Connect(sine.get_output_port(0), adder.get_input_port(1))
    builder.Connect(adder.get_output_port(), block.GetInputPort("com_position"))
    for name, key in (("torso_orientation", "torso"), ("foot_pose_l", "foot_l"),
                      ("foot_pose_r", "foot_r")):
        builder.Connect(builder.AddSystem(ConstantVectorSource(standing[key])).get_output_port(),
                        block.GetInputPort(name))
    logger = builder.AddSystem(VectorLogSink(12, PERIOD_S))
    builder.Connect(block.GetOutputPort("joint_position_reference"), logger.get_input_port())
    diagram = builder.Build()
    simulator = Simulator(diagram)
    simulator.AdvanceTo(0.3)
    log = logger.FindLog(simulator.get_context())
    for t, q in zip(log.sample_times()[5:], log.data().T[5:]):
        targets = dict(standing)
        targets["com"] = standing["com"] + [0.02 * np.sin(2 * np.pi * t), 0.0, 0.0]
        assert _TaskErrors(plant, q, targets)["com_m"] < 1e-5, t


def test_respects_joint_limits(plant, standing):
    """A COM too low for the knees' range: output within the limits, knees on it, status 2."""
    lower, upper = _Limits(plant)
    for margin in (0.0, 0.05):
        block = ComInverseKinematics(
            plant, PERIOD_S, ComInverseKinematicsParams(joint_limit_margin_rad=margin))
        targets = dict(standing)
        targets["com"] = np.array([0.0, 0.0, 0.20])
        context = block.CreateDefaultContext()
        _Fix(block, context, _Inputs(targets))
        for _ in range(60):
            q, residual, status = _Tick(block, context)
            assert np.all(q >= lower + margin - 1e-12) and np.all(q <= upper - margin + 1e-12)
        knees = [3, 9]
        np.testing.assert_allclose(q[knees], upper[knees] - margin, atol=1e-12)
        assert status == IK_STATUS_UNREACHABLE and np.isfinite(residual) and residual > 1e-3


def test_unreachable_target_is_a_finite_best_effort(plant, ik, standing):
    """A COM 1 m away: finite joints within the limits, status ≠ 0, soles kept near target."""
    lower, upper = _Limits(plant)
    targets = dict(standing)
    targets["com"] = standing["com"] + [1.0, 0.0, 0.0]
    context = ik.CreateDefaultContext()
    _Fix(ik, context, _Inputs(targets))
    residuals = []
    for _ in range(100):
        q, residual, status = _Tick(ik, context)
        assert np.all(np.isfinite(q)) and np.all(q >= lower) and np.all(q <= upper)
        assert np.isfinite(residual) and status != IK_STATUS_CONVERGED
        residuals.append(residual)
    assert status == IK_STATUS_UNREACHABLE
    assert residuals[-1] <= residuals[0]  # settles, does not wander off
    errors = _TaskErrors(plant, q, targets)
    assert errors["sole_r_m"] < 0.1 * errors["com_m"]  # the COM gives, the soles stay


def test_knees_stay_bent_for_a_target_beyond_reach(plant, standing):
    """A COM too high to reach: the knees stop at knee_min_rad and recover when it returns."""
    block = ComInverseKinematics(plant, PERIOD_S)
    knee_min = block.params().knee_min_rad
    context = block.CreateDefaultContext()
    high = dict(standing)
    high["com"] = standing["com"] + [0.0, 0.0, 0.1]
    _Fix(block, context, _Inputs(high))
    for _ in range(50):
        q, residual, status = _Tick(block, context)
        assert q[3] >= knee_min and q[9] >= knee_min
    np.testing.assert_allclose(q[[3, 9]], knee_min, atol=1e-12)
    assert status == IK_STATUS_UNREACHABLE
    _Fix(block, context, _Inputs(standing))
    for _ in range(20):
        q, residual, status = _Tick(block, context)
    np.testing.assert_allclose(q, StandingJointPositions(plant), atol=1e-6)
    assert status == IK_STATUS_CONVERGED


@pytest.mark.parametrize("port, bad", [
    (0, [np.nan, 0.0, 0.3]), (1, [0.0, 0.0, 0.0, 0.0]), (2, [1, 0, 0, 0, 0, np.inf, 0]),
])
def test_invalid_inputs_hold_the_previous_solution(plant, ik, standing, port, bad):
    """A NaN/inf input or a zero quaternion: finite output, the previous solution, status 2."""
    context = ik.CreateDefaultContext()
    _Fix(ik, context, _Inputs(_Shifted(standing)))
    for _ in range(3):
        q_good, _, _ = _Tick(ik, context)
    assert ik.HeldTicks(context) == 0
    ik.get_input_port(port).FixValue(context, bad)
    q, residual, status = _Tick(ik, context)
    np.testing.assert_array_equal(q, q_good)
    assert status == IK_STATUS_UNREACHABLE and residual == np.inf
    _Tick(ik, context)
    assert ik.HeldTicks(context) == 2  # every held tick is counted (ik_held_ticks)
    _Fix(ik, context, _Inputs(_Shifted(standing)))
    _Tick(ik, context)
    assert ik.HeldTicks(context) == 2
    _Fix(ik, context, _Inputs(_Shifted(standing)))  # recovers at once
    assert _Tick(ik, context)[2] == IK_STATUS_CONVERGED


def test_min_newton_steps_zero_skips_work_at_a_still_target(plant, standing):
    """With min_newton_steps = 0 a converged warm start is output unchanged."""
    block = ComInverseKinematics(plant, PERIOD_S, ComInverseKinematicsParams(min_newton_steps=0))
    context = block.CreateDefaultContext()
    _Fix(block, context, _Inputs(standing))
    x0 = context.get_discrete_state(0).CopyToVector()
    _Tick(block, context)
    np.testing.assert_array_equal(context.get_discrete_state(0).CopyToVector(), x0)


# ---- AutoDiffXd -----------------------------------------------------------------------------

def _OperatingPoints(ik, standing):
    """(warm start, inputs): converged, unconverged, far (step limit), at the knee limit."""
    rng = np.random.default_rng(7)
    targets = _Shifted(standing, 0.01, 0.005, 2.0)
    targets["torso"] = RollPitchYaw(0.02, 0.03, 0.01).ToQuaternion().wxyz()
    targets["foot_r"] = _Pose(RigidTransform(RollPitchYaw(0.0, 0.02, 0.01),
                                             [0.01, -0.08, 0.005]))
    u = _Inputs(targets)
    context = ik.CreateDefaultContext()
    _Fix(ik, context, u)
    for _ in range(5):
        _Tick(ik, context)
    x_converged = context.get_discrete_state(0).CopyToVector()
    u_far = u.copy()
    u_far[:3] += [0.05, 0.03, -0.04]
    u_low = u.copy()
    u_low[:3] = [0.01, 0.0, 0.2]
    context = ik.CreateDefaultContext()
    _Fix(ik, context, u_low)
    for _ in range(50):
        _Tick(ik, context)
    noise = np.append(1e-3 * rng.standard_normal(15), 0.0)  # the held-tick count untouched
    return [(x_converged, u), (x_converged + noise, u),
            (np.append(ik.DefaultWarmStart(), 0.0), u_far),
            (context.get_discrete_state(0).CopyToVector(), u_low)]


def test_autodiff_matches_float_and_central_differences(ik, standing):
    """AutoDiffXd gives the float values and the update's Jacobian matches finite differences."""
    ik_ad = ik.ToAutoDiffXd()
    assert isinstance(ik_ad, ComInverseKinematics_[AutoDiffXd])
    context = ik.CreateDefaultContext()
    context_ad = ik_ad.CreateDefaultContext()

    def update(x, u):
        context.SetDiscreteState(x)
        _Fix(ik, context, u)
        return ik.EvalUniquePeriodicDiscreteUpdate(context).value().copy()

    for x, u in _OperatingPoints(ik, standing):
        z = np.concatenate([x, u])
        z_ad = InitializeAutoDiff(z).reshape(-1)
        context_ad.SetDiscreteState(z_ad[:16])  # warm start (15) and held-tick count
        _Fix(ik_ad, context_ad, z_ad[16:])
        x_next = ik_ad.EvalUniquePeriodicDiscreteUpdate(context_ad).value()
        x_next_value = ExtractValue(x_next).reshape(-1)
        np.testing.assert_allclose(x_next_value, update(x, u), atol=1e-12)
        reference = ExtractValue(ik_ad.GetOutputPort("joint_position_reference").Eval(context_ad))
        np.testing.assert_array_equal(reference.reshape(-1), x_next_value[3:15])
        gradient = ExtractGradient(x_next)
        h = 1e-6
        numeric = np.empty_like(gradient)
        for j in range(z.size):
            dz = np.zeros(z.size)
            dz[j] = h
            numeric[:, j] = (update(*np.split(z + dz, [16])) -
                             update(*np.split(z - dz, [16]))) / (2 * h)
        np.testing.assert_allclose(gradient, numeric, atol=1e-5 * max(1.0, np.abs(numeric).max()))


def test_diagram_with_the_block_converts_to_autodiff(plant, standing):
    """A diagram holding the block converts with ToAutoDiffXd and evaluates its update."""
    builder = DiagramBuilder()
    block = builder.AddNamedSystem("ik", ComInverseKinematics(plant, PERIOD_S))
    for name, key in (("com_position", "com"), ("torso_orientation", "torso"),
                      ("foot_pose_l", "foot_l"), ("foot_pose_r", "foot_r")):
        builder.Connect(builder.AddSystem(ConstantVectorSource(standing[key])).get_output_port(),
                        block.GetInputPort(name))
    builder.ExportOutput(block.GetOutputPort("joint_position_reference"), "q")
    diagram_ad = builder.Build().ToAutoDiffXd()
    context = diagram_ad.CreateDefaultContext()
    q = ExtractValue(diagram_ad.GetOutputPort("q").Eval(context)).reshape(-1)
    np.testing.assert_allclose(q, StandingJointPositions(plant), atol=1e-9)


def test_rotation_error_is_the_rotation_vector(plant, ik, standing):
    """A sole target rotated 0.2 rad about an axis is reached (large rotations, both feet)."""
    targets = dict(standing)
    R = RotationMatrix(RollPitchYaw(0.1, -0.15, 0.05))
    targets["foot_l"] = _Pose(RigidTransform(R, standing["foot_l"][4:] + [0.02, 0.0, 0.01]))
    context = ik.CreateDefaultContext()
    _Fix(ik, context, _Inputs(targets))
    for _ in range(5):
        q, residual, status = _Tick(ik, context)
    errors = _TaskErrors(plant, q, targets)
    assert status == IK_STATUS_CONVERGED and max(errors.values()) < 1e-5
