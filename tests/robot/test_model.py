"""Tests of the COMAN model package: URDF contents, names, masses, frames and the standing pose."""

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from pydrake.geometry import Box
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph
from pydrake.multibody.tree import JointActuatorIndex, JointIndex
from pydrake.systems.framework import DiagramBuilder

from coman_drake.robot.model import (
    LEG_JOINT_NAMES,
    PLATFORM_JOINT_NAMES,
    AddComan,
    MakeComanPlant,
    ModelFile,
    SetStandingState,
    StandingJointPositions,
    StandingPose,
    StaticStandingState,
)

REPO = Path(__file__).resolve().parents[2]
MODEL_FILES = ("coman_lower_body.urdf", "tilting_platform.urdf", "impact_pendulum.urdf")
#: coman_facts.md §6: the single inertia the paper's Fig. 3 figures imply about the Σ_B origin.
PAPER_INERTIA_KGM2 = 2.7
LEFT_RIGHT_LINKS = ("HipMot", "ThighUpLeg", "ThighLowLeg", "LowLeg", "Footmot", "Foot")


def parse_alone(name):
    """Parses one model file strictly into its own plant (+ SceneGraph); returns it finalised."""
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlantSceneGraph(builder, 0.0)
    parser = Parser(plant)
    parser.SetStrictParsing()
    (instance,) = parser.AddModels(ModelFile(name))
    if name == "impact_pendulum.urdf":
        # The pendulum's root link is its pivot; it is meant to be welded in the scene.
        plant.WeldFrames(plant.world_frame(), plant.GetFrameByName("pendulum_pivot"))
    plant.Finalize()
    return plant, scene_graph, instance


@pytest.fixture(scope="module")
def plant():
    return MakeComanPlant()


@pytest.fixture(scope="module")
def standing(plant):
    """The robot-only plant's context in the default standing pose, Σ_B at the world origin."""
    context = plant.CreateDefaultContext()
    q = StandingJointPositions(plant)
    SetStandingState(plant, context, q, RigidTransform())
    return context, q


def sole_midpoint(plant, context):
    p_l = plant.GetFrameByName("l_sole").CalcPoseInWorld(context).translation()
    p_r = plant.GetFrameByName("r_sole").CalcPoseInWorld(context).translation()
    return 0.5 * (p_l + p_r)


def robot_bodies(plant):
    return plant.GetBodyIndices(plant.GetModelInstanceByName("coman"))


# ---------------------------------------------------------------------------------------------
# The robot-only plant.

def test_make_coman_plant_is_finalised_with_the_given_step():
    """MakeComanPlant returns a finalised plant with the requested time step (>= 0 only)."""
    continuous = MakeComanPlant()
    assert continuous.is_finalized() and continuous.time_step() == 0.0
    assert MakeComanPlant(0.001).time_step() == 0.001
    with pytest.raises(ValueError, match="time_step_s"):
        MakeComanPlant(-0.001)


# ---------------------------------------------------------------------------------------------
# Joints and actuators.

def test_leg_joint_names_follow_coman_facts_order():
    """LEG_JOINT_NAMES is the left leg then the right, hip pitch/roll/yaw, knee, ankle roll/pitch."""
    suffixes = ["HipSag", "HipLat", "HipYaw", "KneeSag", "AnkLat", "AnkSag"]
    assert list(LEG_JOINT_NAMES) == [f"L{s}" for s in suffixes] + [f"R{s}" for s in suffixes]


def test_plant_has_twelve_revolute_leg_joints_and_a_floating_waist(plant):
    """12 revolute leg joints; otherwise only the waist's free joint and the two F/T welds."""
    types = {}
    for i in range(plant.num_joints()):
        joint = plant.get_joint(JointIndex(i))
        types[joint.name()] = joint.type_name()
    for name in LEG_JOINT_NAMES:
        assert types[name] == "revolute", name
    assert sum(t == "revolute" for t in types.values()) == 12
    others = {n: t for n, t in types.items() if n not in LEG_JOINT_NAMES}
    assert sorted(others.values()) == ["quaternion_floating", "weld", "weld"]
    assert plant.GetBodyByName("waist").is_floating_base_body()
    assert plant.num_positions() == 7 + 12 and plant.num_velocities() == 6 + 12


