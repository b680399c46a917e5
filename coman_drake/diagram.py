"""Builders: the robot on the tilting platform with its sensors and actuators, and the closed
loop of Fig. 7 around it. Builders only: the facts they use live with the robot
(:mod:`coman_drake.robot`) and the controller (:mod:`coman_drake.stabilizer`).

``MakeComanOnPlatform(scenario)`` returns a Diagram with the discrete MultibodyPlant (time step =
control period, SAP), COMAN free on the two-revolute tilting platform driven by the plant's own
PD-controlled actuators, the sensor block, the series-elastic actuators and the push source.
Its exported input is ``coman.position_reference`` (12, rad); its exported outputs are every sensor
output as ``coman.<name>`` plus ``coman.joint_torque``, ``coman.motor_position`` and
``coman.push_force``.

``MakeStabilizationDiagram(scenario, meshcat=None, *, prebuild=None)`` closes the loop of Fig. 7
with :func:`AddStabilizer`; ``prebuild(builder, parts)`` adds systems (loggers, monitors' inputs)
before ``Build()``, so the experiments, the analysis, the sweeps and the notebooks build one loop
and start it from one initial state (:func:`SetInitialState`).
"""

import dataclasses

import numpy as np
from pydrake.common import RandomDistribution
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
from pydrake.math import RigidTransform
from pydrake.multibody.plant import (
    AddMultibodyPlant,
    CoulombFriction,
    MultibodyPlantConfig,
)
from pydrake.multibody.tree import PdControllerGains
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import (
    Adder,
    ConstantVectorSource,
    Demultiplexer,
    MatrixGain,
    RandomSource,
)

