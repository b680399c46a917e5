"""The paper's stabiliser (Li et al. 2016, Fig. 7) as a sub-diagram: kind ``paper``.

Sensors → TerrainEstimator (eqs. 14-20) → equilibrium q0 and inclination α → AdmittanceController
(eqs. 5, 10-13, 24, 25) and AttitudeCompensation (eqs. 21-23) → ComInverseKinematics (with the
standing foot poses, or the walking pattern's, §3.5) → the SEA's position references. Every block
runs at the scenario's control period.

The extensions the scenario names (``controller.extensions``) act at the points
:class:`~coman_drake.extensions.base.Extension` defines, in the registry's order: strategies the
blocks are given, and systems on the named signals of the loop. With no extension (``--paper-only``)
this module wires exactly the blocks above.
"""

import dataclasses

import numpy as np
from pydrake.systems.primitives import Adder, ConstantVectorSource

from coman_drake.controllers.interface import Stabilizer
from coman_drake.controllers.loop import StabilizerLoop, StabilizerParts
from coman_drake.extensions import EXTENSIONS
from coman_drake.robot.model import MakeComanPlant
from coman_drake.robot.series_elastic_actuators import JointStiffness
from coman_drake.stabilizer.admittance_controller import AdmittanceController
from coman_drake.stabilizer.attitude_compensation import AttitudeCompensation
from coman_drake.stabilizer.com_inverse_kinematics import ComInverseKinematics
from coman_drake.stabilizer.gait import WalkInPlacePattern
from coman_drake.stabilizer.terrain_estimator import TerrainEstimator

#: The sensor outputs the paper's stabiliser reads (the ``ComanSensors`` ports).
SENSOR_READS = ("imu_rpy", "foot_orientation_l", "foot_orientation_r", "sole_position_l",
                "sole_position_r", "cop_l", "cop_r", "force_z_l", "force_z_r", "wrench_l",
                "wrench_r", "sensor_position_l", "sensor_position_r", "com_B")
#: The terrain estimator's own inputs (eqs. 14-18), by the sensor output of the same name.
TERRAIN_INPUTS = ("imu_rpy", "foot_orientation_l", "foot_orientation_r", "cop_l", "cop_r",
                  "force_z_l", "force_z_r")
#: The walking pattern's outputs the loop and its extensions read.
GAIT_SIGNALS = ("foot_pose_l", "foot_pose_r", "support_phase", "support_weight_l",
                "swing_weights", "equilibrium_offset")


def Extensions(scenario) -> list:
    """The extension objects the scenario names, in the registry's order, with their settings."""
    ctrl = scenario.controller
    return [EXTENSIONS[name](getattr(ctrl, name) if EXTENSIONS[name].SETTINGS else None)
            for name in ctrl.ActiveExtensions()]


def SensorOptions(scenario) -> dict:
    """Keyword arguments for the sensors the stabiliser reads: Σ_B oriented by the estimate
    (``controller.support_frame``) and the extensions' sensor strategies.
    """
    options = {"support_from_estimate": scenario.controller.support_frame == "estimate"}
    for extension in Extensions(scenario):
        options.update(extension.SensorStrategies(scenario))
    return options


def _Strategies(extensions, hook, loop) -> dict:
    """The keyword arguments every extension's ``hook`` gives (none may give one twice)."""
    strategies = {}
    for extension in extensions:
        for key, value in getattr(extension, hook)(loop).items():
            if key in strategies:
                raise ValueError(f"two extensions give the {key!r} strategy")
            strategies[key] = value
    return strategies