def test_actuators_are_the_leg_joints_in_order(plant):
    """The 12 actuators are named ``<joint>_motor`` and come in LEG_JOINT_NAMES order."""
    assert plant.num_actuators() == 12
    for k, name in enumerate(LEG_JOINT_NAMES):
        actuator = plant.get_joint_actuator(JointActuatorIndex(k))
        assert actuator.name() == f"{name}_motor"
        assert actuator.joint().name() == name
        assert actuator.effort_limit() > 0


def test_leg_joint_velocity_order_matches_actuator_order(plant):
    """The leg joints' velocities appear in actuator order (B maps u to v one to one)."""
    B = plant.MakeActuationMatrix()
    starts = [plant.GetJointByName(n).velocity_start() for n in LEG_JOINT_NAMES]
    expected = np.zeros((plant.num_velocities(), 12))
    expected[starts, np.arange(12)] = 1.0
    np.testing.assert_array_equal(B, expected)


@pytest.mark.parametrize("name", MODEL_FILES)
def test_model_files_parse_strictly_without_prismatic_joints(name):
    """Each model file parses with strict parsing and contains no prismatic joint."""
    plant, _, instance = parse_alone(name)
    joints = [plant.get_joint(i) for i in plant.GetJointIndices(instance)]
    assert joints, name
    assert all(j.type_name() != "prismatic" for j in joints), [j.type_name() for j in joints]
    assert "prismatic" not in Path(ModelFile(name)).read_text()


def test_platform_joints_roll_then_pitch():
    """Exactly two revolute joints: platform_roll (x), then platform_pitch (y) on the roll link."""
    plant, _, instance = parse_alone("tilting_platform.urdf")
    revolute = [plant.get_joint(i) for i in plant.GetJointIndices(instance)
                if plant.get_joint(i).type_name() == "revolute"]
    assert [j.name() for j in revolute] == list(PLATFORM_JOINT_NAMES)
    roll, pitch = revolute
    np.testing.assert_allclose(roll.revolute_axis(), [1.0, 0.0, 0.0])
    np.testing.assert_allclose(pitch.revolute_axis(), [0.0, 1.0, 0.0])
    assert pitch.parent_body().index() == roll.child_body().index()
    assert roll.parent_body().name() == "platform_base"
    assert plant.IsAnchored(roll.parent_body())
    assert pitch.child_body().name() == "platform_plate"
    # Both axes pass through one pivot.
    X_WR = roll.frame_on_child().CalcPoseInWorld(plant.CreateDefaultContext())
    X_WP = pitch.frame_on_child().CalcPoseInWorld(plant.CreateDefaultContext())
    np.testing.assert_allclose(X_WR.translation(), X_WP.translation(), atol=1e-12)


def test_platform_plate_collision_box_top_at_pivot():
    """The plate's collision box is at least 0.8 x 0.8 m and its top surface contains the pivot."""
    plant, scene_graph, _ = parse_alone("tilting_platform.urdf")
    inspector = scene_graph.model_inspector()
    plate = plant.GetBodyByName("platform_plate")
    geometries = plant.GetCollisionGeometriesForBody(plate)
    assert len(geometries) == 1
    shape = inspector.GetShape(geometries[0])
    assert isinstance(shape, Box)
    assert shape.width() >= 0.8 and shape.depth() >= 0.8
    X_PG = inspector.GetPoseInFrame(geometries[0])  # the body frame is the geometry's frame
    np.testing.assert_allclose(X_PG.rotation().matrix(), np.eye(3), atol=1e-12)
    top_z = X_PG.translation()[2] + 0.5 * shape.height()
    pivot = plant.GetJointByName("platform_pitch").frame_on_child()
    p_PPivot = pivot.GetFixedPoseInBodyFrame().translation()
    assert top_z == pytest.approx(p_PPivot[2], abs=1e-9)
    # The pivot lies over the middle of the plate.
    np.testing.assert_allclose(X_PG.translation()[:2], p_PPivot[:2], atol=1e-9)


# ---------------------------------------------------------------------------------------------
# Inertia.

@pytest.mark.parametrize("name", MODEL_FILES)
def test_every_body_has_a_valid_non_placeholder_inertia(name):
    """Every body's inertia is physically valid and no moving body has a placeholder inertia."""
    plant, _, instance = parse_alone(name)
    for index in plant.GetBodyIndices(instance):
        body = plant.get_body(index)
        M = body.default_spatial_inertia()
        assert M.IsPhysicallyValid(), body.name()
        mass = M.get_mass()
        if plant.IsAnchored(body):
            continue  # a massless base welded to the world does not move
        assert mass > 0, body.name()
        I_Bcm = M.Shift(M.get_com()).CalcRotationalInertia()  # about the body's COM
        moments = np.linalg.eigvalsh(I_Bcm.CopyToFullMatrix3())
        assert np.all(moments > 0), (body.name(), moments)
        # Placeholders: unit mass with unit inertia, or the same tiny value on every axis.
        assert not (mass == 1.0 and np.allclose(moments, 1.0)), body.name()
        # A solid of this mass whose gyration radius is under 1 mm would be a dummy number.
        assert np.max(moments) > mass * 1e-3**2, body.name()


