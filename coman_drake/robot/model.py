"""The COMAN models (the lower body and the whole body): file locations, names, the robot-only
plant and the standing pose.

Frames and names follow DESIGN.md §2 and §4: body ``waist`` (floating base, frame ``imu`` on it),
frames ``l_sole``/``r_sole`` (sole plane under each ankle, x forward, z up) and ``l_ft``/``r_ft``
(F/T sensor origins, 0.065 m below each ankle axis), and the 12 leg joints named as in
``coman_facts.md`` §1. Every 2-vector of angles is ``[about x, about y]`` in rad.
"""


import dataclasses
import importlib.resources
from pathlib import Path

import numpy as np
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import JointIndex

from coman_drake._internal.config import Config, Field

#: The 12 leg joints in the plant's actuator order (left leg then right; coman_facts.md §1 order).
LEG_JOINT_SUFFIXES = ("HipSag", "HipLat", "HipYaw", "KneeSag", "AnkLat", "AnkSag")
LEG_JOINT_NAMES = tuple(f"{s}{j}" for s in ("L", "R") for j in LEG_JOINT_SUFFIXES)
#: Compliant (SEA) joints: hip, knee and ankle pitch (coman_facts.md §3, RBT).
COMPLIANT_JOINT_NAMES = tuple(n for n in LEG_JOINT_NAMES if n.endswith("Sag"))
NUM_LEG_JOINTS = 12
PLATFORM_JOINT_NAMES = ("platform_roll", "platform_pitch")

#: The robot models a scenario may simulate (``robot.model``) and their files in ``urdf/``: the
#: lower body (legs, pelvis and the waist modules, 15.95 kg) and the whole body (with the torso,
#: arms, forearms and hands, 31.45 kg; ``urdf/README.md``).
MODEL_FILES = {"lower_body": "coman_lower_body.urdf", "whole_body": "coman_whole_body.urdf"}
ROBOT_MODELS = tuple(MODEL_FILES)
#: The whole body's arm joints (4 per arm, P16 §2), held by position servos at their zero, the
#: named pose "arms hanging" (:class:`ArmServoParams`); the forearms and hands are welded.
ARM_JOINT_SUFFIXES = ("ShSag", "ShLat", "ShYaw", "Elbj")
ARM_JOINT_NAMES = tuple(f"{s}{j}" for s in ("L", "R") for j in ARM_JOINT_SUFFIXES)

ANKLE_TO_SOLE_M = 0.09  # coman_facts.md §1 (URDF r_sole_joint)
ANKLE_TO_FT_M = 0.065  # coman_facts.md §4 (URDF l/r_leg_ft)
HIP_HALF_SPACING_M = 0.0726  # coman_facts.md §1 [D]
#: Sole extent in the sole frame (coman_facts.md §1 "recommended foot").
SOLE_X_RANGE_M = (-0.06, 0.13)
SOLE_Y_RANGE_M = (-0.05, 0.05)


def ModelsDirectory() -> Path:
    """Returns the directory that holds the URDF files (installed or source checkout)."""
    try:
        path = Path(str(importlib.resources.files("coman_drake.urdf")))
        if (path / "coman_lower_body.urdf").exists():
            return path
    except (ModuleNotFoundError, TypeError):
        pass
    path = Path(__file__).resolve().parents[2] / "urdf"  # the source checkout: <repo>/urdf
    if (path / "coman_lower_body.urdf").exists():
        return path
    raise FileNotFoundError("coman_drake cannot find its urdf/ directory")


def ModelFile(name: str) -> str:
    """Returns the absolute path of one of the model files in ``urdf/``."""
    path = ModelsDirectory() / name
    if not path.exists():
        raise FileNotFoundError(f"no model file {name!r} in {ModelsDirectory()}")
    return str(path)


#: The name of the model package (``urdf/package.xml``): models load as
#: ``package://coman_drake_models/<file>``.
MODEL_PACKAGE = "coman_drake_models"


