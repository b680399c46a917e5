"""The DCM stabiliser's state estimate: the COM and its divergent component of motion in a
gravity-aligned frame at the midpoint of the ankles, from the robot's own sensors.

The frame G: origin at the midpoint of the two ankle joints, z up along gravity, x along the
waist's heading (the IMU's yaw dropped). The robot's COM in G comes from the IMU's roll and
pitch, the encoders and the model (``com_B`` with ``support_pose_in_waist``, the soles' poses in
the waist frame) — never from the ground truth. The measured ZMP is the force-weighted mean of
the feet's COPs, in G.

The COM velocity comes from an observer that combines the kinematic COM with the linear
inverted pendulum (LIPM) driven by the measured ZMP (differenced 12-bit encoders are too noisy,
and the 2 Hz low-pass the paper's law needs would lag about 23° at ω):

- LIPM (Kajita et al. 2001; Englsberger et al., IEEE T-RO 2015, eq. 1): c̈ = ω² (c − p),
  ω = √(g/h);
- observer, per horizontal axis, state (ĉ, v̂), each tick T (Euler):
  prediction ĉ⁻ = ĉ + T·v̂, v̂⁻ = v̂ + T·ω²(ĉ − p);
  correction by the kinematic COM c_k: ĉ = ĉ⁻ + T·l₁(c_k − ĉ⁻), v̂ = v̂⁻ + T·l₂(c_k − ĉ⁻),
  with l₁ = 2λ, l₂ = λ² + ω², which puts both poles of the error dynamics at −λ
  (λ = 2π·``observer_bandwidth_hz``);
- DCM (Englsberger et al. 2015, eq. 4): ξ = ĉ + v̂/ω.
"""

import dataclasses
import math
import typing

import numpy as np
from pydrake.autodiffutils import AutoDiffXd
from pydrake.math import cos, sin
from pydrake.systems.framework import LeafSystem_
from pydrake.systems.scalar_conversion import TemplateSystem

from coman_drake._internal.config import Config, Field
from coman_drake._internal.scalar_math import _QuaternionToRotation
from coman_drake._internal.systems import (
    CheckPeriod,
    DeclareTickCache,
    DeclareTickOutputs,
    DeclareTickUpdate,
    ReadInput,
    ReadState,
    ScalarValue,
    TickVector,
)

#: Gravity, m/s².
GRAVITY_M_S2 = 9.81
#: The sensor outputs the estimator reads, with their sizes.
INPUTS = (("imu_rpy", 3), ("support_pose_in_waist", 7), ("com_B", 3),
          ("sole_position_l", 3), ("sole_position_r", 3), ("foot_orientation_l", 4),
          ("foot_orientation_r", 4), ("cop_l", 2), ("cop_r", 2), ("force_z_l", 1),
          ("force_z_r", 1))
#: The discrete state's size: [ĉ (2), v̂ (2), started, COM height, ankles (6)].
STATE_SIZE = 12
#: The outputs and their sizes, in the tick vector's order after the state.
OUTPUTS = (("com_G", 3), ("com_velocity_G", 2), ("dcm_G", 2), ("zmp_G", 2), ("zmp_valid", 1),
           ("ankles_G", 6))


@dataclasses.dataclass
class DcmEstimatorParams(Config):
    """The estimator's settings.

    Attributes:
        com_height_m: h, the LIPM's COM height, m; None: the model's standing COM height above
            the ankles' midpoint (read from the model by the stabiliser's builder).
        observer_bandwidth_hz: λ/2π, where both poles of the observer's error dynamics sit, Hz.
        force_min_N: a foot's COP enters the measured ZMP above this normal force, N.
    """

    com_height_m: typing.Optional[float] = Field(None, "m", "(0.1, 1]")
    observer_bandwidth_hz: float = Field(4.0, "Hz", "(0, 100]")
    force_min_N: float = Field(20.0, "N", "[0, 500]")


