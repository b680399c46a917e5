"""Builders: the robot on the tilting platform with sensors and actuators, and (later) the
closed-loop stabilisation diagram.

``MakeComanOnPlatform(scenario)`` returns a Diagram with the discrete MultibodyPlant (time step =
control period, SAP), COMAN free on the two-revolute tilting platform driven by the plant's own
PD-controlled actuators, the sensor block, the series-elastic actuators and the push source.
Its exported input is ``coman.position_reference`` (12, rad); its exported outputs are every sensor
output as ``coman.<name>`` plus ``coman.joint_torque``, ``coman.motor_position`` and
``coman.push_force``.
"""

import dataclasses

import numpy as np
from pydrake.geometry import (
    AddCompliantHydroelasticProperties,
    AddContactMaterial,
    AddRigidHydroelasticProperties,
    Box,
    CollisionFilterDeclaration,
    GeometrySet,
    MeshcatVisualizer,
    MeshcatVisualizerParams,
    ProximityProperties,
    RoleAssign,
)
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import (
    AddMultibodyPlant,
    CoulombFriction,
    MultibodyPlantConfig,
)
from pydrake.multibody.tree import PdControllerGains
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import MatrixGain

from coman_drake.disturbances import PushDisturbance
from coman_drake.filters import LowPassFilter, StanceAnchor
from coman_drake.gait import WalkInPlacePattern
from coman_drake.model import (
    AddComan,
    LegJoints,
    MakeComanPlant,
    ModelFile,
    SetStandingState,
    StandingJointPositions,
    StaticStandingState,
)
from coman_drake.platform import PlatformMotionSource
from coman_drake.sag_compensation import (
    SagCompensation,
    SagCompensationTable,
    SagCompensator,
    SupportSagTables,
)
from coman_drake.scenario import Scenario
from coman_drake.sensors import SENSOR_OUTPUTS, ComanSensors
from coman_drake.series_elastic_actuators import (
    COMPLIANT_INDICES,
    ApplyActuatorModelToPlant,
    MotorGains,
    SeriesElasticActuators,
)


@dataclasses.dataclass
class ComanOnPlatformParts:
    """Handles to the systems added by :func:`AddComanOnPlatform`."""

    plant: object
    scene_graph: object
    robot: object
    platform: object
    sensors: object
    actuators: object
    platform_source: object
    pushes: object
    standing_q: np.ndarray
    visualizer: object = None
    reference_q: np.ndarray = None


def PlantConfig(scenario: Scenario, use_sampled_output_ports: bool = False):
    """The MultibodyPlantConfig of a scenario (discrete, SAP, time step = control period)."""
    return MultibodyPlantConfig(
        time_step=scenario.control_period_s,
        discrete_contact_approximation="sap",
        contact_model="point" if scenario.contact.model == "point" else
        "hydroelastic_with_fallback",
        use_sampled_output_ports=use_sampled_output_ports,
    )


def _material(contact, friction, stiffness_N_per_m):
    """Proximity properties with the scenario's contact material."""
    props = ProximityProperties()
    AddContactMaterial(contact.hunt_crossley_dissipation_s_per_m, stiffness_N_per_m, friction,
                       props)
    props.AddProperty("material", "relaxation_time", contact.relaxation_time_s)
    return props