def ModelUrl(name: str) -> str:
    """The ``package://`` URL of one of the model files in ``urdf/`` (checked to exist)."""
    ModelFile(name)
    return f"package://{MODEL_PACKAGE}/{name}"


def ModelParser(plant: MultibodyPlant) -> Parser:
    """A strict :class:`Parser` for ``plant`` that knows the model package (``urdf/package.xml``).

    Strict parsing turns the parser's silent repairs (placeholder inertias, zero-effort actuators
    skipped) into errors (DRAKE_NOTES.md).
    """
    parser = Parser(plant)
    parser.SetStrictParsing()
    if not parser.package_map().Contains(MODEL_PACKAGE):
        parser.package_map().AddPackageXml(ModelFile("package.xml"))
    return parser


def ScaledMassUrdf(text: str, mass_scale: float) -> str:
    """Returns the URDF ``text`` with every link's mass and rotational inertia multiplied by
    ``mass_scale`` (dimensionless; the centres of mass and the geometry are kept).

    Scaling mass and inertia together keeps each link's density distribution: the model of a robot
    uniformly heavier or lighter than the nominal one (the model-uncertainty sweep's ±10 % mass).
    """
    import xml.etree.ElementTree as ElementTree

    if not np.isfinite(mass_scale) or mass_scale <= 0.0:
        raise ValueError(f"mass_scale = {mass_scale!r}: must be a finite number > 0")
    root = ElementTree.fromstring(text)
    for inertial in root.iter("inertial"):
        mass = inertial.find("mass")
        mass.set("value", repr(float(mass.get("value")) * mass_scale))
        inertia = inertial.find("inertia")
        for key in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz"):
            inertia.set(key, repr(float(inertia.get(key)) * mass_scale))
    return ElementTree.tostring(root, encoding="unicode")


@dataclasses.dataclass
class ArmServoParams(Config):
    """The position servos that hold the whole body's arm joints at the named pose "arms
    hanging" (every arm joint at 0, the URDF zero; the paper's experiments keep the arms still):
    a joint-space spring and damper on each arm joint, computed inside the plant.

    Attributes:
        kp_Nm_per_rad: servo stiffness (coman_facts.md §3: the cogimon hardware impedance,
            300 N·m/rad; CGM).
        kd_Nms_per_rad: servo damping (coman_facts.md §3: 30 N·m·s/rad; CGM).
    """

    kp_Nm_per_rad: float = Field(300.0, "N·m/rad", "(0, inf)")
    kd_Nms_per_rad: float = Field(30.0, "N·m·s/rad", "[0, inf)")


def _CheckModel(model: str) -> str:
    if model not in MODEL_FILES:
        raise ValueError(f"robot.model = {model!r}: accepted {' | '.join(ROBOT_MODELS)}")
    return model


def RigidArmsUrdf(text: str) -> str:
    """The URDF ``text`` with every arm joint welded at its zero (the named pose "arms
    hanging"): the controller's model of the whole body, whose arms the servos keep still.
    Every URDF joint origin has rpy = 0 and the pose is the joints' zero, so the weld is exact.
    """
    import xml.etree.ElementTree as ElementTree

    root = ElementTree.fromstring(text)
    for joint in root.iter("joint"):
        if joint.get("name") in ARM_JOINT_NAMES:
            joint.set("type", "fixed")
            for tag in ("axis", "limit", "dynamics"):
                for child in joint.findall(tag):
                    joint.remove(child)
    return ElementTree.tostring(root, encoding="unicode")


