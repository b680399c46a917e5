"""The attitude compensation of Fig. 7: equilibrium q0 -> upright torso orientation in Σ_B.

Paper (Li et al., Auton. Robots 2016), Section 2.3, eqs. 21-23: b is the unit vector along the
equilibrium of the pendulum in Σ_B (eq. 21), a = [0, 0, 1] the support normal, and the torso is
turned by the rotation that takes a onto b (Rodrigues' formula about n = a×b/|a×b| by
φ = acos(a·b), eqs. 22-23), which keeps the upper body upright in the steady state. (A feedback
on the IMU's measured torso attitude, which the paper's §3.5 leaves to future work, is the torso
feedback extension: ``coman_drake.extensions.torso_feedback``.)
"""


import math

import numpy as np
from pydrake.systems.framework import LeafSystem_
from pydrake.systems.scalar_conversion import TemplateSystem

from coman_drake._internal.layout import Layout
from coman_drake._internal.systems import (
    BlockAccessors,
    CheckPeriod,
    DeclareTickCache,
    DeclareTickOutput,
    DeclareTickUpdate,
    ReadInput,
)

#: The block's state (and tick vector): the last output quaternion [w, x, y, z].
_STATE = Layout(("torso", 4, ("torso_qw", "torso_qx", "torso_qy", "torso_qz")))


def TorsoQuaternion(q0, tan, sqrt) -> list:
    """The quaternion [w, x, y, z] of eqs. 21-23 for the equilibrium q0 (2, rad).

    Eq. 21: b_z = cos(atan2(sqrt(tan²q0x + tan²q0y), 1)) = 1/sqrt(1 + tan²q0x + tan²q0y),
    b_x = b_z tan q0y, b_y = b_z tan(−q0x). With a = [0, 0, 1], a·b = b_z and
    a×b = [−b_y, b_x, 0]. Eq. 23's "(a·b)/‖a·b‖" is read as a·b/(|a||b|) = a·b, since a and b
    are unit vectors (taken literally it would be sign(a·b), i.e. φ = 0; decision record). The
    rotation by φ = acos(a·b) about n = a×b/|a×b| is the quaternion [cos(φ/2), sin(φ/2) n],
    which for unit a, b equals normalize([1 + a·b, a×b]) exactly (|[1 + c, s n]|² = 2(1 + c),
    and (1 + c)/sqrt(2(1 + c)) = cos(φ/2), s/sqrt(2(1 + c)) = sin(φ/2)). That form needs no
    division by |a×b|, gives the identity at q0 = 0 and is smooth there (1 + a·b ≈ 2).
    """
    tan_x, tan_y = tan(q0[0]), tan(q0[1])
    b_z = 1.0 / sqrt(1.0 + tan_x * tan_x + tan_y * tan_y)  # eq. 21
    b_x = b_z * tan_y
    b_y = -b_z * tan_x
    # q = normalize([1 + a·b, a×b]) with a = e_z: a·b = b_z, a×b = [−b_y, b_x, 0] (eqs. 22-23)
    w = 1.0 + b_z
    scale = 1.0 / sqrt(2.0 * w)  # |[1 + a·b, a×b]| = sqrt(2(1 + a·b))
    return [w * scale, -b_y * scale, b_x * scale, 0.0 * scale]


@TemplateSystem.define("AttitudeCompensation_")
def AttitudeCompensation_(T):
    """The attitude compensation, templated on the scalar type T (float, AutoDiffXd)."""

    class Impl(BlockAccessors, LeafSystem_[T]):
        """Torso orientation that keeps the upper body upright (paper eqs. 21-23).

        Input ports:
            equilibrium (2): q0 [about x, about y] in Σ_B, rad (eq. 20).

        Output ports (value of the current tick):
            torso_orientation (4): quaternion [w, x, y, z] of the waist in Σ_B, R_torso of eq. 22
                (:func:`TorsoQuaternion`).

        Discrete state (updated every ``period_s``): the last output quaternion (4), initially the
        identity. It only follows the DESIGN.md §3 pattern (one periodic update per block); the
        output does not depend on it.

        Args:
            period_s: control period, s (the one periodic discrete update).
        """

        def _construct(self, period_s=0.001, *args, converter=None):
            LeafSystem_[T].__init__(self, converter)
            if args:
                raise TypeError("AttitudeCompensation(period_s) takes the control period only: "
                                "the IMU torso feedback is the extension TorsoImuFeedback "
                                "(coman_drake.extensions.torso_feedback)")
            self._period_s = CheckPeriod(period_s)
            if T is float:
                self._tan, self._sqrt = math.tan, math.sqrt
            else:
                self._tan, self._sqrt = np.tan, np.sqrt
            self._equilibrium = self.DeclareVectorInputPort("equilibrium", 2)
            self._state_index = self.DeclareDiscreteState(np.array([1.0, 0.0, 0.0, 0.0]))
            self._tick = DeclareTickCache(self, "tick", _STATE.size, self._CalcTick, T)
            self._torso_orientation = DeclareTickOutput(self, "torso_orientation", self._tick,
                                                        *_STATE.Slice("torso"))
            DeclareTickUpdate(self, self._period_s, self._tick, self._state_index, 0,
                              _STATE.size)

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other._period_s, converter=converter)

        def state_names(self) -> tuple:
            """Names of the discrete state entries: the last torso quaternion [w, x, y, z]."""
            return _STATE.scalar_names()

        def _CalcTick(self, context):
            quaternion = TorsoQuaternion(ReadInput(self._equilibrium, context).tolist(),
                                         self._tan, self._sqrt)
            if T is float:
                return np.array(quaternion)
            return np.array(quaternion, dtype=object)

    return Impl


AttitudeCompensation = AttitudeCompensation_[None]

__all__ = ["AttitudeCompensation", "AttitudeCompensation_", "TorsoQuaternion"]