def test_total_mass_is_the_lower_body(plant):
    """The robot weighs 15-17 kg (coman_facts.md §2: legs + pelvis + waist modules, 15.95 kg)."""
    context = plant.CreateDefaultContext()
    mass = plant.CalcTotalMass(context)
    assert 15.0 <= mass <= 17.0
    assert mass == pytest.approx(15.948, abs=0.01)


@pytest.mark.parametrize("scale", [0.9, 1.1])
def test_mass_scale_scales_every_link_and_keeps_the_coms(plant, scale):
    """``AddComan(mass_scale=s)``: each link's mass and rotational inertia times s, its COM kept,
    so the whole robot's COM in the standing pose is unchanged (the model-uncertainty sweep's mass scale).
    """
    from pydrake.multibody.plant import MultibodyPlant

    scaled = MultibodyPlant(0.0)
    AddComan(scaled, "coman", scale)
    scaled.Finalize()
    context, scaled_context = plant.CreateDefaultContext(), scaled.CreateDefaultContext()
    for name in ("waist", "LThighLowLeg", "RFoot"):
        nominal = plant.GetBodyByName(name).default_spatial_inertia()
        other = scaled.GetBodyByName(name).default_spatial_inertia()
        assert other.get_mass() == pytest.approx(scale * nominal.get_mass(), rel=1e-12)
        np.testing.assert_allclose(other.get_com(), nominal.get_com(), atol=1e-12)
        np.testing.assert_allclose(other.CalcRotationalInertia().CopyToFullMatrix3(),
                                   scale * nominal.CalcRotationalInertia().CopyToFullMatrix3(),
                                   rtol=1e-9, atol=1e-15)
    assert scaled.CalcTotalMass(scaled_context) == pytest.approx(
        scale * plant.CalcTotalMass(context), rel=1e-12)
    q = plant.GetPositions(context)
    q[7] = 0.3  # any pose: the COM moves with the links, not with the scale
    plant.SetPositions(context, q)
    scaled.SetPositions(scaled_context, q)
    np.testing.assert_allclose(scaled.CalcCenterOfMassPositionInWorld(scaled_context),
                               plant.CalcCenterOfMassPositionInWorld(context), atol=1e-12)


def test_left_and_right_links_mirror(plant):
    """Left and right links have equal masses and mirror-image COMs (y negated)."""
    context = plant.CreateDefaultContext()
    for suffix in LEFT_RIGHT_LINKS + ("_foot_plate",):
        left = "l_foot_plate" if suffix == "_foot_plate" else f"L{suffix}"
        right = "r_foot_plate" if suffix == "_foot_plate" else f"R{suffix}"
        M_l = plant.GetBodyByName(left).CalcSpatialInertiaInBodyFrame(context)
        M_r = plant.GetBodyByName(right).CalcSpatialInertiaInBodyFrame(context)
        assert M_l.get_mass() == pytest.approx(M_r.get_mass(), rel=1e-12), suffix
        np.testing.assert_allclose(M_l.get_com() * [1, -1, 1], M_r.get_com(), atol=1e-12,
                                   err_msg=suffix)
        # Mirror about y: Ixy and Iyz change sign, the rest is equal.
        I_l = M_l.CalcRotationalInertia().CopyToFullMatrix3()
        I_r = M_r.CalcRotationalInertia().CopyToFullMatrix3()
        S = np.diag([1.0, -1.0, 1.0])
        np.testing.assert_allclose(S @ I_l @ S, I_r, atol=1e-12, err_msg=suffix)