def _contact_properties(plant, scene_graph, robot, platform, contact):
    """Assigns contact properties to the soles and plate; sets up the hydroelastic sole box."""
    source = plant.get_source_id()
    friction = CoulombFriction(contact.friction_coefficient, contact.friction_coefficient)
    plate_body = plant.GetBodyByName("platform_plate", platform)
    plate_ids = plant.GetCollisionGeometriesForBody(plate_body)
    for gid in plate_ids:
        props = _material(contact, friction, contact.point_stiffness_N_per_m)
        if contact.model == "hydroelastic":
            AddRigidHydroelasticProperties(0.05, props)
        scene_graph.AssignRole(source, gid, props, RoleAssign.kReplace)
    sphere_ids = []
    for side in ("l", "r"):
        body = plant.GetBodyByName(f"{side}_foot_plate", robot)
        for gid in plant.GetCollisionGeometriesForBody(body):
            props = _material(contact, friction, contact.point_stiffness_N_per_m)
            scene_graph.AssignRole(source, gid, props, RoleAssign.kReplace)
            sphere_ids.append(gid)
        if contact.model == "hydroelastic":
            from coman_drake.model import SOLE_X_RANGE_M, SOLE_Y_RANGE_M
            t = contact.sole_box_thickness_m
            lx = SOLE_X_RANGE_M[1] - SOLE_X_RANGE_M[0]
            ly = SOLE_Y_RANGE_M[1] - SOLE_Y_RANGE_M[0]
            cx = 0.5 * (SOLE_X_RANGE_M[0] + SOLE_X_RANGE_M[1])
            props = _material(contact, friction, None)
            AddCompliantHydroelasticProperties(0.02, contact.hydroelastic_modulus_Pa, props)
            sole = plant.GetFrameByName(f"{side}_sole", robot)
            X = sole.GetFixedPoseInBodyFrame() @ RigidTransform([cx, 0.0, 0.5 * t])
            plant.RegisterCollisionGeometry(body, X, Box(lx, ly, t), f"{side}_sole_box",
                                            props)
    if contact.model == "hydroelastic":
        # The corner spheres stay as geometry but do not collide with the plate.
        # Query the ids again: registering the sole boxes reallocated the plant's id vectors, so
        # ids taken before are stale. The box is each sole plate's last collision geometry.
        sphere_ids = []
        for side in ("l", "r"):
            body = plant.GetBodyByName(f"{side}_foot_plate", robot)
            sphere_ids += list(plant.GetCollisionGeometriesForBody(body))[:-1]
        plate_ids = plant.GetCollisionGeometriesForBody(plate_body)
        spheres, plate = GeometrySet(sphere_ids), GeometrySet(plate_ids)
        exclude = CollisionFilterDeclaration().ExcludeBetween(spheres, plate)
        scene_graph.collision_filter_manager().Apply(exclude)
    # The pelvis box (the pendulum's target) never touches the plate: filter the pair, which also
    # keeps box–box queries (unsupported under AutoDiffXd) out of linearisations.
    waist_ids = list(plant.GetCollisionGeometriesForBody(plant.GetBodyByName("waist", robot)))
    plate_ids = list(plant.GetCollisionGeometriesForBody(plate_body))
    waist_set, plate_set = GeometrySet(waist_ids), GeometrySet(plate_ids)
    scene_graph.collision_filter_manager().Apply(
        CollisionFilterDeclaration().ExcludeBetween(waist_set, plate_set))


def PendulumPivot(scenario: Scenario) -> RigidTransform:
    """Pose in W of the impact pendulum's pivot: placed so that the bob (radius 0.05 m, on a
    0.75 m rod) touches the front face of the pelvis (``waist_front`` collision box) when the
    pendulum is at ``impact_deg`` from the vertical, in the robot's initial pose.
    """
    from coman_drake.model import ModelFile as _mf  # noqa: F401 (the URDF numbers below)
    length_m, radius_m = 0.75, 0.05  # urdf/impact_pendulum.urdf
    front_x_m, front_z_m = 0.07, 0.05  # waist_front box face and centre height, waist frame
    standing_q = StandingJointPositions(MakeComanPlant(), scenario.robot.standing)
    X_WWaist = InitialRobotState(scenario, standing_q)[1]
    p_face = X_WWaist @ np.array([front_x_m, 0.0, front_z_m])
    a = np.radians(scenario.pendulum.impact_deg)
    # θ < 0 puts the bob on the +x side: bob centre = pivot + (L sin|θ|, 0, −L cos θ).
    pivot = p_face + np.array([radius_m - length_m * np.sin(a), 0.0, length_m * np.cos(a)])
    return RigidTransform(pivot)


def _add_pendulum(plant, scene_graph, robot, scenario):
    """Adds the impact pendulum (welded pivot, catching actuator, contact materials)."""
    parser = Parser(plant)
    parser.SetStrictParsing()
    (pendulum,) = parser.AddModels(ModelFile("impact_pendulum.urdf"))
    plant.RenameModelInstance(pendulum, "pendulum")
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName("pendulum_pivot", pendulum),
                     PendulumPivot(scenario))
    joint = plant.GetJointByName("pendulum_joint", pendulum)
    plant.AddJointActuator("pendulum_catch", joint, 200.0)
    friction = CoulombFriction(0.3, 0.3)
    source = plant.get_source_id()
    for body in (plant.GetBodyByName("pendulum_bob", pendulum),
                 plant.GetBodyByName("waist", robot)):
        for gid in plant.GetCollisionGeometriesForBody(body):
            scene_graph.AssignRole(source, gid, _material(scenario.contact, friction, 1.0e5),
                                   RoleAssign.kReplace)
    return pendulum


