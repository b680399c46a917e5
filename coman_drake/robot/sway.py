"""The body sway angle of the COMTEST benchmark: the tilt, from the gravity vertical, of the line
from the midpoint of the two ankle joints to the whole-body COM (comtest_facts.md; DESIGN.md §9).

Two readings of it, side by side, so that the benchmark's ground truth and what a robot could
report from its own sensors can be compared:

- **true**: from the simulated ground truth (``ComanSensors``'s ``true_com_W`` and the true sole
  poses in W);
- **estimated**: as the robot itself would compute it — the waist attitude from its IMU
  (``imu_rpy``), the COM and the soles in the waist frame from its encoders and the model
  (``com_B`` with ``support_pose_in_waist``, ``sole_position_*``, ``foot_orientation_*``). Under
  realistic sensing these are the corrupted readings the controller gets.

Each is two angles, deg: about x (in the y–z plane, positive in the sense of a positive platform
roll: the COM towards −y) and about y (in the x–z plane, positive in the sense of a positive
platform pitch: the COM towards +x). A body that stays aligned with a tilting plate has a sway
equal to the plate's tilt; one that stays upright in space has none.
"""

import math

import numpy as np
from pydrake.math import atan2, cos, sin
from pydrake.systems.framework import LeafSystem_
from pydrake.systems.scalar_conversion import TemplateSystem

from coman_drake._internal.scalar_math import _QuaternionToRotation
from coman_drake._internal.systems import ReadInput

#: (name, size) of the inputs, in order: the truth, then what the estimate reads.
TRUTH_INPUTS = (("true_com_W", 3), ("true_sole_pose_l_W", 7), ("true_sole_pose_r_W", 7))
ESTIMATE_INPUTS = (("imu_rpy", 3), ("support_pose_in_waist", 7), ("com_B", 3),
                   ("sole_position_l", 3), ("sole_position_r", 3), ("foot_orientation_l", 4),
                   ("foot_orientation_r", 4))
_DEG = 180.0 / math.pi


def AnkleInSole(plant, robot_instance) -> list:
    """The ankle joint (``LAnkSag``/``RAnkSag``, whose axis meets ``*AnkLat``'s) in each sole
    frame, m: [left, right], each a 3-list. The foot link and its sole plate are welded, so the
    offset is constant; computed on ``plant``'s default context.
    """
    context = plant.CreateDefaultContext()
    out = []
    for side, body in (("l", "LFoot"), ("r", "RFoot")):
        sole = plant.GetFrameByName(f"{side}_sole", robot_instance)
        ankle = plant.GetBodyByName(body, robot_instance).body_frame()
        out.append([float(v) for v in ankle.CalcPose(context, sole).translation()])
    return out


def SwayFromVector(d) -> list:
    """The two sway angles, deg, of the ankle-to-COM vector ``d`` expressed in W:
    [about x = atan2(−d_y, d_z), about y = atan2(d_x, d_z)].
    """
    return [atan2(-d[1], d[2]) * _DEG, atan2(d[0], d[2]) * _DEG]


def _RotationRpy(rpy):
    """R_W_waist of roll–pitch–yaw angles (R = Rz(yaw) Ry(pitch) Rx(roll)), any scalar type."""
    cr, sr, cp, sp = cos(rpy[0]), sin(rpy[0]), cos(rpy[1]), sin(rpy[1])
    cy, sy = cos(rpy[2]), sin(rpy[2])
    return np.array([[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                     [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                     [-sp, cp * sr, cp * cr]])


@TemplateSystem.define("SwayAngle_")
def SwayAngle_(T):
    """Scalar-templated SwayAngle."""

    class Impl(LeafSystem_[T]):
        """The body sway angle, true and as the robot's sensors estimate it (see the module).

        Input ports: ``TRUTH_INPUTS`` and ``ESTIMATE_INPUTS``, the ``ComanSensors`` outputs of
        the same names (W and Σ_B as there; quaternions [w, x, y, z]).

        Output ports (no state; computed when read): ``sway_true_deg`` (2) and
        ``sway_estimated_deg`` (2), each [about x, about y], deg.

        Args:
            ankle_in_sole_m: the ankle joint in each sole frame, m ([left, right], from
                :func:`AnkleInSole`).
        """

        def _construct(self, ankle_in_sole_m, converter=None):
            LeafSystem_[T].__init__(self, converter)
            self._ankle = [np.asarray(a, dtype=float).reshape(3) for a in ankle_in_sole_m]
            if len(self._ankle) != 2 or not all(np.all(np.isfinite(a)) for a in self._ankle):
                raise ValueError("SwayAngle: ankle_in_sole_m must be two finite 3-vectors (m)")
            self._in = {name: self.DeclareVectorInputPort(name, n)
                        for name, n in TRUTH_INPUTS + ESTIMATE_INPUTS}
            # Declared prerequisites: each output reads its own inputs only (and Drake need not
            # probe the calc to learn its feedthrough).
            for output, calc, inputs in (("sway_true_deg", self._CalcTrue, TRUTH_INPUTS),
                                         ("sway_estimated_deg", self._CalcEstimated,
                                          ESTIMATE_INPUTS)):
                tickets = {self.input_port_ticket(self._in[name].get_index())
                           for name, _ in inputs}
                self.DeclareVectorOutputPort(output, 2, calc, prerequisites_of_calc=tickets)

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other._ankle, converter=converter)

        def _Read(self, context, name):
            return ReadInput(self._in[name], context)

        def _CalcTrue(self, context, output):
            ankles = []
            for side, a in zip("lr", self._ankle):
                pose = self._Read(context, f"true_sole_pose_{side}_W")
                ankles.append(pose[4:] + _QuaternionToRotation(pose[:4]) @ a)
            d = self._Read(context, "true_com_W") - 0.5 * (ankles[0] + ankles[1])
            output.SetFromVector(np.array(SwayFromVector(d)))

        def _CalcEstimated(self, context, output):
            read = self._Read
            support = read(context, "support_pose_in_waist")  # Σ_B in the waist frame
            com = support[4:] + _QuaternionToRotation(support[:4]) @ read(context, "com_B")
            ankles = [read(context, f"sole_position_{side}")
                      + _QuaternionToRotation(read(context, f"foot_orientation_{side}")) @ a
                      for side, a in zip("lr", self._ankle)]
            d = _RotationRpy(read(context, "imu_rpy")) @ (com - 0.5 * (ankles[0] + ankles[1]))
            output.SetFromVector(np.array(SwayFromVector(d)))

    return Impl


#: The float instantiation: ``SwayAngle(ankle_in_sole_m)``.
SwayAngle = SwayAngle_[None]


def AddSwayAngle(builder, plant, robot_instance, sensor):
    """Adds a :class:`SwayAngle` named ``sway`` to ``builder``, its inputs connected to the
    sensor outputs ``sensor(name)`` gives (an output port per ``ComanSensors`` output name).

    Returns:
        The system (its outputs ``sway_true_deg`` and ``sway_estimated_deg``).
    """
    sway = builder.AddNamedSystem("sway", SwayAngle(AnkleInSole(plant, robot_instance)))
    for name, _ in TRUTH_INPUTS + ESTIMATE_INPUTS:
        builder.Connect(sensor(name), sway.GetInputPort(name))
    return sway


__all__ = ["AddSwayAngle", "AnkleInSole", "ESTIMATE_INPUTS", "SwayAngle", "SwayAngle_",
           "SwayFromVector", "TRUTH_INPUTS"]
