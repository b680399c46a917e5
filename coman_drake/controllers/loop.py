"""The stabiliser side of the closed loop while it is built, and what the builder hands back.

:class:`StabilizerLoop` is what a stabiliser's builder (and each extension's hooks) works on:
the DiagramBuilder, the scenario, the control period, the standing start, the robot's sensors and
actuators, the blocks added so far and the named signals between them (output ports by name).
An extension that adds a signal path replaces a signal with its own system's output; a block
given a strategy that declares input ports is connected from the signals of the same names.

:class:`StabilizerParts` is what the builder returns: the stabiliser's systems by name, the
joint references (12, rad) the loop commands at rest, the stabiliser's kind and the extensions
on.
"""

import dataclasses

import numpy as np


@dataclasses.dataclass
class StabilizerParts:
    """The stabiliser a builder added (``coman_drake.diagram.AddStabilizer``).

    Attributes:
        systems: its systems by name (the Fig. 7 blocks ``terrain_estimator``, ``admittance``,
            ``attitude``, ``com_ik``, the walking ``gait``, and each extension's systems).
        reference_q: the joint references (12, rad) the loop commands at rest in its initial
            state (the standing pose plus, with the sag compensation, its offset at rest).
        kind: the stabiliser's kind (``controller.kind``).
        extensions: the extensions on, by name, in the order they were applied.
    """

    systems: dict
    reference_q: np.ndarray
    kind: str = "paper"
    extensions: tuple = ()

    def __getattr__(self, name):
        # The systems by attribute (parts.admittance, parts.gait): None where absent.
        systems = self.__dict__.get("systems")
        if systems is None or name.startswith("__"):
            raise AttributeError(name)
        return systems.get(name)

    @property
    def terrain_estimator(self):
        """The terrain estimator (eqs. 14-20), or None (a stabiliser without one)."""
        return self.systems.get("terrain_estimator")

    @property
    def com_ik(self):
        """The COM inverse kinematics, or None (a stabiliser without one)."""
        return self.systems.get("com_ik")


class StabilizerLoop:
    """The stabiliser side of the loop under construction (module docstring).

    Attributes:
        builder: the DiagramBuilder.
        scenario: the validated scenario.
        period_s: the control period, s.
        coman: the robot on the platform (``diagram.ComanOnPlatformParts``: ``sensor(name)``
            gives a sensor output, ``actuators`` the SEA block).
        start: the standing start (``robot.model.StandingStart``: ``standing_q``,
            ``foot_poses``, ...).
        active: the names of the extensions on.
        admittance_params: the admittance law's parameters with the pendulum length resolved.
        joint_stiffness_Nm_per_rad: the 12 effective joint stiffnesses of the SEA, N·m/rad.
        systems: the systems added, by name.
        signals: the named signals (output ports): the sensors' outputs the stabiliser reads,
            the blocks' outputs (``equilibrium``, ``terrain_inclination``,
            ``torso_orientation``), the pattern's (``foot_pose_l``, ``support_weight_l``, ...).
    """

    def __init__(self, builder, scenario, coman, start, active, admittance_params,
                 joint_stiffness_Nm_per_rad):
        self.builder = builder
        self.scenario = scenario
        self.period_s = scenario.control_period_s
        self.coman = coman
        self.start = start
        self.active = tuple(active)
        self.admittance_params = admittance_params
        self.joint_stiffness_Nm_per_rad = tuple(joint_stiffness_Nm_per_rad)
        self.systems = {}
        self.signals = {}

    def AddSystem(self, name: str, system):
        """Adds ``system`` to the builder under ``name`` and records it."""
        if name in self.systems:
            raise ValueError(f"the stabiliser has two systems named {name!r}")
        self.systems[name] = self.builder.AddNamedSystem(name, system)
        return self.systems[name]

    def ConnectDeclaredInputs(self, system, names):
        """Connects the input ports ``names`` of ``system`` (those a strategy declared) from the
        signals of the same names.
        """
        for name in names:
            if name not in self.signals:
                raise ValueError(f"{system.get_name()}.{name}: no signal of that name in the "
                                 f"loop (known: {sorted(self.signals)})")
            self.builder.Connect(self.signals[name], system.GetInputPort(name))


__all__ = ["StabilizerLoop", "StabilizerParts"]
