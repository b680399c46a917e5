"""Builders: the robot on the tilting platform with its sensors and actuators, and the closed
loop of Fig. 7 around it. Builders only: the facts they use live with the robot
(:mod:`coman_drake.robot`), the controller (:mod:`coman_drake.stabilizer`, its extensions
:mod:`coman_drake.extensions`) and the stabilisers (:mod:`coman_drake.controllers`).

``MakeComanOnPlatform(scenario)`` returns a Diagram with the discrete MultibodyPlant (time step =
control period, SAP), COMAN free on the two-revolute tilting platform driven by the plant's own
PD-controlled actuators, the sensor block, the series-elastic actuators and the push source.
Its exported input is ``coman.position_reference`` (12, rad); its exported outputs are every sensor
output as ``coman.<name>`` plus ``coman.joint_torque``, ``coman.motor_position`` and
``coman.push_force``.

``MakeStabilizationDiagram(scenario, meshcat=None, *, prebuild=None)`` closes the loop with the
stabiliser ``controller.kind`` names (:func:`AddStabilizer`); ``prebuild(builder, parts)`` adds
systems (loggers, monitors' inputs) before ``Build()``, so the experiments, the analysis, the
sweeps and the notebooks build one loop and start it from one initial state
(:func:`SetInitialState`). One start: the scenario is validated once, and the standing posture
and the initial state computed once, per build.
"""

import copy
import dataclasses
import weakref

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
from pydrake.systems.primitives import Demultiplexer, MatrixGain, RandomSource

from coman_drake.controllers import CheckController, ResolveKind, StabilizerParts
from coman_drake.robot.disturbances import PendulumCatcher, PushDisturbance
from coman_drake.robot.model import (
    SOLE_X_RANGE_M,
    SOLE_Y_RANGE_M,
    AddComan,
    LegJoints,
    MakeComanPlant,
    ModelParser,
    ModelUrl,
    StandingStartOf,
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


def PendulumPivot(scenario: Scenario, X_WWaist=None) -> RigidTransform:
    """Pose in W of the impact pendulum's pivot: placed so that the bob (radius 0.05 m, on a
    0.75 m rod) touches the front face of the pelvis (``waist_front`` collision box) when the
    pendulum is at ``impact_deg`` from the vertical, with the waist at ``X_WWaist`` (default:
    its initial pose standing on the scenario's plate, :func:`InitialRobotState`).
    """
    length_m, radius_m = 0.75, 0.05  # urdf/impact_pendulum.urdf
    front_x_m, front_z_m = 0.07, 0.05  # waist_front box face and centre height, waist frame
    if X_WWaist is None:
        start = StandingStartOf(scenario.robot.standing, scenario.robot.model)
        X_WWaist = InitialRobotState(scenario, start.standing_q)[1]
    p_face = X_WWaist @ np.array([front_x_m, 0.0, front_z_m])
    a = np.radians(scenario.pendulum.impact_deg)
    # θ < 0 puts the bob on the +x side: bob centre = pivot + (L sin|θ|, 0, −L cos θ).
    pivot = p_face + np.array([radius_m - length_m * np.sin(a), 0.0, length_m * np.cos(a)])
    return RigidTransform(pivot)


def _add_pendulum(plant, scene_graph, robot, scenario, X_WWaist):
    """Adds the impact pendulum (welded pivot, catching actuator, contact materials)."""
    (pendulum,) = ModelParser(plant).AddModels(url=ModelUrl("impact_pendulum.urdf"))
    plant.RenameModelInstance(pendulum, "pendulum")
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName("pendulum_pivot", pendulum),
                     PendulumPivot(scenario, X_WWaist))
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
                       support_from_estimate: bool = False,
                       imu_latency=None) -> ComanOnPlatformParts:
    """Adds plant + scene graph, platform source, pushes, sensors and SEA to ``builder``.

    Args:
        builder: the DiagramBuilder.
        scenario: a validated :class:`Scenario` (checked by the caller: a builder that calls
            this one validates it once).
        meshcat: optional Meshcat instance for visualisation (``None``: none).
        use_sampled_output_ports: the plant's sampled-output-port option (False: outputs are
            computed from the current state, so the first tick already reads real forces and the
            diagram can be linearised).
        support_from_estimate: the sensors orient Σ_B by their ``support_inclination`` input
            (connected by the stabiliser to the terrain estimate).
        imu_latency: the sensors' IMU latency compensation (a strategy; None: none).
    """
    start = StandingStartOf(scenario.robot.standing, scenario.robot.model)
    standing_q = start.standing_q
    # The robot standing on the plate with its standing references (the pushes' points of
    # application and the pendulum's pivot are placed on it).
    X_WWaist0 = InitialRobotState(scenario, standing_q)[1]
    plant, scene_graph = AddMultibodyPlant(PlantConfig(scenario, use_sampled_output_ports),
                                           builder)
    plant.set_name("plant")
    robot = AddComan(plant, "coman", scenario.robot.mass_scale, scenario.robot.model,
                     scenario.robot.arm_servo)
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
        pendulum = _add_pendulum(plant, scene_graph, robot, scenario, X_WWaist0)
    plant.Finalize()

    period = scenario.control_period_s
    source = builder.AddNamedSystem("platform_motion", PlatformMotionSource(scenario.platform))
    builder.Connect(source.get_output_port(), plant.get_desired_state_input_port(platform))

    waist = plant.GetBodyByName("waist", robot)
    com_in_waist = start.com_in_waist_m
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
        imu_latency=imu_latency if realistic else None))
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
    # The springs act on the true deflection and the stiff servos close their loops on their
    # own motor encoders: the actuators read the plant's joint state through a C++ selector,
    # not the link encoders the controller reads (with ideal sensing the two are equal, and
    # with realistic sensing those are corrupted). The SEA's torque, which the plant's step
    # evaluates, then waits on no Python sensor output.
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
                                pushes, np.array(standing_q), visualizer, sensor_outputs=sensor_outputs)