def test_left_and_right_joints_mirror(plant):
    """Left and right joint origins mirror in y and the hip-roll limits mirror (coman_facts §1)."""
    for suffix in ("HipSag", "HipLat", "HipYaw", "KneeSag", "AnkLat", "AnkSag"):
        jl, jr = plant.GetJointByName(f"L{suffix}"), plant.GetJointByName(f"R{suffix}")
        p_l = jl.frame_on_parent().GetFixedPoseInBodyFrame().translation()
        p_r = jr.frame_on_parent().GetFixedPoseInBodyFrame().translation()
        np.testing.assert_allclose(p_l * [1, -1, 1], p_r, atol=1e-12, err_msg=suffix)
        np.testing.assert_allclose(jl.revolute_axis(), jr.revolute_axis())
    jl, jr = plant.GetJointByName("LHipLat"), plant.GetJointByName("RHipLat")
    np.testing.assert_allclose(jl.position_lower_limits(), -jr.position_upper_limits())
    np.testing.assert_allclose(jl.position_upper_limits(), -jr.position_lower_limits())


# ---------------------------------------------------------------------------------------------
# Standing pose: COM and inertia about Σ_B.

def test_standing_com_height_and_horizontal_position(plant, standing):
    """Standing COM: 0.30-0.38 m above the soles, within 5 mm horizontally of the Σ_B origin."""
    context, _ = standing
    p_B = sole_midpoint(plant, context)
    np.testing.assert_allclose(p_B, np.zeros(3), atol=1e-12)  # identity X_WSupport
    p_com = plant.CalcCenterOfMassPositionInWorld(context)
    height = p_com[2] - p_B[2]
    assert 0.30 <= height <= 0.38
    assert np.linalg.norm(p_com[:2] - p_B[:2]) <= 0.005


def test_standing_pose_keeps_soles_flat_and_level(plant, standing):
    """SetStandingState puts both sole frames level, at the Σ_B height, with zero velocity."""
    context, q = standing
    for name in ("l_sole", "r_sole"):
        X_WS = plant.GetFrameByName(name).CalcPoseInWorld(context)
        np.testing.assert_allclose(X_WS.rotation().matrix(), np.eye(3), atol=1e-9)
        assert X_WS.translation()[2] == pytest.approx(0.0, abs=1e-9)
    np.testing.assert_array_equal(plant.GetVelocities(context), np.zeros(plant.num_velocities()))
    assert q[3] == pytest.approx(StandingPose().knee_rad)
    assert q[9] == pytest.approx(StandingPose().knee_rad)


def test_standing_state_follows_a_tilted_support(plant):
    """With a tilted X_WSupport the soles take that pose and the Σ_B origin lands where asked."""
    context = plant.CreateDefaultContext()
    q = StandingJointPositions(plant)
    X_WB = RigidTransform(RollPitchYaw(0.05, -0.08, 0.0), [0.1, -0.2, 0.3])
    SetStandingState(plant, context, q, X_WB)
    np.testing.assert_allclose(sole_midpoint(plant, context), X_WB.translation(), atol=1e-9)
    R_WS = plant.GetFrameByName("l_sole").CalcPoseInWorld(context).rotation()
    np.testing.assert_allclose(R_WS.matrix(), X_WB.rotation().matrix(), atol=1e-9)


def test_inertia_about_sigma_b_matches_paper(plant, standing):
    """Inertia about the Σ_B origin, x and y, is within 10 % of the paper's 2.7 kg·m²."""
    context, _ = standing
    M_WB = plant.CalcSpatialInertia(context, plant.world_frame(), robot_bodies(plant))
    # CalcSpatialInertia is about the world origin, which is the Σ_B origin here.
    np.testing.assert_allclose(sole_midpoint(plant, context), np.zeros(3), atol=1e-12)
    I_BB = M_WB.CalcRotationalInertia().CopyToFullMatrix3()
    assert I_BB[0, 0] == pytest.approx(PAPER_INERTIA_KGM2, rel=0.10)
    assert I_BB[1, 1] == pytest.approx(PAPER_INERTIA_KGM2, rel=0.10)
    # Independent check with the parallel-axis theorem: I_pivot ≈ I_cm + m l², l the COM height.
    mass = M_WB.get_mass()
    h = plant.CalcCenterOfMassPositionInWorld(context)[2]
    assert I_BB[0, 0] > mass * h**2


# ---------------------------------------------------------------------------------------------
# Frames.

@pytest.mark.parametrize("name", ["l_sole", "r_sole", "l_ft", "r_ft", "imu"])
def test_named_frames_exist(plant, name):
    """The frames other code relies on (DESIGN.md §4) exist in the robot plant."""
    assert plant.HasFrameNamed(name)


def test_imu_frame_is_on_the_waist(plant):
    """The IMU frame rides on the floating-base body ``waist``."""
    assert plant.GetFrameByName("imu").body().name() == "waist"