from coman_drake.robot.disturbances import PendulumCatcher, PushDisturbance
from coman_drake.robot.model import (
    SOLE_X_RANGE_M,
    SOLE_Y_RANGE_M,
    AddComan,
    LegJoints,
    MakeComanPlant,
    ModelParser,
    ModelUrl,
    SetStandingState,
    StandingComHeight,
    StandingFootPoses,
    StandingJointPositions,
    StaticStandingState,
)
from coman_drake.robot.platform import PlatformMotionSource, PlatformPose
from coman_drake.robot.sensor_faults import RAW_SIZE, SeedSensingNoise, SensorFaults
from coman_drake.robot.sensors import SENSOR_GROUPS, SENSOR_OUTPUTS, ComanSensors
from coman_drake.robot.series_elastic_actuators import (
    ApplyActuatorModelToPlant,
    JointStiffness,
    SeriesElasticActuators,
)
from coman_drake.scenario import Scenario
from coman_drake.stabilizer.admittance_controller import AdmittanceController
from coman_drake.stabilizer.attitude_compensation import AttitudeCompensation
from coman_drake.stabilizer.com_inverse_kinematics import ComInverseKinematics
from coman_drake.stabilizer.filters import LowPassFilter, StanceAnchor
from coman_drake.stabilizer.gait import WalkInPlacePattern
from coman_drake.stabilizer.sag_compensation import (
    SagCompensation,
    SagCompensationTable,
    SagCompensator,
    SagTableSpec,
    SupportSagTables,
)
from coman_drake.stabilizer.swing_levelling import SwingSoleLevelling
from coman_drake.stabilizer.terrain_estimator import TerrainEstimator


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
    #: Sensor output name → the port the loop reads it from: a C++ Demultiplexer output of the
    #: sensors' ``group_*`` ports (one Python crossing per group and tick), or the sensors' own
    #: port for the two on-demand outputs.
    sensor_outputs: dict = dataclasses.field(default_factory=dict)

    def sensor(self, name: str):
        """The output port the loop reads sensor output ``name`` from (see ``sensor_outputs``)."""
        if name in self.sensor_outputs:
            return self.sensor_outputs[name]
        return self.sensors.GetOutputPort(name)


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
    (pendulum,) = ModelParser(plant).AddModels(url=ModelUrl("impact_pendulum.urdf"))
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
    robot = AddComan(plant, "coman", scenario.robot.mass_scale)
    (platform,) = ModelParser(plant).AddModels(url=ModelUrl("tilting_platform.urdf"))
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

    realistic = not scenario.sensing.is_ideal()
    sensors = builder.AddNamedSystem("sensors", ComanSensors(
        plant, robot, platform, period, support_from_estimate, measured_raw=realistic,
        imu_latency_ticks=scenario.sensing.latency_compensation_ticks()))
    faults = None
    if realistic:
        # Realistic sensing (DESIGN §7): raw truth → SensorFaults (with a seeded Gaussian
        # RandomSource, one sample per tick) → the raw vector the sensors derive outputs from.
        faults = builder.AddNamedSystem("sensor_faults", SensorFaults(
            scenario.sensing.effective_faults(), period))
        noise = builder.AddNamedSystem("sensing_noise", RandomSource(
            RandomDistribution.kGaussian, 2 * RAW_SIZE, period))
        builder.Connect(sensors.GetOutputPort("raw_truth"), faults.GetInputPort("raw_truth"))
        builder.Connect(noise.get_output_port(), faults.GetInputPort("unit_noise"))
        builder.Connect(faults.GetOutputPort("raw_measured"), sensors.GetInputPort("raw_measured"))
    builder.Connect(plant.get_state_output_port(), sensors.GetInputPort("plant_state"))
    builder.Connect(plant.get_body_poses_output_port(), sensors.GetInputPort("body_poses"))
    builder.Connect(plant.get_body_spatial_velocities_output_port(),
                    sensors.GetInputPort("body_spatial_velocities"))
    builder.Connect(plant.get_reaction_forces_output_port(),
                    sensors.GetInputPort("reaction_forces"))

    sensor_outputs = {}
    for group, members in SENSOR_GROUPS.items():
        demux = builder.AddNamedSystem(f"sensors_{group}",
                                       Demultiplexer([n for _, n in members]))
        builder.Connect(sensors.GetOutputPort(f"group_{group}"), demux.get_input_port())
        for i, (name, _) in enumerate(members):
            sensor_outputs[name] = demux.get_output_port(i)
    actuators = builder.AddNamedSystem(
        "actuators", SeriesElasticActuators(scenario.robot.actuators, period))
    if faults is None:
        builder.Connect(sensor_outputs["joint_state"], actuators.GetInputPort("joint_state"))
    else:
        # The springs act on the true deflection and the stiff servos close their loops on
        # their own motor encoders: the actuators read the plant's joint state, not the
        # (corrupted) link encoders the controller reads (with ideal sensing the two are equal).
        joints = LegJoints(plant, robot)
        select = np.zeros((24, plant.num_multibody_states()))
        for i, joint in enumerate(joints):
            select[i, joint.position_start()] = 1.0
            select[12 + i, plant.num_positions() + joint.velocity_start()] = 1.0
        true_joints = builder.AddNamedSystem("true_joint_state", MatrixGain(select))
        builder.Connect(plant.get_state_output_port(), true_joints.get_input_port())
        builder.Connect(true_joints.get_output_port(), actuators.GetInputPort("joint_state"))
    builder.Connect(actuators.GetOutputPort("joint_torque"),
                    plant.get_actuation_input_port(robot))

    if pendulum is not None:
        catcher = builder.AddNamedSystem("pendulum_catcher", PendulumCatcher(scenario.pendulum))
        builder.Connect(plant.get_state_output_port(pendulum),
                        catcher.GetInputPort("pendulum_state"))
        builder.Connect(catcher.GetOutputPort("torque"), plant.get_actuation_input_port(pendulum))
    visualizer = None
    if meshcat is not None:
        visualizer = MeshcatVisualizer.AddToBuilder(
            builder, scene_graph, meshcat, MeshcatVisualizerParams(publish_period=1.0 / 30))
    return ComanOnPlatformParts(plant, scene_graph, robot, platform, sensors, actuators, source,
                                pushes, standing_q, visualizer, sensor_outputs=sensor_outputs)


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
        builder.ExportOutput(parts.sensor(name), f"coman.{name}")
    builder.ExportOutput(parts.actuators.GetOutputPort("joint_torque"), "coman.joint_torque")
    builder.ExportOutput(parts.actuators.GetOutputPort("motor_position"), "coman.motor_position")
    builder.ExportOutput(parts.pushes.GetOutputPort("push_force"), "coman.push_force")
    diagram = builder.Build()
    diagram.set_name("coman_on_platform")
    return diagram