def _AddPattern(loop, extensions):
    """The walking pattern (§3.5), or the constant standing foot poses of the COM IK."""
    if not loop.scenario.walking.enabled:
        for k, side in enumerate("lr"):
            source = loop.AddSystem(f"foot_pose_{side}",
                                    ConstantVectorSource(loop.start.foot_poses[k]))
            loop.signals[f"foot_pose_{side}"] = source.get_output_port()
        return None
    gait = loop.AddSystem("gait", WalkInPlacePattern(
        loop.scenario.walking.pattern, loop.period_s, loop.start.foot_poses,
        loop.admittance_params.length_m, **_Strategies(extensions, "GaitStrategies", loop)))
    for name in GAIT_SIGNALS:
        loop.signals[name] = gait.GetOutputPort(name)
    return gait


def _AddTerrainEstimator(loop, extensions):
    """The terrain estimator (eqs. 14-20), reading the sensors; Σ_B from its estimate."""
    te = loop.AddSystem("terrain_estimator", TerrainEstimator(
        loop.scenario.controller.terrain, loop.period_s,
        **_Strategies(extensions, "TerrainStrategies", loop)))
    for name in TERRAIN_INPUTS:
        loop.builder.Connect(loop.signals[name], te.GetInputPort(name))
    loop.ConnectDeclaredInputs(te, [name for name, _ in te.strategy_inputs()])
    if loop.scenario.controller.support_frame == "estimate":
        loop.builder.Connect(te.GetOutputPort("terrain_inclination"),
                             loop.coman.sensors.GetInputPort("support_inclination"))
    loop.signals["equilibrium"] = te.GetOutputPort("equilibrium")
    loop.signals["terrain_inclination"] = te.GetOutputPort("terrain_inclination")
    return te


def _AddAdmittance(loop, extensions, gait):
    """The admittance controller (eqs. 5, 10-13, 24, 25). While walking, the pattern's COM
    sway enters as an offset of its equilibrium (§3.5: the admittance COM superimposed on the
    pattern's), so its spring-damper acts about the pattern.
    """
    params = loop.admittance_params
    ad = loop.AddSystem("admittance", AdmittanceController(
        params, loop.period_s, **_Strategies(extensions, "AdmittanceStrategies", loop)))
    connect = loop.builder.Connect
    connect(loop.signals["terrain_inclination"], ad.GetInputPort("terrain_inclination"))
    if gait is None:
        connect(loop.signals["equilibrium"], ad.GetInputPort("equilibrium"))
    else:
        q0 = loop.AddSystem("walking_equilibrium", Adder(2, 2))
        connect(loop.signals["equilibrium"], q0.get_input_port(0))
        connect(loop.signals["equilibrium_offset"], q0.get_input_port(1))
        connect(q0.get_output_port(), ad.GetInputPort("equilibrium"))
    for name in ("wrench_l", "wrench_r", "sensor_position_l", "sensor_position_r"):
        connect(loop.signals[name], ad.GetInputPort(name))
    if params.reads_measured_com():
        connect(loop.signals["com_B"], ad.GetInputPort("com_measured"))
    loop.ConnectDeclaredInputs(ad, [name for name, _ in ad.strategy_inputs()])
    return ad


def _AddReferences(loop, extensions):
    """The COM IK's joint references, plus the extensions' offsets, to the SEA; returns the
    references commanded at rest.
    """
    ik = loop.systems["com_ik"]
    references = ik.GetOutputPort("joint_position_reference")
    at_rest = np.asarray(loop.start.standing_q, dtype=float)
    offsets = []
    for extension in extensions:
        port = extension.OffsetReferences(loop)
        if port is not None:
            offsets.append(port)
            at_rest = at_rest + extension.OffsetAtRest(port.get_system())
    if offsets:
        add = loop.AddSystem("reference_offsets", Adder(1 + len(offsets), 12))
        for i, port in enumerate([references] + offsets):
            loop.builder.Connect(port, add.get_input_port(i))
        references = add.get_output_port()
    loop.builder.Connect(references, loop.coman.actuators.GetInputPort("position_reference"))
    return at_rest