@pytest.mark.parametrize("side", ["l", "r"])
def test_sensor_and_sole_frames_below_the_ankle(plant, side):
    """l/r_ft lie 0.065 m and l/r_sole 0.09 m below the ankle axis, with the foot's axes."""
    context = plant.CreateDefaultContext()
    ankle = plant.GetJointByName(f"{side.upper()}AnkSag").frame_on_child()
    for frame_name, depth in ((f"{side}_ft", 0.065), (f"{side}_sole", 0.09)):
        X_AF = plant.GetFrameByName(frame_name).CalcPose(context, ankle)
        np.testing.assert_allclose(X_AF.translation(), [0.0, 0.0, -depth], atol=1e-12,
                                   err_msg=frame_name)
        np.testing.assert_allclose(X_AF.rotation().matrix(), np.eye(3), atol=1e-12)
    # Also in the bent standing pose (the frames move with the foot).
    q = StandingJointPositions(plant)
    SetStandingState(plant, context, q, RigidTransform())
    X_AS = plant.GetFrameByName(f"{side}_sole").CalcPose(context, ankle)
    np.testing.assert_allclose(X_AS.translation(), [0.0, 0.0, -0.09], atol=1e-12)


def test_sole_frames_at_hip_spacing_at_zero(plant):
    """At q = 0 the sole frames are 0.1452 m apart in y, level with each other, x aligned."""
    context = plant.CreateDefaultContext()
    p_l = plant.GetFrameByName("l_sole").CalcPoseInWorld(context).translation()
    p_r = plant.GetFrameByName("r_sole").CalcPoseInWorld(context).translation()
    assert p_l[1] - p_r[1] == pytest.approx(0.1452, abs=1e-9)
    assert p_l[0] == pytest.approx(p_r[0], abs=1e-12)
    assert p_l[2] == pytest.approx(p_r[2], abs=1e-12)
    # Hip centre to sole with straight legs: 0.5168 m (coman_facts.md §1).
    assert -p_l[2] == pytest.approx(0.5168, abs=1e-9)


# ---------------------------------------------------------------------------------------------
# Generator and standing pose validation.

def test_committed_urdfs_match_the_generator():
    """``python urdf/generate_urdf.py --check`` exits 0: the committed URDFs are up to date."""
    result = subprocess.run([sys.executable, str(REPO / "urdf" / "generate_urdf.py"), "--check"],
                            capture_output=True, text=True, timeout=60)
    assert result.returncode == 0, result.stderr


@pytest.mark.parametrize("field, value", [("knee_rad", -0.01), ("knee_rad", 1.21),
                                          ("knee_rad", float("nan")),
                                          ("hip_roll_rad", 0.3), ("hip_roll_rad", -0.21)])
def test_standing_pose_rejects_out_of_range(field, value):
    """StandingPose out of its accepted range raises ValueError naming the field."""
    with pytest.raises(ValueError, match=field):
        StandingPose(**{field: value})


@pytest.mark.parametrize("knee_rad", [
    0.0,
    0.1, 0.4, 0.8, 1.2])
def test_standing_joint_positions_for_every_accepted_knee(plant, knee_rad):
    """Every knee angle in StandingPose's accepted range yields a pose with the COM over Σ_B."""
    q = StandingJointPositions(plant, StandingPose(knee_rad=knee_rad))
    context = plant.CreateDefaultContext()
    SetStandingState(plant, context, q, RigidTransform())
    p_com = plant.CalcCenterOfMassPositionInWorld(context)
    assert abs(p_com[0] - sole_midpoint(plant, context)[0]) < 1e-6
    assert q[3] == pytest.approx(knee_rad)
    # Soles parallel to the waist: hip + knee + ankle pitch = 0 on each leg.
    assert q[0] + q[3] + q[5] == pytest.approx(0.0, abs=1e-12)
    assert q[6] + q[9] + q[11] == pytest.approx(0.0, abs=1e-12)


def test_static_standing_state_leaves_the_callers_plant_unchanged():
    """StaticStandingState on a caller's plant leaves that plant's gravity as it was."""
    plant = MakeComanPlant()
    before = np.array(plant.gravity_field().gravity_vector())
    q_ref = StandingJointPositions(plant)
    StaticStandingState(q_ref, np.full(12, 1.0e3), gravity_B_mps2=(0.0, 1.0, -9.76), plant=plant)
    np.testing.assert_array_equal(plant.gravity_field().gravity_vector(), before)