@dataclasses.dataclass
class StabilizerParts:
    """Handles to the controller systems added by :func:`AddStabilizer`.

    Attributes:
        terrain_estimator, admittance, attitude, com_ik: the Fig. 7 blocks.
        sag_offset: the sag compensation's offset source (``SagCompensator`` or a constant).
        reference_q: the joint references (12, rad) the loop commands at rest in its initial
            state: the standing pose plus the sag offset at q0 = 0 (:func:`ReferenceJointPositions`).
            :func:`SetInitialState` starts the robot holding these.
        foot_poses: the constant sole-pose sources of the IK while standing (empty list while
            walking).
        gait: the walking pattern, or None.
        stance_anchor, com_filter, swing_levelling: our extensions when the scenario enables
            them, else None.
    """

    terrain_estimator: object
    admittance: object
    attitude: object
    com_ik: object
    sag_offset: object
    reference_q: np.ndarray
    foot_poses: list = dataclasses.field(default_factory=list)
    gait: object = None
    stance_anchor: object = None
    com_filter: object = None
    swing_levelling: object = None


@dataclasses.dataclass
class StabilizationParts:
    """What :func:`MakeStabilizationDiagram` hands its ``prebuild`` hook: the plant side and the
    controller side of the loop, before ``Build()``.
    """

    coman: ComanOnPlatformParts
    stabilizer: StabilizerParts

    def systems(self) -> dict:
        """Every named system of the loop that a caller may log from: name → system."""
        c, s = self.coman, self.stabilizer
        named = {"plant": c.plant, "sensors": c.sensors, "actuators": c.actuators,
                 "pushes": c.pushes, "platform_motion": c.platform_source,
                 "terrain_estimator": s.terrain_estimator, "admittance": s.admittance,
                 "attitude": s.attitude, "com_ik": s.com_ik, "sag_offset": s.sag_offset,
                 "gait": s.gait, "stance_anchor": s.stance_anchor, "com_filter": s.com_filter,
                 "swing_levelling": s.swing_levelling}
        return {name: system for name, system in named.items() if system is not None}


def PendulumLength(scenario: Scenario, standing_q=None) -> float:
    """l, m: ``controller.admittance.length_m``, or when that is None the model's COM height
    above Σ_B in the scenario's standing pose ``standing_q`` (``StandingComHeight``; None: the
    pose of ``robot.standing``), so that the law's COM reference at rest (eq. 25 at θ_d = 0) is
    where the standing robot's COM is.
    """
    length_m = scenario.controller.admittance.length_m
    if length_m is not None:
        return float(length_m)
    if standing_q is None:
        standing_q = StandingJointPositions(MakeComanPlant(), scenario.robot.standing)
    return StandingComHeight(standing_q)


def AdmittanceParamsOf(scenario: Scenario, standing_q=None):
    """The scenario's admittance parameters with the pendulum length resolved
    (:func:`PendulumLength`): what the closed loop's ``AdmittanceController`` is built with.
    """
    return dataclasses.replace(scenario.controller.admittance,
                               length_m=PendulumLength(scenario, standing_q))


def SagTableSpecOf(scenario: Scenario, standing_q=None) -> SagTableSpec:
    """The sag-compensation tables' configuration of a scenario (``controller.*``, the SEA)."""
    ctrl = scenario.controller
    if standing_q is None:
        standing_q = StandingJointPositions(MakeComanPlant(), scenario.robot.standing)
    return SagTableSpec(
        joint_stiffness_Nm_per_rad=tuple(JointStiffness(scenario.robot.actuators)),
        period_s=scenario.control_period_s, ik=ctrl.ik,
        pendulum_length_m=PendulumLength(scenario, standing_q),
        slope_range_deg=ctrl.sag_slope_range_deg,
        sway_m=scenario.walking.pattern.sway_amplitude_m)


def _SagOffsetSystem(scenario: Scenario, standing_q):
    """The sag compensation's offset source: a ``SagCompensator`` reading the equilibrium (and the
    planned support while walking), or a constant (the flat-ground offset, or zeros when off).
    """
    ctrl = scenario.controller
    spec = SagTableSpecOf(scenario, standing_q)
    if ctrl.sag_compensation and ctrl.sag_slope_range_deg > 0:
        grid, table = SagCompensationTable(standing_q, spec)
        support = None
        if scenario.walking.enabled and ctrl.sag_single_support:
            support = SupportSagTables(standing_q, spec)[1]
        return SagCompensator(grid, table, support)
    offset = SagCompensation(standing_q, spec) if ctrl.sag_compensation else np.zeros(12)
    return ConstantVectorSource(offset)