def AddComan(plant: MultibodyPlant, name: str = "coman", mass_scale: float = 1.0,
             model: str = "lower_body", arm_servo: ArmServoParams = None,
             rigid_arms: bool = False):
    """Parses a COMAN model into ``plant`` (strict parsing); returns its model instance.

    Args:
        plant: the (unfinalised) plant.
        name: the model instance's name.
        mass_scale: every link's mass and rotational inertia times this (dimensionless, > 0;
            1.0 parses the model file unchanged). Only the simulated plant is scaled: the
            controller's models keep the nominal masses (model uncertainty).
        model: ``lower_body`` or ``whole_body`` (:data:`MODEL_FILES`).
        arm_servo: the whole body's arm servos (default :class:`ArmServoParams`); each arm
            joint gets a ``RevoluteSpring`` to 0 rad and the servo's damping as joint damping
            (both in the plant: no port, no Python on the step).
        rigid_arms: the whole body with its arms welded at the named pose (the controller's
            model, :func:`MakeComanPlant`); ``arm_servo`` is then unused.
    """
    from pydrake.multibody.tree import RevoluteSpring

    file = MODEL_FILES[_CheckModel(model)]
    if mass_scale == 1.0 and not (rigid_arms and model == "whole_body"):
        (instance,) = ModelParser(plant).AddModels(url=ModelUrl(file))
    else:
        text = Path(ModelFile(file)).read_text()
        if mass_scale != 1.0:
            text = ScaledMassUrdf(text, mass_scale)
        if rigid_arms and model == "whole_body":
            text = RigidArmsUrdf(text)
        (instance,) = ModelParser(plant).AddModelsFromString(text, "urdf")
    plant.RenameModelInstance(instance, name)
    if model == "whole_body" and not rigid_arms:
        servo = ArmServoParams() if arm_servo is None else arm_servo
        for joint_name in ARM_JOINT_NAMES:
            joint = plant.GetJointByName(joint_name, instance)
            joint.set_default_damping(servo.kd_Nms_per_rad)
            plant.AddForceElement(RevoluteSpring(joint, 0.0, servo.kp_Nm_per_rad))
    return instance


def RobotModelOf(plant: MultibodyPlant, instance=None) -> str:
    """``whole_body`` when the robot in ``plant`` has arms (welded or jointed), else
    ``lower_body``.
    """
    has = (lambda n: plant.HasBodyNamed(n, instance)) if instance is not None else \
        plant.HasBodyNamed
    return "whole_body" if has("DWYTorso") else "lower_body"


def LegJoints(plant: MultibodyPlant, instance=None):
    """Returns the 12 leg joints of ``plant`` in actuator order."""
    if instance is None:
        return [plant.GetJointByName(n) for n in LEG_JOINT_NAMES]
    return [plant.GetJointByName(n, instance) for n in LEG_JOINT_NAMES]


def MakeComanPlant(time_step_s: float = 0.0, model: str = "lower_body") -> MultibodyPlant:
    """Returns the finalised robot-only plant (floating ``waist``, no ground, no platform): the
    controller's model of the robot.

    Used by the COM inverse kinematics, the sensors' kinematics and the analysis. Its positions
    are ``[q_waist (quaternion wxyz, xyz; 7), q_legs (12, actuator order)]`` for either model:
    the whole body's arms are welded at the named pose (:func:`RigidArmsUrdf`), as the servos
    hold them.

    Args:
        time_step_s: plant time step in s (0 for a continuous plant).
        model: ``lower_body`` or ``whole_body``.
    """
    if not time_step_s >= 0.0:
        raise ValueError(f"time_step_s = {time_step_s}: must be >= 0")
    plant = MultibodyPlant(time_step_s)
    AddComan(plant, model=model, rigid_arms=True)
    plant.Finalize()
    return plant


@dataclasses.dataclass
class StandingPose(Config):
    """The named standing pose: knees slightly bent, soles flat, COM over the Σ_B origin.

    Attributes:
        knee_rad: knee flexion (both legs), rad; hip and ankle pitch are solved so that the soles
            stay parallel to the waist and the COM lies over the midpoint of the ankles.
        hip_roll_rad: hip roll, rad (0: feet under the hips).
    """

    knee_rad: float = Field(0.4, "rad", "[0, 1.2]")
    hip_roll_rad: float = Field(0.0, "rad", "[-0.2, 0.2]")


