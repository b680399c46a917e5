"""Tests of the whole-body COMAN model file: the lower body's elements unchanged, the upper body's
masses, joints and frames, and the measured figures quoted in ``urdf/README.md``.
"""

import importlib.util
import xml.etree.ElementTree as ElementTree
from pathlib import Path

import numpy as np
import pytest
from pydrake.math import RigidTransform
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph
from pydrake.multibody.tree import JointActuatorIndex
from pydrake.systems.framework import DiagramBuilder

from coman_drake.robot.model import (
    LEG_JOINT_NAMES,
    ModelFile,
    ModelParser,
    SetStandingState,
    StandingJointPositions,
)

REPO = Path(__file__).resolve().parents[2]
WHOLE, LOWER = "coman_whole_body.urdf", "coman_lower_body.urdf"
#: The 4 arm joints per arm (P16 §2), left then right (urdf/README.md).
ARM_JOINTS = tuple(f"{s}{j}" for s in ("L", "R") for j in ("ShSag", "ShLat", "ShYaw", "Elbj"))
#: The welds of the whole body: the F/T sensors, the torso, and the forearms and hands.
WELDS = {"l_ft_weld", "r_ft_weld", "waist_torso",
         "LForearmPlate", "LWrj1", "LWrj2", "l_handj", "RForearmPlate", "RWrj1", "RWrj2", "r_handj"}
#: The upper body's parts and their source masses (URDF torso, arms, forearms, soft_hand xacro).
PARTS = {
    "torso": (("DWYTorso",), 6.3617175),
    "arm": (("Shp", "Shr", "Shy", "Elb"), 0.56782202 + 0.77683752 + 1.0462304 + 0.63306933),
    "forearm": (("Forearm", "WrMot2", "WrMot3"), 0.93351655 + 0.26070556 + 0.054007518),
    "hand": (("SoftHand",), 0.3),
}
#: coman_facts.md §2: the rounded part masses and the whole robot (forearms, soft hands, no Xtion).
FACTS_PART_KG = {"torso": 6.3617, "arm": 3.024, "forearm": 1.2482, "hand": 0.30}
FACTS_WHOLE_KG = 31.45
#: The right arm's joints (URDF arms.urdf.xacro): parent, child, origin, axis, limits [rad].
RIGHT_ARM = {
    "RShSag": ("DWYTorso", "RShp", (-0.014976504, -0.0825, 0.15770847), (0, 1, 0), (-3.4034, 1.6581)),
    "RShLat": ("RShp", "RShr", (0.0, -0.0733, 0.0), (1, 0, 0), (-2.094, 0.31415)),
    "RShYaw": ("RShr", "RShy", (0.0, 0.0, -0.04480847), (0, 0, 1), (-1.5708, 1.5708)),
    "RElbj": ("RShy", "RElb", (0.015, 0.0, -0.13519153), (0, 1, 0), (-2.3562, 0.0)),
}
#: urdf/README.md "Checks" (whole body): standing pose (knees 0.4 rad) and straight legs (q = 0):
#: COM height above the soles [m], inertia about the ankle-midpoint ground point, x / y [kg m²].
README_STANDING = (0.531, 11.09, 10.81)
README_STRAIGHT = (0.538, 11.35, 11.07)


def parse_alone(name):
    """Parses one model file strictly into its own plant (+ SceneGraph); returns it finalised."""
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlantSceneGraph(builder, 0.0)
    (instance,) = ModelParser(plant).AddModels(ModelFile(name))
    plant.Finalize()
    return plant, scene_graph, instance


@pytest.fixture(scope="module")
def whole():
    return parse_alone(WHOLE)


@pytest.fixture(scope="module")
def lower():
    return parse_alone(LOWER)


def body_names(plant, instance):
    return {plant.get_body(i).name() for i in plant.GetBodyIndices(instance)}


def part_mass(plant, links, side=None):
    names = links if side is None else [f"{side}{n}" for n in links]
    return sum(plant.GetBodyByName(n).default_mass() for n in names)