def _OffsetAtRest(sag) -> np.ndarray:
    """The offset (12, rad) of a sag offset source at rest: q0 = 0 and, while walking, half the
    weight on each foot.
    """
    context = sag.CreateDefaultContext()
    if sag.HasInputPort("equilibrium"):
        sag.GetInputPort("equilibrium").FixValue(context, np.zeros(2))
    if sag.HasInputPort("support_weight_l"):
        sag.GetInputPort("support_weight_l").FixValue(context, [0.5])
    return np.array(sag.get_output_port().Eval(context))


def ReferenceJointPositions(scenario: Scenario, standing_q=None) -> np.ndarray:
    """The joint references (12, rad) the closed loop commands at rest on the scenario's initial
    plate: the standing pose (``robot.standing``) plus the sag offset at q0 = 0.
    """
    if standing_q is None:
        standing_q = StandingJointPositions(MakeComanPlant(), scenario.robot.standing)
    return np.asarray(standing_q, dtype=float) + _OffsetAtRest(_SagOffsetSystem(scenario, standing_q))


def AddStabilizer(builder: DiagramBuilder, parts: ComanOnPlatformParts,
                  scenario: Scenario) -> StabilizerParts:
    """Adds the Fig. 7 controller between the sensors and the actuators of ``parts``.

    Sensors → TerrainEstimator → (equilibrium, inclination) → AdmittanceController and
    AttitudeCompensation → ComInverseKinematics (with the standing foot poses, or the walking
    pattern's) → + sag offset → SEA references. Every block runs at the scenario's control
    period.

    Returns:
        The :class:`StabilizerParts`, with the reference joint positions the loop starts from.
    """
    period = scenario.control_period_s
    ctrl = scenario.controller
    sensors = parts.sensors
    te = builder.AddNamedSystem("terrain_estimator", TerrainEstimator(ctrl.terrain, period))
    if sensors.HasInputPort("support_inclination"):
        builder.Connect(te.GetOutputPort("terrain_inclination"),
                        sensors.GetInputPort("support_inclination"))
    for name in ("imu_rpy", "foot_orientation_l", "foot_orientation_r", "cop_l", "cop_r",
                 "force_z_l", "force_z_r") + (("sole_position_l", "sole_position_r")
                                              if ctrl.terrain.double_support_roll_probe else ()):
        builder.Connect(parts.sensor(name), te.GetInputPort(name))
    admittance = AdmittanceParamsOf(scenario, parts.standing_q)
    ad = builder.AddNamedSystem("admittance", AdmittanceController(admittance, period))
    builder.Connect(te.GetOutputPort("terrain_inclination"),
                    ad.GetInputPort("terrain_inclination"))
    feet = StandingFootPoses(parts.standing_q)
    gait = anchor = com_filter = levelling = None
    positions = {name: parts.sensor(name)
                 for name in ("com_B", "sensor_position_l", "sensor_position_r")}
    if scenario.walking.enabled:
        gait = builder.AddNamedSystem("gait", WalkInPlacePattern(
            scenario.walking.pattern, period, feet, admittance.length_m))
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
                             f"{ctrl.admittance.single_support_authority} (_xy: "
                             f"{ctrl.admittance.single_support_authority_xy}), "
                             "single_support_stiffness = "
                             f"{ctrl.admittance.single_support_stiffness}: an authority below 1 "
                             "or a one-foot K_s needs a support schedule (walking.enabled: true)")
        builder.Connect(gait.GetOutputPort("support_weight_l"),
                        ad.GetInputPort("support_weight_l"))
    for name in ("wrench_l", "wrench_r"):
        builder.Connect(parts.sensor(name), ad.GetInputPort(name))
    for name in ("sensor_position_l", "sensor_position_r"):
        builder.Connect(positions[name], ad.GetInputPort(name))
    if ad.HasInputPort("com_measured"):
        com = positions["com_B"]
        if ctrl.com_filter_hz > 0:
            com_filter = builder.AddNamedSystem(
                "com_filter", LowPassFilter(3, ctrl.com_filter_hz, period))
            builder.Connect(com, com_filter.get_input_port())
            com = com_filter.get_output_port()
        builder.Connect(com, ad.GetInputPort("com_measured"))
    at = builder.AddNamedSystem("attitude", AttitudeCompensation(
        period, ctrl.torso_feedback_gain_xy, ctrl.torso_feedback_filter_hz))
    builder.Connect(te.GetOutputPort("equilibrium"), at.GetInputPort("equilibrium"))
    if at.HasInputPort("imu_rpy"):  # ours: IMU feedback on the waist attitude
        builder.Connect(parts.sensor("imu_rpy"), at.GetInputPort("imu_rpy"))
    ik = builder.AddNamedSystem("com_ik", ComInverseKinematics(MakeComanPlant(), period,
                                                              ctrl.ik))
    builder.Connect(at.GetOutputPort("torso_orientation"), ik.GetInputPort("torso_orientation"))
    builder.Connect(ad.GetOutputPort("com_position"), ik.GetInputPort("com_position"))
    foot_sources = []
    if gait is not None:
        # Walking in place (§3.5): the pattern's COM sway enters as an offset of the admittance
        # controller's equilibrium (so its spring-damper acts about the pattern and its COM
        # output is the pattern's COM with the admittance offset superimposed); the IK follows
        # the pattern's sole poses. Σ_B is the sensors' midpoint of the soles; with
        # ``controller.stance_anchor`` the positions the law reads are re-anchored on the stance
        # sole in single support (StanceAnchor, above).
        q0 = builder.AddNamedSystem("walking_equilibrium", Adder(2, 2))
        builder.Connect(te.GetOutputPort("equilibrium"), q0.get_input_port(0))
        builder.Connect(gait.GetOutputPort("equilibrium_offset"), q0.get_input_port(1))
        builder.Connect(q0.get_output_port(), ad.GetInputPort("equilibrium"))
        feet_out = gait
        if ctrl.swing_levelling:  # ours: the swing sole levelled against the measured stance leg
            feet_out = levelling = builder.AddNamedSystem("swing_levelling",
                                                          SwingSoleLevelling(period))
            for side in ("l", "r"):
                builder.Connect(gait.GetOutputPort(f"foot_pose_{side}"),
                                feet_out.GetInputPort(f"foot_pose_{side}"))
                builder.Connect(parts.sensor(f"foot_orientation_{side}"),
                                feet_out.GetInputPort(f"foot_orientation_{side}"))
            builder.Connect(at.GetOutputPort("torso_orientation"),
                            feet_out.GetInputPort("torso_orientation"))
            builder.Connect(gait.GetOutputPort("swing_weights"),
                            feet_out.GetInputPort("swing_weights"))
        for side in ("l", "r"):
            builder.Connect(feet_out.GetOutputPort(f"foot_pose_{side}"),
                            ik.GetInputPort(f"foot_pose_{side}"))
    else:
        if ctrl.swing_levelling:
            raise ValueError("controller.swing_levelling = true levels the swing sole of a "
                             "walking pattern: it needs walking.enabled: true")
        builder.Connect(te.GetOutputPort("equilibrium"), ad.GetInputPort("equilibrium"))
        for k, side in enumerate(("l", "r")):
            src = builder.AddNamedSystem(f"foot_pose_{side}", ConstantVectorSource(feet[k]))
            builder.Connect(src.get_output_port(), ik.GetInputPort(f"foot_pose_{side}"))
            foot_sources.append(src)
    add = builder.AddNamedSystem("sag_compensation", Adder(2, 12))
    builder.Connect(ik.GetOutputPort("joint_position_reference"), add.get_input_port(0))
    builder.Connect(add.get_output_port(), parts.actuators.GetInputPort("position_reference"))
    sag = builder.AddNamedSystem("sag_offset", _SagOffsetSystem(scenario, parts.standing_q))
    if sag.HasInputPort("equilibrium"):
        builder.Connect(te.GetOutputPort("equilibrium"), sag.GetInputPort("equilibrium"))
    if sag.HasInputPort("support_weight_l"):
        builder.Connect(gait.GetOutputPort("support_weight_l"),
                        sag.GetInputPort("support_weight_l"))
    builder.Connect(sag.get_output_port(), add.get_input_port(1))
    return StabilizerParts(te, ad, at, ik, sag, parts.standing_q + _OffsetAtRest(sag), foot_sources, gait,
                           anchor, com_filter, levelling)


