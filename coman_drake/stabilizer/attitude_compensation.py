"""The attitude compensation of Fig. 7: equilibrium q0 -> upright torso orientation in Σ_B.

Paper (Li et al., Auton. Robots 2016), Section 2.3, eqs. 21-23: b is the unit vector along the
equilibrium of the pendulum in Σ_B (eq. 21), a = [0, 0, 1] the support normal, and the torso is
turned by the rotation that takes a onto b (Rodrigues' formula about n = a×b/|a×b| by
φ = acos(a·b), eqs. 22-23), which keeps the upper body upright in the steady state.

Ours, not the paper's (default off): ``feedback_gain_xy`` closes a proportional loop on the IMU's
measured waist roll and pitch (the "feedback controllers based on the IMU for improving the
dynamical performance of the torso attitude control" that the paper's §3.5 leaves to future
work). The feed-forward of eqs. 21-23 leaves the waist upright only as far as the compliant joints
and the plant follow q0; the loop turns the commanded waist against what remains.
"""


import math

import numpy as np
from pydrake.systems.framework import LeafSystem_
from pydrake.systems.scalar_conversion import TemplateSystem

from coman_drake._internal.systems import (
    BlockAccessors,
    CheckNumber,
    CheckPair,
    CheckPeriod,
    DeclareTickCache,
    DeclareTickOutput,
    DeclareTickUpdate,
    QuaternionProduct,
    ReadInput,
    ReadState,
    ScalarValue,
)

#: Upper end of the IMU feedback's accepted gain per axis (dimensionless); the full loop about quiet
#: standing goes unstable at 2.56 (pitch) and 4.43 (roll) with exp5's controller
#: (``coman_drake.analysis.torso_feedback``).
FEEDBACK_GAIN_MAX = 5.0