def AddComanOnPlatform(builder: DiagramBuilder, scenario: Scenario, meshcat=None,
                       use_sampled_output_ports: bool = False,
                       support_from_estimate: bool = False) -> ComanOnPlatformParts:
    """Adds plant + scene graph, platform source, pushes, sensors and SEA to ``builder``.

    Args:
        builder: the DiagramBuilder.
        scenario: a validated :class:`Scenario`.
        meshcat: optional Meshcat instance for visualisation (``None``: none).
        use_sampled_output_ports: the plant's sampled-output-port option (False: outputs are
            computed from the current state, so the first tick already reads real forces and the
            diagram can be linearised).
        support_from_estimate: the sensors orient Σ_B by their ``support_inclination`` input
            (connected by :func:`AddStabilizer` to the terrain estimate).
    """
    scenario.validate()
    plant, scene_graph = AddMultibodyPlant(PlantConfig(scenario, use_sampled_output_ports),
                                           builder)
    plant.set_name("plant")
    robot = AddComan(plant, "coman")
    parser = Parser(plant)
    parser.SetStrictParsing()
    (platform,) = parser.AddModels(ModelFile("tilting_platform.urdf"))
    plant.RenameModelInstance(platform, "platform")
    ApplyActuatorModelToPlant(plant, scenario.robot.actuators, robot)
    for name in ("platform_roll", "platform_pitch"):
        plant.GetJointActuatorByName(f"{name}_motor", platform).set_controller_gains(
            PdControllerGains(p=scenario.platform.kp_Nm_per_rad,
                              d=scenario.platform.kd_Nms_per_rad))
    _contact_properties(plant, scene_graph, robot, platform, scenario.contact)
    pendulum = None
    if scenario.pendulum.enabled:
        pendulum = _add_pendulum(plant, scene_graph, robot, scenario)
    plant.Finalize()

    standing_q = StandingJointPositions(MakeComanPlant(), scenario.robot.standing)
    period = scenario.control_period_s
    source = builder.AddNamedSystem("platform_motion", PlatformMotionSource(scenario.platform))
    builder.Connect(source.get_output_port(), plant.get_desired_state_input_port(platform))

    waist = plant.GetBodyByName("waist", robot)
    com_in_waist = _standing_com_in_waist(standing_q)
    X_WWaist0 = InitialRobotState(scenario, standing_q)[1]
    initial_points = [X_WWaist0 @ (com_in_waist if p.at_com else np.asarray(p.point_in_waist_m))
                      for p in scenario.pushes]
    pushes = builder.AddNamedSystem("pushes", PushDisturbance(
        waist.index(), scenario.pushes, com_in_waist, initial_points))
    if scenario.pushes:  # without pushes the plant's input is left at zero (no per-step cost)
        builder.Connect(pushes.GetOutputPort("spatial_forces"),
                        plant.get_applied_spatial_force_input_port())
    # The waist's pose and spatial velocity (floating-base state of the robot) for hand pushes.
    nq, nv = plant.num_positions(robot), plant.num_velocities(robot)
    select = np.zeros((13, nq + nv))
    select[:7, :7] = np.eye(7)
    select[7:, nq:nq + 6] = np.eye(6)
    waist_state = builder.AddNamedSystem("waist_state", MatrixGain(select))
    builder.Connect(plant.get_state_output_port(robot), waist_state.get_input_port())
    builder.Connect(waist_state.get_output_port(), pushes.GetInputPort("body_state"))

    sensors = builder.AddNamedSystem("sensors", ComanSensors(plant, robot, platform, period,
                                                             support_from_estimate))
    builder.Connect(plant.get_state_output_port(), sensors.GetInputPort("plant_state"))
    builder.Connect(plant.get_body_poses_output_port(), sensors.GetInputPort("body_poses"))
    builder.Connect(plant.get_body_spatial_velocities_output_port(),
                    sensors.GetInputPort("body_spatial_velocities"))
    builder.Connect(plant.get_reaction_forces_output_port(),
                    sensors.GetInputPort("reaction_forces"))

    actuators = builder.AddNamedSystem(
        "actuators", SeriesElasticActuators(scenario.robot.actuators, period))
    builder.Connect(sensors.GetOutputPort("joint_state"), actuators.GetInputPort("joint_state"))
    builder.Connect(actuators.GetOutputPort("joint_torque"),
                    plant.get_actuation_input_port(robot))

    if pendulum is not None:
        from coman_drake.disturbances import PendulumCatcher
        catcher = builder.AddNamedSystem("pendulum_catcher", PendulumCatcher(scenario.pendulum))
        builder.Connect(plant.get_state_output_port(pendulum),
                        catcher.GetInputPort("pendulum_state"))
        builder.Connect(catcher.GetOutputPort("torque"), plant.get_actuation_input_port(pendulum))
    visualizer = None
    if meshcat is not None:
        visualizer = MeshcatVisualizer.AddToBuilder(
            builder, scene_graph, meshcat, MeshcatVisualizerParams(publish_period=1.0 / 30))
    return ComanOnPlatformParts(plant, scene_graph, robot, platform, sensors, actuators, source,
                                pushes, standing_q, visualizer)