def MakeStabilizationDiagram(scenario: Scenario, meshcat=None, *, prebuild=None,
                             use_sampled_output_ports: bool = False):
    """The closed loop of Fig. 7: plant on the tilting platform, sensors, terrain estimator →
    equilibrium → admittance controller and attitude compensation → COM IK → SEA → plant.

    Args:
        scenario: a validated :class:`Scenario`.
        meshcat: optional Meshcat (bind it to localhost); None: no visualisation.
        prebuild: optional ``prebuild(builder, parts)`` called before ``Build()`` with the
            :class:`StabilizationParts`, to add systems (loggers, monitors' inputs) — the
            pattern of ``MakeHardwareStation``'s ``prebuild_callback``
            (RussTedrake/manipulation ``station.py``).
        use_sampled_output_ports: the plant's option (False: outputs from the current state,
            the first tick reads real forces and the loop can be linearised).

    Returns:
        A Diagram named ``stabilization`` exporting every sensor output as ``coman.<name>``,
        ``coman.joint_torque``, ``coman.push_force`` and the controller signals
        ``controller.<block>.<port>``. Call :func:`SetInitialState` on its context before
        simulating.
    """
    builder = DiagramBuilder()
    parts = AddComanOnPlatform(builder, scenario, meshcat, use_sampled_output_ports,
                               scenario.controller.support_frame == "estimate")
    stab = AddStabilizer(builder, parts, scenario)
    for name, _ in SENSOR_OUTPUTS:
        builder.ExportOutput(parts.sensor(name), f"coman.{name}")
    builder.ExportOutput(parts.actuators.GetOutputPort("joint_torque"), "coman.joint_torque")
    builder.ExportOutput(parts.pushes.GetOutputPort("push_force"), "coman.push_force")
    for block in (stab.terrain_estimator, stab.admittance, stab.attitude, stab.com_ik):
        for i in range(block.num_output_ports()):
            port = block.get_output_port(i)
            builder.ExportOutput(port, f"controller.{block.get_name()}.{port.get_name()}")
    if prebuild is not None:
        prebuild(builder, StabilizationParts(parts, stab))
    diagram = builder.Build()
    diagram.set_name("stabilization")
    return diagram