@TemplateSystem.define("AttitudeCompensation_")
def AttitudeCompensation_(T):
    """The attitude compensation, templated on the scalar type T (float, AutoDiffXd)."""

    class Impl(BlockAccessors, LeafSystem_[T]):
        """Torso orientation that keeps the upper body upright (paper eqs. 21-23).

        Input ports:
            equilibrium (2): q0 [about x, about y] in Σ_B, rad (eq. 20).
            imu_rpy (3; only with IMU feedback, below): waist roll, pitch, yaw in W, rad.

        Output ports (value of the current tick):
            torso_orientation (4): quaternion [w, x, y, z] of the waist in Σ_B, R_torso of eq. 22.

        Discrete state (updated every ``period_s``): the last output quaternion (4), initially the
        identity. It only follows the DESIGN.md §3 pattern (one periodic update per block); the
        output does not depend on it. With IMU feedback, two more entries (the filtered roll and
        pitch, below), which the output does depend on.

        Computation. Eq. 21: b_z = cos(atan2(sqrt(tan²q0x + tan²q0y), 1)) = 1/sqrt(1 + tan²q0x +
        tan²q0y), b_x = b_z tan q0y, b_y = b_z tan(−q0x). With a = [0, 0, 1], a·b = b_z and
        a×b = [−b_y, b_x, 0]. Eq. 23's "(a·b)/‖a·b‖" is read as a·b/(|a||b|) = a·b, since a and b
        are unit vectors (taken literally it would be sign(a·b), i.e. φ = 0). The rotation by
        φ = acos(a·b) about n = a×b/|a×b| is the quaternion [cos(φ/2), sin(φ/2) n], which for unit
        a, b equals normalize([1 + a·b, a×b]) exactly (|[1 + c, s n]|² = 2(1 + c), and
        (1 + c)/sqrt(2(1 + c)) = cos(φ/2), s/sqrt(2(1 + c)) = sin(φ/2)). That form needs no
        division by |a×b|, gives the identity at q0 = 0 and is smooth there (1 + a·b ≈ 2).

        IMU feedback (ours; only with a ``feedback_gain_xy`` element > 0). An extra input port
        ``imu_rpy`` (3: waist roll, pitch, yaw in W, rad) and two more state entries: the waist
        roll and pitch through a first-order low-pass at ``feedback_filter_hz``,
        e_k = e_{k-1} + a (rpy_k − e_{k-1}), a = 1 − exp(−2π f_c period_s), starting at 0. The
        output is the feed-forward quaternion turned, on the Σ_B side, by −k_x e_roll about x and
        then −k_y e_pitch about y: q = q_y(−k_y e_pitch) ⊗ q_x(−k_x e_roll) ⊗ q_ff. A gain k
        reduces a slow waist error by 1/(1 + k) where the joints follow the command. Σ_B's axes
        are the estimated terrain's; for a correction of a few degrees on a plate tilted by α the
        difference from turning about W's axes is of order (correction × α), second order.
        A non-finite roll or pitch reading is held at its last filtered value.

        Args:
            period_s: control period, s (the one periodic discrete update).
            feedback_gain_xy: [about x (roll), about y (pitch)], dimensionless, each in [0, 5];
                default [0, 0]: the paper's feed-forward only, no ``imu_rpy`` port.
            feedback_filter_hz: cut-off of the low-pass on the measured roll and pitch, Hz,
                in (0, 100] (used only with a gain > 0).
        """

        def _construct(self, period_s=0.001, feedback_gain_xy=(0.0, 0.0),
                       feedback_filter_hz=5.0, converter=None):
            LeafSystem_[T].__init__(self, converter)
            self._period_s = CheckPeriod(period_s)
            self._gain_xy = CheckPair("feedback_gain_xy", feedback_gain_xy, nonnegative=True)
            if max(self._gain_xy) > FEEDBACK_GAIN_MAX:
                raise ValueError(f"feedback_gain_xy = {list(feedback_gain_xy)}: accepted range "
                                 f"[0, {FEEDBACK_GAIN_MAX:g}] per axis")
            self._filter_hz = CheckNumber("", "feedback_filter_hz", feedback_filter_hz,
                                          0.0, 100.0, lo_open=True)
            self._feedback = max(self._gain_xy) > 0.0
            if T is float:
                self._tan, self._sqrt, self._cos, self._sin = math.tan, math.sqrt, math.cos, \
                    math.sin
            else:
                self._tan, self._sqrt, self._cos, self._sin = np.tan, np.sqrt, np.cos, np.sin
            self._equilibrium = self.DeclareVectorInputPort("equilibrium", 2)
            size = 6 if self._feedback else 4
            initial = [1.0, 0.0, 0.0, 0.0] + ([0.0, 0.0] if self._feedback else [])
            if self._feedback:
                self._imu_rpy = self.DeclareVectorInputPort("imu_rpy", 3)
                self._alpha = 1.0 - math.exp(-2.0 * math.pi * self._filter_hz * self._period_s)
            self._state_index = self.DeclareDiscreteState(np.array(initial))
            self._tick = DeclareTickCache(self, "tick", size, self._CalcTick, T)
            self._torso_orientation = DeclareTickOutput(self, "torso_orientation", self._tick,
                                                        0, 4)
            DeclareTickUpdate(self, self._period_s, self._tick, self._state_index, 0, size)

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other._period_s, other._gain_xy, other._filter_hz,
                            converter=converter)

        def state_names(self) -> tuple:
            """Names of the discrete state entries: the last torso quaternion [w, x, y, z], and
            with IMU feedback the filtered waist roll and pitch (rad).
            """
            names = ("torso_qw", "torso_qx", "torso_qy", "torso_qz")
            return names + (("roll_filtered_rad", "pitch_filtered_rad") if self._feedback else ())

        def _CalcTick(self, context):
            quaternion = self._FeedForward(ReadInput(self._equilibrium, context).tolist())
            if self._feedback:
                rpy = ReadInput(self._imu_rpy, context).tolist()
                last = ReadState(context, self._state_index).tolist()[4:6]
                # A non-finite reading (a sensor fault is data, DESIGN.md §7) is held at the
                # last filtered value.
                e = [last[i] + self._alpha * (rpy[i] - last[i])
                     if math.isfinite(ScalarValue(rpy[i])) else last[i] for i in range(2)]
                half_x, half_y = -0.5 * self._gain_xy[0] * e[0], -0.5 * self._gain_xy[1] * e[1]
                turn = QuaternionProduct([self._cos(half_y), 0.0, self._sin(half_y), 0.0],
                                         [self._cos(half_x), self._sin(half_x), 0.0, 0.0])
                quaternion = QuaternionProduct(turn, quaternion) + e
            if T is float:
                return np.array(quaternion)
            return np.array(quaternion, dtype=object)

        def _FeedForward(self, q0):
            """The quaternion of eqs. 21-23 for the equilibrium q0 (list of 2, rad)."""
            tan_x, tan_y = self._tan(q0[0]), self._tan(q0[1])
            b_z = 1.0 / self._sqrt(1.0 + tan_x * tan_x + tan_y * tan_y)  # eq. 21
            b_x = b_z * tan_y
            b_y = -b_z * tan_x
            # q = normalize([1 + a·b, a×b]) with a = e_z: a·b = b_z, a×b = [−b_y, b_x, 0]
            # (eqs. 22-23; see the class docstring).
            w = 1.0 + b_z
            scale = 1.0 / self._sqrt(2.0 * w)  # |[1 + a·b, a×b]| = sqrt(2(1 + a·b))
            return [w * scale, -b_y * scale, b_x * scale, 0.0 * scale]

    return Impl


AttitudeCompensation = AttitudeCompensation_[None]

__all__ = ["AttitudeCompensation", "AttitudeCompensation_", "FEEDBACK_GAIN_MAX"]