def _standing_com_in_waist(standing_q):
    plant = MakeComanPlant()
    context = plant.CreateDefaultContext()
    SetStandingState(plant, context, standing_q, RigidTransform())
    X_WWaist = plant.GetBodyByName("waist").EvalPoseInWorld(context)
    return X_WWaist.inverse() @ plant.CalcCenterOfMassPositionInWorld(context)


def MakeComanOnPlatform(scenario: Scenario, meshcat=None, use_sampled_output_ports=False):
    """The robot on the platform with sensors and SEA; the joint references are an input.

    Returns:
        A Diagram named ``coman_on_platform`` with input ``coman.position_reference`` (12, rad)
        and outputs ``coman.<sensor output>``, ``coman.joint_torque``, ``coman.motor_position``,
        ``coman.push_force``. Use :func:`SetInitialState` on its context before simulating.
    """
    builder = DiagramBuilder()
    parts = AddComanOnPlatform(builder, scenario, meshcat, use_sampled_output_ports)
    builder.ExportInput(parts.actuators.GetInputPort("position_reference"),
                        "coman.position_reference")
    for name, _ in SENSOR_OUTPUTS:
        builder.ExportOutput(parts.sensors.GetOutputPort(name), f"coman.{name}")
    builder.ExportOutput(parts.actuators.GetOutputPort("joint_torque"), "coman.joint_torque")
    builder.ExportOutput(parts.actuators.GetOutputPort("motor_position"), "coman.motor_position")
    builder.ExportOutput(parts.pushes.GetOutputPort("push_force"), "coman.push_force")
    diagram = builder.Build()
    diagram.set_name("coman_on_platform")
    return diagram


@dataclasses.dataclass
class StabilizerParts:
    """Handles to the Fig. 7 blocks added by :func:`AddStabilizer`."""

    terrain_estimator: object
    admittance: object
    attitude: object
    com_ik: object
    foot_poses: object
    gait: object = None


def StandingFootPoses(standing_q) -> np.ndarray:
    """The sole frames l_sole, r_sole in Σ_B for the standing joint angles, as two 7-vectors
    [qw, qx, qy, qz, x, y, z] (the constant foot targets of the COM IK while standing).
    """
    plant = MakeComanPlant()
    context = plant.CreateDefaultContext()
    SetStandingState(plant, context, standing_q, RigidTransform())
    poses = []
    for name in ("l_sole", "r_sole"):
        X = plant.GetFrameByName(name).CalcPoseInWorld(context)
        q = X.rotation().ToQuaternion()
        poses.append(np.concatenate([[q.w(), q.x(), q.y(), q.z()], X.translation()]))
    return np.array(poses)