def about_sigma_b(plant, instance, q_legs, bodies=None):
    """(mass, COM height above the soles, I_xx, I_yy about Σ_B) with the soles flat at Σ_B = world."""
    context = plant.CreateDefaultContext()
    SetStandingState(plant, context, q_legs, RigidTransform())
    bodies = plant.GetBodyIndices(instance) if bodies is None else bodies
    M = plant.CalcSpatialInertia(context, plant.world_frame(), bodies)  # about the Σ_B origin
    I_BB = M.CalcRotationalInertia().CopyToFullMatrix3()
    return M.get_mass(), M.get_com()[2], I_BB[0, 0], I_BB[1, 1]


def load_generator():
    spec = importlib.util.spec_from_file_location("generate_urdf", REPO / "urdf" / "generate_urdf.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


# ---------------------------------------------------------------------------------------------
# The file and the generator.

def test_committed_file_equals_the_generator_output_and_is_checked():
    """The committed coman_whole_body.urdf is the generator's output, and ``--check`` covers it."""
    generator = load_generator()
    assert generator.FILES[WHOLE] is generator.coman_whole_body_urdf
    assert Path(ModelFile(WHOLE)).read_text() == generator.coman_whole_body_urdf()
    assert ElementTree.parse(ModelFile(WHOLE)).getroot().get("name") == "coman_whole_body"


def test_whole_body_text_starts_with_the_lower_body_elements_unchanged():
    """Byte for byte, the whole-body file is the lower-body file (robot name aside) with the upper
    body inserted before ``</robot>``.
    """
    lower_text = Path(ModelFile(LOWER)).read_text()
    whole_text = Path(ModelFile(WHOLE)).read_text()
    renamed = whole_text.replace('<robot name="coman_whole_body"', '<robot name="coman_lower_body"', 1)
    body = lower_text[:-len("</robot>\n")]
    assert renamed.startswith(body)
    upper = renamed[len(body):]
    assert upper.endswith("</robot>\n") and '<link name="DWYTorso">' in upper
    assert "<transmission" not in upper and "<collision" not in upper


# ---------------------------------------------------------------------------------------------
# Masses and inertias.

def test_total_mass_is_the_whole_robot(whole):
    """31.45 kg within 1 % (coman_facts.md §2: whole robot with forearms and soft hands)."""
    plant, _, _ = whole
    assert plant.CalcTotalMass(plant.CreateDefaultContext()) == pytest.approx(FACTS_WHOLE_KG, rel=0.01)


def test_every_body_has_a_valid_non_placeholder_inertia(whole):
    """Every body's spatial inertia is physically valid, with a positive mass and moments."""
    plant, _, instance = whole
    for index in plant.GetBodyIndices(instance):
        body = plant.get_body(index)
        M = body.default_spatial_inertia()
        assert M.IsPhysicallyValid(), body.name()
        assert M.get_mass() > 0, body.name()
        moments = np.linalg.eigvalsh(M.Shift(M.get_com()).CalcRotationalInertia().CopyToFullMatrix3())
        assert np.all(moments > 0), (body.name(), moments)
        assert not (M.get_mass() == 1.0 and np.allclose(moments, 1.0)), body.name()
        assert np.max(moments) > M.get_mass() * 1e-3**2, body.name()


def test_part_masses_add_up_to_the_whole(whole, lower):
    """Torso, each arm, forearm and hand weigh the source's sums (to 1e-6 kg); the whole body is
    exactly the lower body plus these parts, with no other body.
    """
    plant, _, instance = whole
    lower_plant, _, lower_instance = lower
    expected_upper = {"DWYTorso"}
    upper_mass = 0.0
    for part, (links, mass) in PARTS.items():
        sides = (None,) if part == "torso" else ("L", "R")
        for side in sides:
            assert part_mass(plant, links, side) == pytest.approx(mass, abs=1e-6), (part, side)
            assert part_mass(plant, links, side) == pytest.approx(FACTS_PART_KG[part], abs=5e-4)
            upper_mass += part_mass(plant, links, side)
            expected_upper |= set(links if side is None else [f"{side}{n}" for n in links])
    assert body_names(plant, instance) == body_names(lower_plant, lower_instance) | expected_upper
    total = plant.CalcTotalMass(plant.CreateDefaultContext())
    lower_total = lower_plant.CalcTotalMass(lower_plant.CreateDefaultContext())
    assert total == pytest.approx(lower_total + upper_mass, abs=1e-9)


#: Source inertials (URDF torso and arms xacro): mass, COM, (ixx, ixy, ixz, iyy, iyz, izz) as the
#: URDF writes them; DWYTorso through coman_facts.md §2 (its products other than Ixz set to 0).
SOURCE_INERTIALS = {
    "DWYTorso": (6.3617175, (-0.035850, 0.000018, 0.117557),
                 (3.4089e-2, 0.0, -7.565e-4, 3.0117e-2, 0.0, 2.5297e-2)),
    "RShy": (1.0462304, (0.0022714213, -0.0071091517, -0.057455221),
             (0.0030934574, 6.6702837e-5, 3.0222291e-4, 0.0029181573, -5.2663661e-4, 8.0830389e-4)),
    "LShr": (0.77683752, (-0.0038936743, -2.2022151e-6, -0.0048616005),
             (4.5812904e-4, 2.4111086e-7, 9.2521185e-6, 4.3089204e-4, 4.721695e-7, 3.4174855e-4)),
    "LForearm": (0.93351655, (0.0, 0.0, -0.0282), (0.001, 0.0, 0.0, 0.001, 0.0, 0.001)),
}


@pytest.mark.parametrize("name", sorted(SOURCE_INERTIALS))
def test_upper_body_links_carry_the_source_inertials(whole, name):
    """The torso, a right and a left (mirrored) arm link and a forearm have the source's mass,
    COM and inertia about the COM.
    """
    mass, com, (ixx, ixy, ixz, iyy, iyz, izz) = SOURCE_INERTIALS[name]
    M = whole[0].GetBodyByName(name).default_spatial_inertia()
    assert M.get_mass() == pytest.approx(mass, rel=1e-12)
    np.testing.assert_allclose(M.get_com(), com, rtol=0, atol=1e-12)
    I_cm = M.Shift(M.get_com()).CalcRotationalInertia().CopyToFullMatrix3()
    expected = np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
    np.testing.assert_allclose(I_cm, expected, rtol=0, atol=1e-12)


def test_lower_body_links_have_the_lower_body_inertias(whole, lower):
    """Every lower-body link (the waist lump, legs, feet, sole plates) has the same inertia."""
    plant, _, _ = whole
    lower_plant, _, lower_instance = lower
    for index in lower_plant.GetBodyIndices(lower_instance):
        name = lower_plant.get_body(index).name()
        expected = lower_plant.get_body(index).default_spatial_inertia().CopyToFullMatrix6()
        actual = plant.GetBodyByName(name).default_spatial_inertia().CopyToFullMatrix6()
        np.testing.assert_array_equal(actual, expected, err_msg=name)


# ---------------------------------------------------------------------------------------------
# Joints and actuators.

def test_twenty_revolute_joints_and_only_the_leg_actuators(whole):
    """12 leg + 8 arm revolute joints; the rest the floating base and the welds; 12 actuators,
    the leg joints' ``<joint>_motor`` in LEG_JOINT_NAMES order.
    """
    plant, _, instance = whole
    types = {plant.get_joint(i).name(): plant.get_joint(i).type_name()
             for i in plant.GetJointIndices(instance)}
    revolute = {n for n, t in types.items() if t == "revolute"}
    assert revolute == set(LEG_JOINT_NAMES) | set(ARM_JOINTS) and len(revolute) == 20
    assert {n for n, t in types.items() if t == "weld"} == WELDS
    assert sorted(t for n, t in types.items() if n not in revolute | WELDS) == ["quaternion_floating"]
    assert plant.num_actuators() == 12
    for k, name in enumerate(LEG_JOINT_NAMES):
        actuator = plant.get_joint_actuator(JointActuatorIndex(k))
        assert (actuator.name(), actuator.joint().name()) == (f"{name}_motor", name)


def test_arm_joints_follow_the_source_and_mirror(whole):
    """Arm joints: the URDF's parents, origins, axes and limits; the left arm mirrors the right
    (y negated, shoulder-lateral limits mirrored); no damping in the file (servos added in code).
    """
    plant, _, _ = whole
    for name, (parent, child, origin, axis, limits) in RIGHT_ARM.items():
        for side, mirror in (("R", 1.0), ("L", -1.0)):
            joint = plant.GetJointByName(side + name[1:])
            expected_parent = parent if parent == "DWYTorso" else side + parent[1:]
            assert joint.parent_body().name() == expected_parent
            assert joint.child_body().name() == side + child[1:]
            X_PF = joint.frame_on_parent().GetFixedPoseInBodyFrame()
            np.testing.assert_allclose(X_PF.translation(), np.array(origin) * [1, mirror, 1],
                                       atol=1e-12, err_msg=joint.name())
            np.testing.assert_allclose(X_PF.rotation().matrix(), np.eye(3), atol=1e-15)
            np.testing.assert_allclose(
                joint.frame_on_child().GetFixedPoseInBodyFrame().GetAsMatrix4(), np.eye(4), atol=1e-15)
            np.testing.assert_array_equal(joint.revolute_axis(), axis)
            lo, hi = limits if side == "R" or not name.endswith("ShLat") else (-limits[1], -limits[0])
            assert (joint.position_lower_limits()[0], joint.position_upper_limits()[0]) == (lo, hi)
            np.testing.assert_array_equal(joint.velocity_upper_limits(), [4.0])
            assert joint.default_damping() == 0.0
    root = ElementTree.parse(ModelFile(WHOLE)).getroot()
    for joint in root.iter("joint"):
        if joint.get("name") in ARM_JOINTS:
            assert float(joint.find("limit").get("effort")) == 50.0, joint.get("name")


def test_leg_joints_equal_the_lower_body(whole, lower):
    """Each leg joint has the same bodies, frames, axis, limits, damping and actuator limit."""
    plant, _, _ = whole
    lower_plant, _, _ = lower
    for name in LEG_JOINT_NAMES:
        a, b = plant.GetJointByName(name), lower_plant.GetJointByName(name)
        assert (a.parent_body().name(), a.child_body().name()) == \
            (b.parent_body().name(), b.child_body().name()), name
        for frame in ("frame_on_parent", "frame_on_child"):
            np.testing.assert_array_equal(
                getattr(a, frame)().GetFixedPoseInBodyFrame().GetAsMatrix4(),
                getattr(b, frame)().GetFixedPoseInBodyFrame().GetAsMatrix4(), err_msg=name)
        np.testing.assert_array_equal(a.revolute_axis(), b.revolute_axis())
        for limits in ("position_lower_limits", "position_upper_limits", "velocity_upper_limits"):
            np.testing.assert_array_equal(getattr(a, limits)(), getattr(b, limits)(), err_msg=name)
        assert a.default_damping() == b.default_damping()
        assert plant.GetJointActuatorByName(f"{name}_motor").effort_limit() == \
            lower_plant.GetJointActuatorByName(f"{name}_motor").effort_limit()


# ---------------------------------------------------------------------------------------------
# Frames and geometry.

@pytest.mark.parametrize("name", ["l_sole", "r_sole", "l_ft", "r_ft", "imu"])
def test_named_frames_are_those_of_the_lower_body(whole, lower, name):
    """The sole, F/T and IMU frames sit on the same bodies with the same fixed poses."""
    a, b = whole[0].GetFrameByName(name), lower[0].GetFrameByName(name)
    assert a.body().name() == b.body().name()
    np.testing.assert_array_equal(a.GetFixedPoseInBodyFrame().GetAsMatrix4(),
                                  b.GetFixedPoseInBodyFrame().GetAsMatrix4())


@pytest.mark.parametrize("side", ["l", "r"])
def test_foot_plates_are_welded_as_in_the_lower_body(whole, lower, side):
    """Each foot plate hangs on the same weld (parent ``*Foot``, same poses) as in the lower body."""
    a, b = whole[0].GetJointByName(f"{side}_ft_weld"), lower[0].GetJointByName(f"{side}_ft_weld")
    assert (a.parent_body().name(), a.child_body().name()) == (f"{side.upper()}Foot", f"{side}_foot_plate")
    assert (b.parent_body().name(), b.child_body().name()) == (f"{side.upper()}Foot", f"{side}_foot_plate")
    for frame in ("frame_on_parent", "frame_on_child"):
        np.testing.assert_array_equal(getattr(a, frame)().GetFixedPoseInBodyFrame().GetAsMatrix4(),
                                      getattr(b, frame)().GetFixedPoseInBodyFrame().GetAsMatrix4())


def test_collision_geometry_is_the_lower_bodys_only(whole, lower):
    """The pelvis front box and the sole spheres are as in the lower body; the upper body has
    no collision geometry.
    """
    plant, scene_graph, instance = whole
    lower_plant, lower_sg, lower_instance = lower
    lower_names = body_names(lower_plant, lower_instance)

    def shapes(p, sg, body_name):
        inspector = sg.model_inspector()
        return sorted((inspector.GetName(g).split("::")[-1], str(inspector.GetShape(g)),
                       tuple(inspector.GetPoseInFrame(g).GetAsMatrix4().ravel()))
                      for g in p.GetCollisionGeometriesForBody(p.GetBodyByName(body_name)))

    for name in body_names(plant, instance):
        if name in lower_names:
            assert shapes(plant, scene_graph, name) == shapes(lower_plant, lower_sg, name), name
        else:
            assert shapes(plant, scene_graph, name) == [], name
    assert shapes(plant, scene_graph, "waist") and shapes(plant, scene_graph, "l_foot_plate")


def test_torso_weld_and_shoulders_where_the_source_meshes_put_them(whole):
    """At q = 0 the shoulder joints (left +y) lie at (0.005305, ±0.0825, 0.324329) m in the waist
    frame: the URDF draws the shoulder meshes from (−0.005305, ∓0.0825, −0.844329) in the shoulder
    frames and the pelvis mesh from (0, 0, −0.52) in the waist frame (one common mesh origin), so
    the torso weld and the shoulder origins agree with the source's meshes. The ``torso`` frame
    lies level with them on DWYTorso.
    """
    plant, _, _ = whole
    context = plant.CreateDefaultContext()
    waist = plant.GetBodyByName("waist").body_frame()
    for side, sign in (("L", 1.0), ("R", -1.0)):
        p = plant.GetJointByName(f"{side}ShSag").frame_on_parent().CalcPose(context, waist).translation()
        np.testing.assert_allclose(p, [0.005305, sign * 0.0825, 0.844329 - 0.52], atol=2e-8)
    torso = plant.GetFrameByName("torso")
    assert torso.body().name() == "DWYTorso"
    np.testing.assert_allclose(torso.CalcPose(context, waist).translation(),
                               [0.005305, 0.0, 0.844329 - 0.52], atol=2e-8)


# ---------------------------------------------------------------------------------------------
# COM and inertia about Σ_B.

def test_com_at_zero_is_higher_than_the_lower_bodys(whole, lower):
    """At q = 0 (waist at the world origin) the whole-body COM is higher than the lower body's."""
    (plant, _, _), (lower_plant, _, _) = whole, lower
    z = plant.CalcCenterOfMassPositionInWorld(plant.CreateDefaultContext())[2]
    z_lower = lower_plant.CalcCenterOfMassPositionInWorld(lower_plant.CreateDefaultContext())[2]
    assert z > z_lower + 0.1


def test_lower_body_plus_torso_reproduces_the_facts_sheet(whole, lower):
    """Straight legs, the lower body and DWYTorso only: 22.31 kg, COM 0.482 m above the soles,
    6.78 / 6.71 kg·m² about Σ_B (coman_facts.md §2, CALC).
    """
    plant, _, instance = whole
    names = body_names(lower[0], lower[2]) | {"DWYTorso"}
    bodies = [i for i in plant.GetBodyIndices(instance) if plant.get_body(i).name() in names]
    mass, height, ixx, iyy = about_sigma_b(plant, instance, np.zeros(12), bodies)
    assert mass == pytest.approx(22.31, abs=0.005)
    assert height == pytest.approx(0.482, abs=0.0005)
    assert (ixx, iyy) == (pytest.approx(6.78, abs=0.005), pytest.approx(6.71, abs=0.005))


@pytest.mark.parametrize("pose, expected", [("standing", README_STANDING), ("straight", README_STRAIGHT)])
def test_readme_figures_about_sigma_b(whole, pose, expected):
    """The COM height and the inertia about Σ_B quoted in urdf/README.md (to their last digit)."""
    plant, _, instance = whole
    q = StandingJointPositions(plant) if pose == "standing" else np.zeros(12)
    _, height, ixx, iyy = about_sigma_b(plant, instance, q)
    assert height == pytest.approx(expected[0], abs=0.0005)
    assert (ixx, iyy) == (pytest.approx(expected[1], abs=0.005), pytest.approx(expected[2], abs=0.005))