def StandingJointPositions(plant: MultibodyPlant, pose: StandingPose = StandingPose()):
    """Returns the 12 leg-joint angles of ``pose`` (actuator order), rad.

    Solved on ``plant`` (a robot-only plant) by bisection on the hip/ankle split so that the COM's
    x coordinate relative to the ankles' midpoint is zero with the soles parallel to the waist.
    """
    context = plant.CreateDefaultContext()
    joints = LegJoints(plant)

    def com_x(hip):
        q = _leg_angles(hip, pose)
        for j, qi in zip(joints, q):
            j.set_angle(context, qi)
        p_com = plant.CalcCenterOfMassPositionInWorld(context)
        p_l = plant.GetFrameByName("l_sole").CalcPoseInWorld(context).translation()
        p_r = plant.GetFrameByName("r_sole").CalcPoseInWorld(context).translation()
        return p_com[0] - 0.5 * (p_l[0] + p_r[0])

    lo, hi = -pose.knee_rad - 0.2, 0.2
    f_lo, f_hi = com_x(lo), com_x(hi)
    if f_lo * f_hi > 0:
        raise ValueError(f"StandingPose(knee_rad={pose.knee_rad}): no hip angle puts the COM over "
                         "the ankles")
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        f_mid = com_x(mid)
        if f_mid * f_lo > 0:
            lo, f_lo = mid, f_mid
        else:
            hi = mid
    return _leg_angles(0.5 * (lo + hi), pose)


def _leg_angles(hip_pitch, pose):
    ankle = -(hip_pitch + pose.knee_rad)  # soles parallel to the waist (pitch angles add to 0)
    one = [hip_pitch, pose.hip_roll_rad, 0.0, pose.knee_rad, -pose.hip_roll_rad, ankle]
    other = [hip_pitch, -pose.hip_roll_rad, 0.0, pose.knee_rad, pose.hip_roll_rad, ankle]
    return np.array(one + other)


def SetStandingState(plant: MultibodyPlant, context, q_legs, X_WSupport: RigidTransform,
                     instance=None):
    """Places the robot with joint angles ``q_legs`` so that its soles lie flat at ``X_WSupport``.

    ``X_WSupport`` is the pose of Σ_B (midpoint of the ankles' sole projections; z normal to the
    support). The waist is oriented like Σ_B; all velocities are zeroed.
    """
    waist = plant.GetBodyByName("waist", instance) if instance is not None else \
        plant.GetBodyByName("waist")
    joints = LegJoints(plant, instance)
    for j, qi in zip(joints, q_legs):
        j.set_angle(context, qi)
    plant.SetFreeBodyPose(context, waist, RigidTransform())
    get = (lambda n: plant.GetFrameByName(n, instance)) if instance is not None else \
        plant.GetFrameByName
    p_l = get("l_sole").CalcPoseInWorld(context).translation()
    p_r = get("r_sole").CalcPoseInWorld(context).translation()
    p_WaistB = 0.5 * (p_l + p_r)  # Σ_B origin seen from the waist (waist at identity)
    X_BWaist = RigidTransform(RotationMatrix(), -p_WaistB)
    plant.SetFreeBodyPose(context, waist, X_WSupport @ X_BWaist)
    plant.SetVelocities(context, instance, np.zeros(plant.num_velocities(instance))) \
        if instance is not None else plant.SetVelocities(context, np.zeros(plant.num_velocities()))


def JointIndices(plant: MultibodyPlant, instance=None):
    """Returns the position and velocity start indices of the 12 leg joints (actuator order)."""
    joints = LegJoints(plant, instance)
    return (np.array([j.position_start() for j in joints]),
            np.array([j.velocity_start() for j in joints]))