def AddStabilizer(builder: DiagramBuilder, parts: ComanOnPlatformParts,
                  scenario: Scenario) -> StabilizerParts:
    """Adds the Fig. 7 controller between the sensors and the actuators of ``parts``.

    Sensors → TerrainEstimator → (equilibrium, inclination) → AdmittanceController and
    AttitudeCompensation → ComInverseKinematics (with the standing foot poses) → SEA references.
    Every block runs at the scenario's control period.
    """
    from pydrake.systems.primitives import Adder, ConstantVectorSource

    from coman_drake.admittance_controller import AdmittanceController
    from coman_drake.attitude_compensation import AttitudeCompensation
    from coman_drake.com_inverse_kinematics import ComInverseKinematics
    from coman_drake.terrain_estimator import TerrainEstimator

    period = scenario.control_period_s
    ctrl = scenario.controller
    sensors = parts.sensors
    te = builder.AddNamedSystem("terrain_estimator", TerrainEstimator(ctrl.terrain, period))
    if sensors.HasInputPort("support_inclination"):
        builder.Connect(te.GetOutputPort("terrain_inclination"),
                        sensors.GetInputPort("support_inclination"))
    for name in ("imu_rpy", "foot_orientation_l", "foot_orientation_r", "cop_l", "cop_r",
                 "force_z_l", "force_z_r"):
        builder.Connect(sensors.GetOutputPort(name), te.GetInputPort(name))
    ad = builder.AddNamedSystem("admittance", AdmittanceController(ctrl.admittance, period))
    builder.Connect(te.GetOutputPort("terrain_inclination"),
                    ad.GetInputPort("terrain_inclination"))
    feet = StandingFootPoses(parts.standing_q)
    gait = None
    positions = {name: sensors.GetOutputPort(name)
                 for name in ("com_B", "sensor_position_l", "sensor_position_r")}
    if scenario.walking.enabled:
        gait = builder.AddNamedSystem("gait", WalkInPlacePattern(
            scenario.walking.pattern, period, feet, ctrl.admittance.length_m))
        if ctrl.stance_anchor:
            anchor = builder.AddNamedSystem("stance_anchor", StanceAnchor(period))
            builder.Connect(gait.GetOutputPort("support_phase"),
                            anchor.GetInputPort("support_phase"))
            for name, port in positions.items():
                builder.Connect(port, anchor.GetInputPort(name))
            positions = {name: anchor.GetOutputPort(name) for name in positions}
    if ad.HasInputPort("support_weight_l"):
        if gait is None:
            raise ValueError("controller.admittance.single_support_authority = "
                             f"{ctrl.admittance.single_support_authority}: below 1 it needs a "
                             "support schedule (walking.enabled: true)")
        builder.Connect(gait.GetOutputPort("support_weight_l"),
                        ad.GetInputPort("support_weight_l"))
    for name in ("wrench_l", "wrench_r"):
        builder.Connect(sensors.GetOutputPort(name), ad.GetInputPort(name))
    for name in ("sensor_position_l", "sensor_position_r"):
        builder.Connect(positions[name], ad.GetInputPort(name))
    if ad.HasInputPort("com_measured"):
        com = positions["com_B"]
        if ctrl.com_filter_hz > 0:
            lp = builder.AddNamedSystem("com_filter", LowPassFilter(3, ctrl.com_filter_hz,
                                                                    period))
            builder.Connect(com, lp.get_input_port())
            com = lp.get_output_port()
        builder.Connect(com, ad.GetInputPort("com_measured"))
    at = builder.AddNamedSystem("attitude", AttitudeCompensation(period))
    builder.Connect(te.GetOutputPort("equilibrium"), at.GetInputPort("equilibrium"))
    ik = builder.AddNamedSystem("com_ik", ComInverseKinematics(MakeComanPlant(), period,
                                                              ctrl.ik))
    builder.Connect(at.GetOutputPort("torso_orientation"), ik.GetInputPort("torso_orientation"))
    builder.Connect(ad.GetOutputPort("com_position"), ik.GetInputPort("com_position"))
    foot_sources = []
    if gait is not None:
        # Walking in place (§3.5): the pattern's COM sway enters as an offset of the admittance
        # controller's equilibrium (so its spring-damper acts about the pattern and its COM
        # output is the pattern's COM with the admittance offset superimposed); the IK follows
        # the pattern's sole poses. Σ_B stays the sensors' midpoint of the soles (anchoring it
        # on the stance sole in single support made its origin jump at each lift-off by the
        # joints' sag, which kicked the admittance loop: the robot fell after 3 steps).
        q0 = builder.AddNamedSystem("walking_equilibrium", Adder(2, 2))
        builder.Connect(te.GetOutputPort("equilibrium"), q0.get_input_port(0))
        builder.Connect(gait.GetOutputPort("equilibrium_offset"), q0.get_input_port(1))
        builder.Connect(q0.get_output_port(), ad.GetInputPort("equilibrium"))
        for side in ("l", "r"):
            builder.Connect(gait.GetOutputPort(f"foot_pose_{side}"),
                            ik.GetInputPort(f"foot_pose_{side}"))
    else:
        builder.Connect(te.GetOutputPort("equilibrium"), ad.GetInputPort("equilibrium"))
        for k, side in enumerate(("l", "r")):
            src = builder.AddNamedSystem(f"foot_pose_{side}", ConstantVectorSource(feet[k]))
            builder.Connect(src.get_output_port(), ik.GetInputPort(f"foot_pose_{side}"))
            foot_sources.append(src)
    add = builder.AddNamedSystem("sag_compensation", Adder(2, 12))
    builder.Connect(ik.GetOutputPort("joint_position_reference"), add.get_input_port(0))
    builder.Connect(add.get_output_port(), parts.actuators.GetInputPort("position_reference"))
    if ctrl.sag_compensation and ctrl.sag_slope_range_deg > 0:
        grid, table = SagCompensationTable(parts.standing_q, scenario)
        support = None
        if gait is not None and ctrl.sag_single_support:
            support = SupportSagTables(parts.standing_q, scenario)[1]
        sag = builder.AddNamedSystem("sag_offset", SagCompensator(grid, table, support))
        builder.Connect(te.GetOutputPort("equilibrium"), sag.GetInputPort("equilibrium"))
        if support is not None:
            builder.Connect(gait.GetOutputPort("support_weight_l"),
                            sag.GetInputPort("support_weight_l"))
        builder.Connect(sag.GetOutputPort("joint_offset"), add.get_input_port(1))
        context = _FixedInput(sag, "equilibrium", np.zeros(2))
        if support is not None:
            sag.GetInputPort("support_weight_l").FixValue(context, [0.5])
        offset = np.array(sag.GetOutputPort("joint_offset").Eval(context))
    else:
        offset = SagCompensation(parts.standing_q, scenario) if ctrl.sag_compensation else \
            np.zeros(12)
        off = builder.AddNamedSystem("sag_offset", ConstantVectorSource(offset))
        builder.Connect(off.get_output_port(), add.get_input_port(1))
    parts.reference_q = parts.standing_q + offset
    return StabilizerParts(te, ad, at, ik, foot_sources, gait)


