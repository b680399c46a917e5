"""The stabiliser interface: what a stabiliser reads, what it writes, and how one is built.

A stabiliser is a sub-diagram between the robot's sensors and its series-elastic actuators,
selected by ``controller.kind``. Write one by subclassing :class:`Stabilizer`:

.. code-block:: python

    @dataclasses.dataclass
    class AnkleParams(Config):
        gain_per_s: float = Field(2.0, "1/s", "(0, 50]")

    class AnkleStrategy(Stabilizer):
        NAME = "ankle_strategy"
        Params = AnkleParams

        def Build(self, loop, params):
            ankle = loop.AddSystem("ankle", MyAnkleBlock(params, loop.period_s,
                                                        loop.start.standing_q))
            loop.builder.Connect(loop.Sensor("imu_rpy"), ankle.GetInputPort("imu_rpy"))
            return ankle.GetOutputPort("joint_position_reference")

and select it in a scenario by its import path, ``controller.kind: mypkg.stabilizers:AnkleStrategy``
with ``controller.params: {gain_per_s: 1.5}`` (or ``--controller mypkg.stabilizers:AnkleStrategy``
on any runner). The path is imported where the diagram is built, so the Dask workers of a sweep
find it as long as the module is importable there (installed, or on the path the workers inherit).

**The port contract.**

- Reads: the robot's sensor outputs (``robot.sensors.ComanSensors``, by name through
  :meth:`StabilizerBuild.Sensor`): ``imu_rpy`` (3, rad: the waist's roll, pitch, yaw in W),
  ``imu_angular_velocity`` (3, rad/s, waist frame), ``joint_state`` (24: the 12 encoder angles,
  rad, then their rates, rad/s, in ``LEG_JOINT_NAMES`` order), each foot's
  ``foot_orientation_*`` (quaternion [w, x, y, z] of the sole in the waist frame),
  ``sole_position_*`` (m, waist frame), ``cop_*`` (2, m, sole frame), ``force_z_*`` (1, N, along
  the sole normal), ``wrench_*`` (6, [τ, f] N·m and N at the F/T sensor, in Σ_B),
  ``sensor_position_*`` (3, m, Σ_B), ``support_pose_in_waist`` (7, Σ_B in the waist frame) and
  ``com_B`` (3, m, the model's COM from the encoders, in Σ_B). The ground truth (``true_*``) is
  for metrics only and refused here. Frames as in DESIGN.md §2. Under the ``coman`` sensing
  preset these are the corrupted readings.
- Writes: one output port of 12 joint position references, rad, in ``LEG_JOINT_NAMES`` order
  (the SEA block's ``position_reference``), returned by :meth:`Stabilizer.Build`.
- Logs: the outputs :attr:`Stabilizer.DIAGNOSTICS` names, when the stabiliser has them; the
  runners log them beside the sensors and the metrics use those they know
  (``terrain_inclination``, 2 rad, for the estimate's error; ``ik_residual`` for the IK's).
- Runs at the control period: each block a LeafSystem with a periodic discrete update at
  ``loop.period_s`` (DESIGN.md §3).

Building blocks any stabiliser may reuse: the paper's COM inverse kinematics
(:meth:`StabilizerBuild.AddComIk`) and attitude compensation
(``coman_drake.stabilizer.attitude_compensation``), and the filters (``stabilizer.filters``).
"""

import dataclasses

import numpy as np
from pydrake.systems.primitives import ConstantVectorSource

from coman_drake._internal.config import Config
from coman_drake.controllers.loop import StabilizerParts
from coman_drake.robot.model import MakeComanPlant
from coman_drake.robot.sensor_ports import SENSOR_OUTPUTS, TRUTH_OUTPUTS
from coman_drake.robot.series_elastic_actuators import JointStiffness
from coman_drake.stabilizer.com_inverse_kinematics import ComInverseKinematics

#: The sensor outputs a stabiliser may read (every ``ComanSensors`` output but the truth).
READABLE_SENSORS = tuple(name for name, _ in SENSOR_OUTPUTS if name not in TRUTH_OUTPUTS)
#: The joint references' size: the 12 leg joints.
NUM_JOINTS = 12