def MakeComanOnPlatform(scenario: Scenario, meshcat=None, use_sampled_output_ports=False):
    """The robot on the platform with sensors and SEA; the joint references are an input.

    Returns:
        A Diagram named ``coman_on_platform`` with input ``coman.position_reference`` (12, rad)
        and outputs ``coman.<sensor output>``, ``coman.joint_torque``, ``coman.motor_position``,
        ``coman.push_force``. Use :func:`SetInitialState` on its context before simulating.
    """
    scenario.validate()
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
class StabilizationParts:
    """What :func:`MakeStabilizationDiagram` hands its ``prebuild`` hook: the plant side and the
    stabiliser side of the loop, before ``Build()``.
    """

    coman: ComanOnPlatformParts
    stabilizer: StabilizerParts

    def systems(self) -> dict:
        """Every named system of the loop that a caller may log from: name → system."""
        c = self.coman
        named = {"plant": c.plant, "sensors": c.sensors, "actuators": c.actuators,
                 "pushes": c.pushes, "platform_motion": c.platform_source}
        named.update(self.stabilizer.systems)
        return named


@dataclasses.dataclass
class BuildRecord:
    """What a build computed once and :func:`SetInitialState` reads again: the standing start,
    the references the loop commands at rest, the stabiliser's parts.
    """

    start: object
    reference_q: np.ndarray
    stabilizer: StabilizerParts = None
    #: The scenario built, and its initial robot state (``InitialRobotState`` at reference_q).
    scenario: Scenario = None
    initial_state: tuple = None


#: The builds of :func:`MakeStabilizationDiagram`, by diagram (entries go with their diagram).
_BUILDS = weakref.WeakKeyDictionary()


def AddStabilizer(builder: DiagramBuilder, parts: ComanOnPlatformParts,
                  scenario: Scenario) -> StabilizerParts:
    """Adds the stabiliser ``controller.kind`` names between the sensors and the actuators of
    ``parts`` (``coman_drake.controllers``; ``paper``: the Fig. 7 controller with the
    extensions ``controller.extensions`` names).

    Returns:
        The :class:`~coman_drake.controllers.StabilizerParts`, with the joint references the
        loop commands at rest.
    """
    CheckController(scenario)
    kind = ResolveKind(scenario.controller.kind)
    return kind.Add(builder, parts, scenario, StandingStartOf(scenario.robot.standing, scenario.robot.model))


def MakeStabilizationDiagram(scenario: Scenario, meshcat=None, *, prebuild=None,
                             use_sampled_output_ports: bool = False):
    """The closed loop of Fig. 7: plant on the tilting platform, sensors, the stabiliser
    (terrain estimator → equilibrium → admittance controller and attitude compensation → COM IK,
    with the extensions on) → SEA → plant.

    Args:
        scenario: the scenario (validated here, once).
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
        ``controller.<block>.<port>`` of the Fig. 7 blocks. Call :func:`SetInitialState` on its
        context before simulating.
    """
    scenario.validate()
    CheckController(scenario)
    kind = ResolveKind(scenario.controller.kind)
    builder = DiagramBuilder()
    parts = AddComanOnPlatform(builder, scenario, meshcat, use_sampled_output_ports,
                               **kind.SensorOptions(scenario))
    start = StandingStartOf(scenario.robot.standing, scenario.robot.model)
    stab = kind.Add(builder, parts, scenario, start)
    for name, _ in SENSOR_OUTPUTS:
        builder.ExportOutput(parts.sensor(name), f"coman.{name}")
    builder.ExportOutput(parts.actuators.GetOutputPort("joint_torque"), "coman.joint_torque")
    builder.ExportOutput(parts.pushes.GetOutputPort("push_force"), "coman.push_force")
    for name in kind.EXPORTED_BLOCKS:
        block = stab.systems.get(name)
        if block is None:
            raise ValueError(f"stabiliser {scenario.controller.kind!r}: its diagnostics name the "
                             f"system {name!r}, which it did not add (added: "
                             f"{sorted(stab.systems)})")
        for i in range(block.num_output_ports()):
            port = block.get_output_port(i)
            builder.ExportOutput(port, f"controller.{block.get_name()}.{port.get_name()}")
    if prebuild is not None:
        prebuild(builder, StabilizationParts(parts, stab))
    diagram = builder.Build()
    diagram.set_name("stabilization")
    reference_q = np.array(stab.reference_q)
    _BUILDS[diagram] = BuildRecord(start, reference_q, stab, copy.deepcopy(scenario),
                                   InitialRobotState(scenario, reference_q))
    return diagram