__all__ = [
    "ANKLE_TO_FT_M", "ANKLE_TO_SOLE_M", "ARM_JOINT_NAMES", "AddComan", "ArmServoParams",
    "MODEL_FILES", "ROBOT_MODELS", "RigidArmsUrdf", "RobotModelOf", "MODEL_PACKAGE", "ModelParser", "ModelUrl",
    "COMPLIANT_JOINT_NAMES", "JointIndex",
    "JointIndices", "LEG_JOINT_NAMES", "LegJoints", "MakeComanPlant", "ModelFile",
    "ModelsDirectory", "NUM_LEG_JOINTS", "PLATFORM_JOINT_NAMES", "SOLE_X_RANGE_M",
    "SOLE_Y_RANGE_M", "SetStandingState", "StandingComHeight", "StandingFootPoses", "StandingStart",
    "StandingStartOf", "StandingJointPositions",
    "StandingPose", "StaticStandingState", "WaistPoseForFlatSoles",
]


def StaticStandingState(q_ref, joint_stiffness_Nm_per_rad, gravity_B_mps2=(0.0, 0.0, -9.81),
                        iterations: int = 30, plant: MultibodyPlant = None):
    """The static equilibrium of the robot standing on both soles with compliant joints.

    With joint references ``q_ref`` and an effective joint stiffness K_j per joint (the series
    stiffness of motor servo and spring), finds the joint angles q at which the joints carry the
    static load: K_j (q_ref − q) = τ_j(q), where τ_j are the joint torques that hold the robot
    against gravity with the ground wrenches split at minimum norm between the two soles. Solved by
    fixed-point iteration; the soles stay flat and Σ_B (midpoint of the sole origins) is the frame
    of ``gravity_B_mps2``.

    Args:
        q_ref: 12 joint references (actuator order), rad.
        joint_stiffness_Nm_per_rad: 12 effective joint stiffnesses, N·m/rad.
        gravity_B_mps2: gravity expressed in Σ_B (m/s²).
        iterations: fixed-point iterations.
        plant: a robot-only plant (default: a new ``MakeComanPlant()``).

    Returns:
        (q, X_BWaist, tau_joints): equilibrium joint angles (12, rad), the waist pose in Σ_B and
        the joint torques there (12, N·m).
    """
    plant = MakeComanPlant() if plant is None else plant
    gravity_before = plant.gravity_field().gravity_vector().copy()
    try:
        plant.mutable_gravity_field().set_gravity_vector(np.asarray(gravity_B_mps2, dtype=float))
        return _static_standing_state(plant, q_ref, joint_stiffness_Nm_per_rad, iterations)
    finally:
        plant.mutable_gravity_field().set_gravity_vector(gravity_before)


def MirrorSymmetric(q):
    """The left–right symmetric part of 12 leg-joint values (actuator order): pitch joints equal
    on both legs, roll and yaw joints opposite (the robot is mirror-symmetric about x–z).
    """
    q = np.asarray(q, dtype=float)
    sign = np.array([1.0 if n.endswith("Sag") else -1.0 for n in LEG_JOINT_NAMES[:6]])
    left = 0.5 * (q[:6] + sign * q[6:])
    return np.concatenate([left, sign * left])