def _FixedInput(system, port, value):
    context = system.CreateDefaultContext()
    system.GetInputPort(port).FixValue(context, value)
    return context


def MakeStabilizationDiagram(scenario: Scenario, meshcat=None, use_sampled_output_ports=False):
    """The closed loop of Fig. 7: plant on the tilting platform, sensors, terrain estimator →
    equilibrium → admittance controller and attitude compensation → COM IK → SEA → plant.

    Returns:
        A Diagram named ``stabilization`` exporting every sensor output as ``coman.<name>`` and
        the controller signals ``controller.<block>.<port>``. Call :func:`SetInitialState` on its
        context before simulating.
    """
    builder = DiagramBuilder()
    parts = AddComanOnPlatform(builder, scenario, meshcat, use_sampled_output_ports,
                               scenario.controller.support_frame == "estimate")
    stab = AddStabilizer(builder, parts, scenario)
    for name, _ in SENSOR_OUTPUTS:
        builder.ExportOutput(parts.sensors.GetOutputPort(name), f"coman.{name}")
    builder.ExportOutput(parts.actuators.GetOutputPort("joint_torque"), "coman.joint_torque")
    builder.ExportOutput(parts.pushes.GetOutputPort("push_force"), "coman.push_force")
    for block in (stab.terrain_estimator, stab.admittance, stab.attitude, stab.com_ik):
        for i in range(block.num_output_ports()):
            port = block.get_output_port(i)
            builder.ExportOutput(port, f"controller.{block.get_name()}.{port.get_name()}")
    diagram = builder.Build()
    diagram.set_name("stabilization")
    return diagram


def PlatformPose(roll_rad: float, pitch_rad: float) -> RigidTransform:
    """Pose in W of the plate's top frame for the given joint angles (roll about x, then pitch)."""
    return RigidTransform(RotationMatrix.MakeXRotation(roll_rad)
                          @ RotationMatrix.MakeYRotation(pitch_rad))