def AddPaperStabilizer(builder, coman, scenario, start) -> StabilizerParts:
    """Adds the Fig. 7 controller between the sensors and the actuators of ``coman``.

    Args:
        builder: the DiagramBuilder.
        coman: the robot on the platform (``diagram.ComanOnPlatformParts``).
        scenario: the validated scenario.
        start: the standing start (``robot.model.StandingStart``).

    Returns:
        The :class:`StabilizerParts`, with the joint references the loop commands at rest.
    """
    ctrl = scenario.controller
    extensions = Extensions(scenario)
    admittance = dataclasses.replace(
        ctrl.admittance, length_m=start.PendulumLength(ctrl.admittance.length_m),
        mass_kg=start.PendulumMass(ctrl.admittance.mass_kg))
    loop = StabilizerLoop(builder, scenario, coman, start, [e.NAME for e in extensions],
                          admittance, JointStiffness(scenario.robot.actuators))
    for name in SENSOR_READS:
        loop.signals[name] = coman.sensor(name)
    gait = _AddPattern(loop, extensions)
    te = _AddTerrainEstimator(loop, extensions)
    for extension in extensions:
        extension.ConditionMeasurements(loop)
    _AddAdmittance(loop, extensions, gait)
    at = loop.AddSystem("attitude", AttitudeCompensation(loop.period_s))
    builder.Connect(te.GetOutputPort("equilibrium"), at.GetInputPort("equilibrium"))
    loop.signals["torso_orientation"] = at.GetOutputPort("torso_orientation")
    for extension in extensions:
        extension.CommandTorso(loop)
    for extension in extensions:
        extension.CommandFeet(loop)
    ik = loop.AddSystem("com_ik", ComInverseKinematics(MakeComanPlant(model=start.model), loop.period_s,
                                                       ctrl.ik))
    builder.Connect(loop.signals["torso_orientation"], ik.GetInputPort("torso_orientation"))
    builder.Connect(loop.systems["admittance"].GetOutputPort("com_position"),
                    ik.GetInputPort("com_position"))
    for side in ("l", "r"):
        builder.Connect(loop.signals[f"foot_pose_{side}"], ik.GetInputPort(f"foot_pose_{side}"))
    reference_q = _AddReferences(loop, extensions)
    return StabilizerParts(loop.systems, reference_q, "paper", loop.active)


class PaperStabilizer(Stabilizer):
    """The kind ``paper``: Li et al. 2016, Fig. 7, with the extensions the scenario names (its
    parameters are the scenario's ``controller`` sections, not ``controller.params``).
    """

    NAME = "paper"
    WALKS = True
    #: The blocks' outputs the runners log (estimates, the law's internals, the IK's residual).
    DIAGNOSTICS = (
        ("terrain_estimator", "terrain_inclination"),
        ("terrain_estimator", "terrain_inclination_raw"), ("terrain_estimator", "equilibrium"),
        ("terrain_estimator", "foot_inclination_l"), ("terrain_estimator", "foot_inclination_r"),
        ("terrain_estimator", "foot_valid"), ("admittance", "pendulum_angle"),
        ("admittance", "com_position"), ("admittance", "resultant_torque"),
        ("com_ik", "ik_residual"), ("com_ik", "ik_status"))

    def SensorOptions(self, scenario) -> dict:
        """See :func:`SensorOptions`."""
        return SensorOptions(scenario)

    def Add(self, builder, coman, scenario, start) -> StabilizerParts:
        """See :func:`AddPaperStabilizer`."""
        return AddPaperStabilizer(builder, coman, scenario, start)

    @property
    def EXPORTED_BLOCKS(self) -> tuple:
        """The Fig. 7 blocks whose outputs the closed loop exports."""
        return ("terrain_estimator", "admittance", "attitude", "com_ik")


__all__ = ["AddPaperStabilizer", "Extensions", "GAIT_SIGNALS", "PaperStabilizer", "SENSOR_READS",
           "SensorOptions", "TERRAIN_INPUTS"]