class StabilizerBuild:
    """What :meth:`Stabilizer.Build` works with while the stabiliser is added.

    Attributes:
        builder: the DiagramBuilder.
        scenario: the validated scenario.
        period_s: the control period, s (every block's discrete update).
        coman: the robot on the platform (``diagram.ComanOnPlatformParts``).
        start: the standing start (``robot.model.StandingStart``: ``standing_q`` (12, rad),
            ``foot_poses`` (2, 7: the soles in Σ_B), ``com_height_m``, ...).
        joint_stiffness_Nm_per_rad: the 12 effective joint stiffnesses of the SEA, N·m/rad.
        systems: the systems added, by name.
    """

    def __init__(self, builder, scenario, coman, start):
        self.builder = builder
        self.scenario = scenario
        self.period_s = scenario.control_period_s
        self.coman = coman
        self.start = start
        self.joint_stiffness_Nm_per_rad = tuple(JointStiffness(scenario.robot.actuators))
        self.systems = {}

    def Sensor(self, name: str):
        """The output port of sensor output ``name`` (one of :data:`READABLE_SENSORS`)."""
        if name not in READABLE_SENSORS:
            raise ValueError(f"sensor output {name!r}: a stabiliser reads one of "
                             f"{list(READABLE_SENSORS)} (the ground truth is for metrics only)")
        return self.coman.sensor(name)

    def AddSystem(self, name: str, system):
        """Adds ``system`` to the builder under ``name`` and records it."""
        if name in self.systems:
            raise ValueError(f"the stabiliser has two systems named {name!r}")
        self.systems[name] = self.builder.AddNamedSystem(name, system)
        return self.systems[name]

    def AddComIk(self, com_position, torso_orientation=None, foot_poses=None, params=None):
        """Adds the paper's COM inverse kinematics (``com_ik``) and connects its targets.

        Args:
            com_position: output port of the COM target (3, m, in Σ_B).
            torso_orientation: output port of the torso's target orientation (quaternion
                [w, x, y, z], relative to Σ_B); default upright (the identity).
            foot_poses: output ports of the sole targets (7 each, in Σ_B), [left, right];
                default the standing feet (``start.foot_poses``).
            params: ``ComInverseKinematicsParams``; default the scenario's ``controller.ik``.

        Returns:
            The system; its ``joint_position_reference`` is the 12 references (rad).
        """
        ik = self.AddSystem("com_ik", ComInverseKinematics(
            MakeComanPlant(model=self.start.model), self.period_s, params or self.scenario.controller.ik))
        connect = self.builder.Connect
        if torso_orientation is None:
            torso_orientation = self.AddSystem("upright_torso", ConstantVectorSource(
                np.array([1.0, 0.0, 0.0, 0.0]))).get_output_port()
        connect(torso_orientation, ik.GetInputPort("torso_orientation"))
        connect(com_position, ik.GetInputPort("com_position"))
        for k, side in enumerate("lr"):
            port = None if foot_poses is None else foot_poses[k]
            if port is None:
                port = self.AddSystem(f"foot_pose_{side}", ConstantVectorSource(
                    np.asarray(self.start.foot_poses[k], dtype=float))).get_output_port()
            connect(port, ik.GetInputPort(f"foot_pose_{side}"))
        return ik


class Stabilizer:
    """A stabiliser kind (module docstring: the port contract).

    Class attributes:
        NAME: the kind's name (``controller.kind`` of this package's kinds; metrics name it).
        Params: the dataclass of its parameters (``controller.params`` is given to it as keyword
            arguments and validated with the prefix ``controller.params``), or None.
        DIAGNOSTICS: ``(system name, output port name)`` of the outputs the runners log (each
            logged under its port name).
        WALKS: whether it walks with ``walking.enabled`` (it reads the gait's plan); a kind
            that does not is refused for a walking scenario before anything is built.
        WHY_NOT_WALKING: the reason given then.
    """

    NAME = None
    Params = None
    DIAGNOSTICS = ()
    WALKS = False
    WHY_NOT_WALKING = "it does not read the walking pattern's plan"

    def MakeParams(self, mapping: dict, prefix: str = "controller.params"):
        """The validated parameters from ``mapping``; a ValueError names ``prefix.<field>``."""
        mapping = dict(mapping or {})
        if self.Params is None:
            if mapping:
                raise ValueError(f"{prefix} = {mapping!r}: the stabiliser {self.NAME!r} takes "
                                 "no parameters")
            return None
        names = {f.name for f in dataclasses.fields(self.Params) if f.init}
        unknown = sorted(set(mapping) - names)
        if unknown:
            raise ValueError(f"{prefix}.{unknown[0]}: unknown parameter of {self.NAME!r} "
                             f"(accepted: {', '.join(sorted(names))})")
        try:
            params = self.Params(**mapping)  # a Config checks itself, named by its class
        except (TypeError, ValueError) as e:
            message = str(e)
            own = f"{self.Params.__name__}."
            raise ValueError(f"{prefix}.{message[len(own):]}" if message.startswith(own)
                             else f"{prefix}: {message}") from None
        if isinstance(params, Config):
            params.validate(prefix)  # the fields by their paths under controller.params
        elif callable(getattr(params, "validate", None)):
            params.validate()  # a dataclass with checks of its own
        return params

    def SensorOptions(self, scenario) -> dict:
        """Keyword arguments for the sensors (``ComanSensors``): default none (Σ_B oriented by
        the mean sole normal, as ``controller.support_frame: feet``).
        """
        return {"support_from_estimate": False}

    def Build(self, loop: StabilizerBuild, params):
        """Adds the stabiliser's systems through ``loop``; returns the output port of its 12
        joint position references (rad). Subclasses implement it.
        """
        raise NotImplementedError(f"{type(self).__name__}.Build")

    def ReferenceAtRest(self, loop: StabilizerBuild, params) -> np.ndarray:
        """The 12 references (rad) the stabiliser commands at rest in its initial state (the
        initial SEA state is set from them): default the standing pose.
        """
        return np.asarray(loop.start.standing_q, dtype=float)

    def Add(self, builder, coman, scenario, start) -> StabilizerParts:
        """Adds the stabiliser between ``coman``'s sensors and actuators (what the builders
        call; the kinds of this package may override it).
        """
        params = self.MakeParams(scenario.controller.params)
        loop = StabilizerBuild(builder, scenario, coman, start)
        references = self.Build(loop, params)
        if references is None or references.size() != NUM_JOINTS:
            raise ValueError(f"stabiliser {self.NAME!r}: Build must return an output port of "
                             f"{NUM_JOINTS} joint references, got "
                             f"{None if references is None else references.size()}")
        builder.Connect(references, coman.actuators.GetInputPort("position_reference"))
        return StabilizerParts(loop.systems, self.ReferenceAtRest(loop, params),
                               scenario.controller.kind, ())

    @property
    def EXPORTED_BLOCKS(self) -> tuple:
        """The systems whose outputs the closed loop exports (those of :attr:`DIAGNOSTICS`)."""
        return tuple(dict.fromkeys(system for system, _ in self.DIAGNOSTICS))


__all__ = ["NUM_JOINTS", "READABLE_SENSORS", "Stabilizer", "StabilizerBuild"]