def _static_standing_state(plant, q_ref, joint_stiffness_Nm_per_rad, iterations):
    from pydrake.multibody.tree import JacobianWrtVariable

    context = plant.CreateDefaultContext()
    q_ref = np.asarray(q_ref, dtype=float)
    k = np.asarray(joint_stiffness_Nm_per_rad, dtype=float)
    q = q_ref.copy()
    joints = LegJoints(plant)
    v_idx = np.array([j.velocity_start() for j in joints])
    soles = [plant.GetFrameByName("l_sole"), plant.GetFrameByName("r_sole")]
    waist = plant.GetBodyByName("waist")
    tau = np.zeros(12)
    for _ in range(iterations):
        X_BWaist = WaistPoseForFlatSoles(plant, context, q, waist, joints, soles)
        plant.SetFreeBodyPose(context, waist, X_BWaist)
        tau_g = plant.CalcGravityGeneralizedForces(context)
        J = np.vstack([plant.CalcJacobianSpatialVelocity(
            context, JacobianWrtVariable.kV, s, np.zeros(3), plant.world_frame(),
            plant.world_frame()) for s in soles])  # 12 × nv, wrenches at the sole origins
        base = np.arange(6)
        lam = -np.linalg.pinv(J[:, base].T) @ tau_g[base]
        tau = -(tau_g + J.T @ lam)[v_idx]
        if np.allclose(q_ref, MirrorSymmetric(q_ref), atol=1e-12):
            tau = MirrorSymmetric(tau)  # a symmetric robot under symmetric references
        q_new = q_ref - tau / k
        if np.max(np.abs(q_new - q)) < 1e-12:
            q = q_new
            break
        q = q_new
    X_BWaist = WaistPoseForFlatSoles(plant, context, q, waist, joints, soles)
    return q, X_BWaist, tau


def WaistPoseForFlatSoles(plant, context, q, waist, joints, soles):
    """Waist pose in Σ_B such that the sole frames' mean pose is Σ_B (soles flat at z = 0).

    Args:
        plant: a robot-only plant (``MakeComanPlant()``).
        context: its context (the leg angles are set in it, the waist left at the identity).
        q: the 12 leg angles, rad, actuator order.
        waist: the ``waist`` body.
        joints: ``LegJoints(plant)``.
        soles: the ``l_sole`` and ``r_sole`` frames.
    """
    for j, qi in zip(joints, q):
        j.set_angle(context, qi)
    plant.SetFreeBodyPose(context, waist, RigidTransform())
    X = [s.CalcPoseInWorld(context) for s in soles]  # in the waist frame (waist at identity)
    p_mid = 0.5 * (X[0].translation() + X[1].translation())
    R_l = X[0].rotation()
    R_rel = R_l.inverse() @ X[1].rotation()
    aa = R_rel.ToAngleAxis()
    from pydrake.common.eigen_geometry import AngleAxis
    R_mid = R_l @ RotationMatrix(AngleAxis(0.5 * aa.angle(), aa.axis()))
    X_WaistB = RigidTransform(R_mid, p_mid)
    return X_WaistB.inverse()


@dataclasses.dataclass(frozen=True)
class StandingStart:
    """The named standing posture and what follows from it, computed once per pose on one
    robot-only plant (:func:`StandingStartOf`): what every builder and the initial state read.

    Attributes:
        pose: the :class:`StandingPose`.
        standing_q: its 12 leg angles, rad, actuator order (:func:`StandingJointPositions`).
        foot_poses: (2, 7) the sole frames l_sole, r_sole in Σ_B, [qw, qx, qy, qz, x, y, z]
            (:func:`StandingFootPoses`): the COM IK's foot targets while standing.
        com_in_waist_m: the COM in the waist frame, m.
        com_height_m: the COM's height above Σ_B, m (:func:`StandingComHeight`): l of the
            paper's Table 1.
        model: the robot model (``lower_body`` or ``whole_body``).
        mass_kg: the model's total mass, kg: m of Table 1.
        inertia_about_pivot_kgm2: the model's rotational inertia about the Σ_B origin, about x
            and y, kg·m²: I = I_c + m l² of Table 1.
    """

    pose: StandingPose
    standing_q: np.ndarray
    foot_poses: np.ndarray
    com_in_waist_m: np.ndarray
    com_height_m: float
    model: str = "lower_body"
    mass_kg: float = 0.0
    inertia_about_pivot_kgm2: tuple = (0.0, 0.0)

    def PendulumLength(self, length_m=None) -> float:
        """l, m: ``length_m`` if given, else the standing COM height (the admittance law's
        pendulum when a scenario does not set it).
        """
        return self.com_height_m if length_m is None else float(length_m)

    def PendulumMass(self, mass_kg=None) -> float:
        """m, kg: ``mass_kg`` if given, else the model's total mass (Table 1's m)."""
        return self.mass_kg if mass_kg is None else float(mass_kg)