def SetInitialState(diagram, context, scenario: Scenario, standing_q=None):
    """Sets the initial state: the platform at its t = 0 pose, the robot standing on it at rest.

    The robot holds the joint references ``standing_q`` (default: for the closed loop of
    :func:`MakeStabilizationDiagram`, the references it commands at rest,
    :func:`ReferenceJointPositions`; for :func:`MakeComanOnPlatform`, the scenario's standing
    pose); it starts at the static equilibrium of its compliant joints under gravity on the
    plate (``StaticStandingState``), soles flat on the plate with Σ_B at the plate's pivot, the
    springs preloaded with the static joint torques and all velocities zero — so a still
    platform gives a still robot from the first tick.

    Returns:
        The joint references held (12, rad).
    """
    if standing_q is None:
        standing_q = StandingJointPositions(MakeComanPlant(), scenario.robot.standing)
        if diagram.HasSubsystemNamed("sag_offset"):  # the closed loop: hold what it commands
            standing_q = standing_q + _OffsetAtRest(diagram.GetSubsystemByName("sag_offset"))
    plant = diagram.GetSubsystemByName("plant")
    actuators = diagram.GetSubsystemByName("actuators")
    plant_context = plant.GetMyMutableContextFromRoot(context)
    robot = plant.GetModelInstanceByName("coman")
    platform = plant.GetModelInstanceByName("platform")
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
    actuators.SetHeldReference(actuators.GetMyMutableContextFromRoot(context), standing_q)
    SeedSensingNoise(diagram, context, scenario.sensing.seed)  # realistic sensing only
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


__all__ = ["AddComanOnPlatform", "AddStabilizer", "AdmittanceParamsOf", "ComanOnPlatformParts",
           "InitialRobotState", "MakeComanOnPlatform", "MakeStabilizationDiagram",
           "PendulumLength", "PendulumPivot", "PlantConfig", "ReferenceJointPositions",
           "SagTableSpecOf", "SetInitialState", "StabilizationParts", "StabilizerParts"]