def SetInitialState(diagram, context, scenario: Scenario, standing_q=None):
    """Sets the initial state: the platform at its t = 0 pose, the robot standing on it at rest.

    The robot holds the standing joint references ``standing_q`` (default: from the scenario);
    it starts at the static equilibrium of its compliant joints under gravity on the plate
    (:func:`StaticStandingState`), soles flat on the plate with Σ_B at the plate's pivot, the
    springs preloaded with the static joint torques and all velocities zero — so a still platform
    gives a still robot from the first tick.

    Returns:
        The joint references ``standing_q`` (12, rad).
    """
    plant = diagram.GetSubsystemByName("plant")
    actuators = diagram.GetSubsystemByName("actuators")
    plant_context = plant.GetMyMutableContextFromRoot(context)
    robot = plant.GetModelInstanceByName("coman")
    platform = plant.GetModelInstanceByName("platform")
    if standing_q is None:
        standing_q = StandingJointPositions(MakeComanPlant(), scenario.robot.standing)
    q, X_WWaist, tau, x0 = InitialRobotState(scenario, standing_q)
    plant.GetJointByName("platform_roll", platform).set_angle(plant_context, x0[0])
    plant.GetJointByName("platform_pitch", platform).set_angle(plant_context, x0[1])
    plant.GetJointByName("platform_roll", platform).set_angular_rate(plant_context, x0[2])
    plant.GetJointByName("platform_pitch", platform).set_angular_rate(plant_context, x0[3])
    if scenario.pendulum.enabled:
        inst = plant.GetModelInstanceByName("pendulum")
        jp = plant.GetJointByName("pendulum_joint", inst)
        jp.set_angle(plant_context, -np.radians(scenario.pendulum.release_deg))
        jp.set_angular_rate(plant_context, 0.0)
    sea = scenario.robot.actuators
    joints = LegJoints(plant, robot)
    for jnt, qi in zip(joints, q):
        jnt.set_angle(plant_context, qi)
    plant.SetFreeBodyPose(plant_context, plant.GetBodyByName("waist", robot), X_WWaist)
    plant.SetVelocities(plant_context, robot, np.zeros(plant.num_velocities(robot)))
    # Compliant joints: spring preloaded with the static torque, θ_m = q + τ / k_s.
    q_motor = q + tau / sea.spring_stiffness_Nm_per_rad
    actuators.SetMotorState(actuators.GetMyMutableContextFromRoot(context), q_motor)
    return standing_q


def InitialRobotState(scenario: Scenario, standing_q):
    """The robot's initial state: static equilibrium on the plate at its t = 0 pose.

    Returns:
        (q, X_WWaist, tau, x0_platform): joint angles (12, rad), waist pose in W, static joint
        torques (12, N·m) and the platform's initial state [roll, pitch, rates].
    """
    x0 = scenario.platform.evaluate(0.0)
    X_WP = PlatformPose(x0[0], x0[1])
    g_B = X_WP.rotation().inverse() @ np.array([0.0, 0.0, -9.81])
    q, X_BWaist, tau = StaticStandingState(standing_q, JointStiffness(scenario.robot.actuators),
                                           g_B)
    if scenario.contact.model == "point":
        # Start with the sole spheres compressed by their static share of the weight (8 spheres),
        # so the first contact step already carries the robot.
        depth_m = 15.95 * 9.81 / (8 * scenario.contact.point_stiffness_N_per_m)
        X_BWaist = RigidTransform([0.0, 0.0, -depth_m]) @ X_BWaist
    return q, X_WP @ X_BWaist, tau, x0


def JointStiffness(params) -> np.ndarray:
    """Effective static stiffness of each leg joint (N·m/rad): k_p k_s / (k_p + k_s) for the
    compliant joints (servo in series with the spring), k_p for the stiff ones.
    """
    k = np.full(12, params.stiff_kp_Nm_per_rad, dtype=float)
    ks = params.spring_stiffness_Nm_per_rad
    for i in COMPLIANT_INDICES:
        kp = MotorGains(params, i)[0]
        k[i] = kp * ks / (kp + ks) if kp > 0 else 1e-9
    return k


__all__ = ["AddComanOnPlatform", "AddStabilizer", "ComanOnPlatformParts", "InitialRobotState",
           "JointStiffness", "MakeComanOnPlatform", "MakeStabilizationDiagram", "PlantConfig",
           "PlatformPose", "SagCompensation", "SetInitialState", "StabilizerParts",
           "StandingFootPoses"]