def _RotationRollPitch(roll, pitch):
    """R_G_waist = Ry(pitch)·Rx(roll) (yaw dropped), any scalar type."""
    cr, sr, cp, sp = cos(roll), sin(roll), cos(pitch), sin(pitch)
    return np.array([[cp, sp * sr, sp * cr], [0.0 * cr, cr, -sr], [-sp, cp * sr, cp * cr]])


@TemplateSystem.define("DcmEstimator_", T_list=[float, AutoDiffXd])
def DcmEstimator_(T):
    """The DCM estimator, templated on the scalar type T (float, AutoDiffXd)."""

    class Impl(LeafSystem_[T]):
        """The COM, its velocity and the DCM in the gravity-aligned ankle frame G (module).

        Input ports: :data:`INPUTS` (the ``ComanSensors`` outputs of the same names).

        Output ports (the current tick's values): ``com_G`` (3, m: the kinematic COM in G),
        ``com_velocity_G`` (2, m/s: v̂, [x, y]), ``dcm_G`` (2, m: ξ = ĉ + v̂/ω), ``zmp_G``
        (2, m: the measured ZMP; the ankles' midpoint when no foot is loaded), ``zmp_valid``
        (1: 1 when a foot carries more than ``force_min_N``), ``ankles_G`` (6, m: the left and
        right ankle joints in G).

        Discrete state: [ĉ_x, ĉ_y, v̂_x, v̂_y] (m, m/s), a started flag, and the last finite
        kinematics [COM height in G (m), ankles in G (6, m)], one periodic update every
        ``period_s``; on the first tick ĉ is the kinematic COM and v̂ zero. A tick whose
        kinematics are not finite (an IMU or encoder reading lost) holds ĉ and v̂ and reports
        the last finite ankles and COM height, as the paper's stabiliser holds through a lost
        reading; a foot whose force is not finite counts as unloaded.

        Args:
            params: :class:`DcmEstimatorParams` (``com_height_m`` resolved, not None).
            period_s: T, the control period, s.
            ankle_in_sole_m: the ankle joint in each sole frame, m ([left, right];
                ``robot.sway.AnkleInSole``).
        """

        def _construct(self, params, period_s, ankle_in_sole_m, converter=None):
            LeafSystem_[T].__init__(self, converter)
            params.validate("DcmEstimator")
            if params.com_height_m is None:
                raise ValueError("DcmEstimator: com_height_m must be resolved (m), not None")
            self._params, self._period_s = params, CheckPeriod(period_s)
            self._ankles = [np.asarray(a, dtype=float).reshape(3) for a in ankle_in_sole_m]
            self._omega = math.sqrt(GRAVITY_M_S2 / params.com_height_m)  # LIPM: ω = √(g/h)
            lam = 2.0 * math.pi * params.observer_bandwidth_hz
            self._l1, self._l2 = 2.0 * lam, lam * lam + self._omega ** 2  # poles at −λ, −λ
            self._in = {name: self.DeclareVectorInputPort(name, n) for name, n in INPUTS}
            # [ĉ (2), v̂ (2), started, the last finite COM height and ankles (1 + 6)]
            self._state = self.DeclareDiscreteState(STATE_SIZE)
            size = STATE_SIZE + sum(n for _, n in OUTPUTS)
            self._tick = DeclareTickCache(self, "tick", size, self._CalcTick, T)
            DeclareTickOutputs(self, self._tick, STATE_SIZE, OUTPUTS)
            DeclareTickUpdate(self, self._period_s, self._tick, self._state, 0, STATE_SIZE)

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other._params, other._period_s, other._ankles,
                            converter=converter)

        def state_names(self) -> tuple:
            """Names of the discrete state entries (m, m/s, flag)."""
            return ("com_x", "com_y", "com_velocity_x", "com_velocity_y", "started", "com_z",
                    "ankle_l_x", "ankle_l_y", "ankle_l_z", "ankle_r_x", "ankle_r_y",
                    "ankle_r_z")

        def omega(self) -> float:
            """ω = √(g/h), 1/s."""
            return self._omega

        def observer_gains(self) -> tuple:
            """(l₁, l₂), 1/s and 1/s²."""
            return self._l1, self._l2

        def _Kinematics(self, context):
            """The kinematic COM, the ankles and the measured ZMP in G (module docstring)."""
            read = lambda name: ReadInput(self._in[name], context)  # noqa: E731
            rpy = read("imu_rpy")
            R = _RotationRollPitch(rpy[0], rpy[1])
            support = read("support_pose_in_waist")
            com_w = support[4:] + _QuaternionToRotation(support[:4]) @ read("com_B")
            feet = [(read(f"sole_position_{s}"),
                     _QuaternionToRotation(read(f"foot_orientation_{s}"))) for s in "lr"]
            ankles_w = [p + Rf @ a for (p, Rf), a in zip(feet, self._ankles)]
            mid = 0.5 * (ankles_w[0] + ankles_w[1])
            com = R @ (com_w - mid)
            ankles = [R @ (a - mid) for a in ankles_w]
            weight, zmp = 0.0, np.zeros(2, dtype=object if T is not float else float)
            for (p, Rf), side in zip(feet, "lr"):
                force = read(f"force_z_{side}")[0]
                if ScalarValue(force) > self._params.force_min_N and all(
                        math.isfinite(ScalarValue(c)) for c in read(f"cop_{side}")):
                    cop = read(f"cop_{side}")
                    point = R @ (p + Rf @ np.array([cop[0], cop[1], 0.0 * cop[0]]) - mid)
                    zmp = zmp + force * point[:2]
                    weight = weight + force
            valid = ScalarValue(weight) > 0.0
            zmp = zmp / weight if valid else np.array([0.0 * com[0], 0.0 * com[1]])
            return com, ankles, zmp, valid

        def _CalcTick(self, context):
            x = ReadState(context, self._state)
            com, ankles, zmp, valid = self._Kinematics(context)
            T_ = self._period_s
            finite = all(math.isfinite(ScalarValue(v)) for v in list(com) + list(ankles[0])
                         + list(ankles[1]))
            if not finite and ScalarValue(x[4]) > 0.5:  # a lost reading: hold
                c, v = x[0:2], x[2:4]
                com = np.array([c[0], c[1], x[5]])
                ankles = [x[6:9], x[9:12]]
                zmp, valid = np.array([c[0], c[1]]), False
            elif ScalarValue(x[4]) < 0.5:  # the first tick: the kinematic COM, at rest
                c, v = np.array([com[0], com[1]]), np.array([0.0 * com[0], 0.0 * com[1]])
            else:
                c, v = x[0:2], x[2:4]
                p = zmp if valid else c  # no loaded foot: no ZMP information (no LIPM push)
                c_pred = c + T_ * v  # LIPM prediction
                v_pred = v + T_ * self._omega ** 2 * (c - p)  # c̈ = ω²(c − p)
                innovation = np.array([com[0], com[1]]) - c_pred
                c = c_pred + T_ * self._l1 * innovation  # correction by the kinematic COM
                v = v_pred + T_ * self._l2 * innovation
            dcm = c + v / self._omega  # ξ = c + ċ/ω
            kept = [com[2]] + list(ankles[0]) + list(ankles[1])
            values = (list(c) + list(v) + [1.0] + kept + list(com) + list(v) + list(dcm)
                      + list(zmp) + [1.0 if valid else 0.0] + list(ankles[0]) + list(ankles[1]))
            return TickVector(values, T)

    return Impl


DcmEstimator = DcmEstimator_[None]


__all__ = ["DcmEstimator", "DcmEstimatorParams", "DcmEstimator_", "GRAVITY_M_S2", "INPUTS",
           "OUTPUTS", "STATE_SIZE"]