def StandingStartOf(pose: StandingPose = StandingPose(), model: str = "lower_body") -> StandingStart:
    """The :class:`StandingStart` of ``pose`` on ``model`` (cached per pose and model: the same
    arrays every call).
    """
    key = (float(pose.knee_rad), float(pose.hip_roll_rad), _CheckModel(model))
    if key not in _STARTS:
        plant = MakeComanPlant(model=model)
        standing_q = StandingJointPositions(plant, pose)
        context = plant.CreateDefaultContext()
        SetStandingState(plant, context, standing_q, RigidTransform())
        X_WWaist = plant.GetBodyByName("waist").EvalPoseInWorld(context)
        com_W = plant.CalcCenterOfMassPositionInWorld(context)
        feet = []
        for name in ("l_sole", "r_sole"):
            X = plant.GetFrameByName(name).CalcPoseInWorld(context)
            q = X.rotation().ToQuaternion()
            feet.append(np.concatenate([[q.w(), q.x(), q.y(), q.z()], X.translation()]))
        arrays = [np.array(standing_q), np.array(feet), X_WWaist.inverse() @ com_W]
        for a in arrays:
            a.setflags(write=False)
        # Table 1's I about the pivot (the Σ_B origin, here the world origin), axes x and y.
        bodies = [b for b in plant.GetBodyIndices(plant.GetModelInstanceByName("coman"))]
        inertia = plant.CalcSpatialInertia(context, plant.world_frame(), bodies) \
            .CalcRotationalInertia().CopyToFullMatrix3()
        _STARTS[key] = StandingStart(dataclasses.replace(pose), *arrays, float(com_W[2]), model,
                                     float(plant.CalcTotalMass(context)),
                                     (float(inertia[0, 0]), float(inertia[1, 1])))
    return _STARTS[key]


_STARTS = {}  # StandingStartOf's cache: (knee_rad, hip_roll_rad, model) -> StandingStart


def StandingComHeight(standing_q, plant: MultibodyPlant = None) -> float:
    """The height of the whole-body COM above Σ_B, m, with the robot standing at ``standing_q``
    (12 leg angles, rad, actuator order) with its soles flat on Σ_B (``SetStandingState`` with
    Σ_B at the world origin): the pendulum length l of the admittance law (paper eq. 1, Table 1)
    when a scenario does not set it.
    """
    plant = MakeComanPlant() if plant is None else plant
    context = plant.CreateDefaultContext()
    SetStandingState(plant, context, standing_q, RigidTransform())
    return float(plant.CalcCenterOfMassPositionInWorld(context)[2])


def StandingFootPoses(standing_q, model: str = "lower_body") -> np.ndarray:
    """The sole frames l_sole, r_sole in Σ_B for the standing joint angles, as two 7-vectors
    [qw, qx, qy, qz, x, y, z] (m): the constant foot targets of the COM IK while standing.

    Args:
        standing_q: the 12 leg angles, rad, actuator order (e.g. ``StandingJointPositions``).
        model: the robot model (the feet are the same on both; the argument keeps the call
            explicit).

    Returns:
        (2, 7) array: row 0 l_sole, row 1 r_sole, as ``SetStandingState`` places them with Σ_B
        at the soles' midpoint.
    """
    plant = MakeComanPlant(model=model)
    context = plant.CreateDefaultContext()
    SetStandingState(plant, context, standing_q, RigidTransform())
    poses = []
    for name in ("l_sole", "r_sole"):
        X = plant.GetFrameByName(name).CalcPoseInWorld(context)
        q = X.rotation().ToQuaternion()
        poses.append(np.concatenate([[q.w(), q.x(), q.y(), q.z()], X.translation()]))
    return np.array(poses)