def ReferenceJointPositions(scenario: Scenario) -> np.ndarray:
    """The joint references (12, rad) the closed loop of ``scenario`` commands at rest on its
    initial plate: the standing pose (``robot.standing``) plus the extensions' offsets at rest
    (the sag compensation's at q0 = 0). Builds the loop to read them.
    """
    return _BUILDS[MakeStabilizationDiagram(scenario)].reference_q.copy()


def SetInitialState(diagram, context, scenario: Scenario, standing_q=None):
    """Sets the initial state: the platform at its t = 0 pose, the robot standing on it at rest.

    The robot holds the joint references ``standing_q`` (default: for the closed loop of
    :func:`MakeStabilizationDiagram`, the references it commands at rest, recorded by that
    build; for :func:`MakeComanOnPlatform`, the scenario's standing pose); it starts at the
    static equilibrium of its compliant joints under gravity on the plate
    (``StaticStandingState``), soles flat on the plate with Σ_B at the plate's pivot, the springs
    preloaded with the static joint torques and all velocities zero — so a still platform gives a
    still robot from the first tick.

    Returns:
        The joint references held (12, rad).
    """
    record = _BUILDS.get(diagram)
    if record is not None and standing_q is None and record.scenario == scenario:
        standing_q, initial = record.reference_q, record.initial_state  # computed at the build
    else:
        if standing_q is None:
            standing_q = (record.reference_q if record is not None
                          else StandingStartOf(scenario.robot.standing, scenario.robot.model).standing_q)
        initial = InitialRobotState(scenario, standing_q)
    standing_q = np.array(standing_q, dtype=float)
    plant = diagram.GetSubsystemByName("plant")
    actuators = diagram.GetSubsystemByName("actuators")
    plant_context = plant.GetMyMutableContextFromRoot(context)
    robot = plant.GetModelInstanceByName("coman")
    platform = plant.GetModelInstanceByName("platform")
    q, X_WWaist, tau, x0 = initial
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
                                           g_B, plant=MakeComanPlant(model=scenario.robot.model))
    if scenario.contact.model == "point":
        # Start with the sole spheres compressed by their static share of the weight (8 spheres),
        # so the first contact step already carries the robot.
        mass_kg = StandingStartOf(scenario.robot.standing, scenario.robot.model).mass_kg
        depth_m = mass_kg * 9.81 / (8 * scenario.contact.point_stiffness_N_per_m)
        X_BWaist = RigidTransform([0.0, 0.0, -depth_m]) @ X_BWaist
    return q, X_WP @ X_BWaist, tau, x0


def PendulumLength(scenario: Scenario, standing_q=None) -> float:
    """The pendulum length l (m) of a scenario's admittance law.

    ``controller.admittance.length_m``, or when that is None the model's COM height above Σ_B
    in the scenario's standing pose (``StandingComHeight``), so that the law's COM reference at
    rest (eq. 25 at θ_d = 0) is where the standing robot's COM is. (``standing_q`` is accepted
    for compatibility; the pose is ``robot.standing``.)
    """
    start = StandingStartOf(scenario.robot.standing, scenario.robot.model)
    return start.PendulumLength(scenario.controller.admittance.length_m)


def AdmittanceParamsOf(scenario: Scenario, standing_q=None):
    """The scenario's admittance parameters with the pendulum length resolved
    (:func:`PendulumLength`): what the closed loop's ``AdmittanceController`` is built with.
    """
    start = StandingStartOf(scenario.robot.standing, scenario.robot.model)
    return dataclasses.replace(scenario.controller.admittance,
                               length_m=PendulumLength(scenario),
                               mass_kg=start.PendulumMass(scenario.controller.admittance.mass_kg))


__all__ = ["AddComanOnPlatform", "AddStabilizer", "AdmittanceParamsOf", "BuildRecord",
           "ComanOnPlatformParts", "InitialRobotState", "MakeComanOnPlatform",
           "MakeStabilizationDiagram", "PendulumLength", "PendulumPivot", "PlantConfig",
           "ReferenceJointPositions", "SetInitialState", "StabilizationParts", "StabilizerParts"]
