"""Swing-sole levelling: the swing foot commanded against the *measured* stance leg (ours).

Not in the paper: the ``swing_levelling`` extension (walking only; it acts in the baseline runs
too, being part of the pattern's execution, not of the admittance law).

The COM IK (``com_inverse_kinematics``) solves both legs with the waist at its *commanded*
orientation R_BC (the attitude compensation's output, in Σ_B). The series-elastic stance leg
deflects under the robot's weight and the admittance law's torques, so the real waist is turned
from R_BC by that deflection, and the swing leg, whose joint references were solved for the
commanded waist, carries the turn to its sole: on exp5 the stabilised swing sole pitched with
the torso almost 1:1 (−2.03° against −2.08°, 150 ms before the planned touch-down) and landed
heel first, early.

The block corrects the swing sole's target orientation by the turn the encoders measure. With o
the stance sole, R_BO its target orientation in Σ_B, and R_WaO its measured orientation in the
waist frame (link-side encoders through the leg's kinematics, ``foot_orientation_o``), the
waist's measured orientation in Σ_B — the stance sole taken where its target puts it — is
R_BO·R_WaOᵀ, and the turn between commanded and measured waist, left-multiplied in Σ_B, is

    C = R_BC · (R_BO·R_WaOᵀ)ᵀ = R_BC · R_WaO · R_BOᵀ.                                     (SL1)

The swing leg realises R_BCᵀ·R_BS' relative to the waist, which puts the swing sole at
C⁻¹·R_BS' in Σ_B. Commanding

    R_BS' = C^w · R_BS                                                                    (SL2)

with w = 1 therefore lands it at the planned R_BS (level with the stance sole), whatever the
stance leg's deflection. w is the pattern's planned swing weight of that sole
(``gait.PlannedSwingWeights``: 0 at lift-off, 1 from mid-swing to touch-down, back to 0 over
the following double support); C^w is the normalised linear interpolation of the quaternions
of I and C (exact at w = 0 and 1, smooth in between). The stance sole's target is never
corrected (w = 0): an ankle command that followed the measured waist would cancel the stance
leg's stiffness. Positions are passed through unchanged.
"""

import math

import numpy as np
from pydrake.systems.framework import LeafSystem_
from pydrake.systems.scalar_conversion import TemplateSystem

from coman_drake._internal.systems import (
    BlockAccessors,
    CheckPeriod,
    DeclareTickCache,
    DeclareTickOutput,
    DeclareTickUpdate,
    QuaternionProduct,
    ReadInput,
    ScalarValue,
)
from coman_drake.extensions.base import Extension

# Tick vector: [foot_pose_l (7) | foot_pose_r (7) | levelling_angle (2)]; the state stores it.
_TICK_SIZE = 16


def _QuatConj(a):
    return [a[0], -a[1], -a[2], -a[3]]


@TemplateSystem.define("SwingSoleLevelling_")
def SwingSoleLevelling_(T):
    """SwingSoleLevelling templated on the scalar type T (float, AutoDiffXd)."""

    class Impl(BlockAccessors, LeafSystem_[T]):
        """The swing sole's target turned by the stance leg's measured deflection (eqs. SL1, SL2
        of the module docstring; ours, not the paper's).

        Input ports:
            foot_pose_l (7), foot_pose_r (7): the pattern's sole targets X_BS in Σ_B,
                [qw, qx, qy, qz, x, y, z] (m).
            torso_orientation (4): the commanded waist orientation R_BC in Σ_B (the IK's),
                quaternion [w, x, y, z].
            foot_orientation_l (4), foot_orientation_r (4): each sole's measured orientation
                in the waist frame (the sensors' encoder kinematics), quaternion.
            swing_weights (2): [w_l, w_r] in [0, 1] (the pattern's ``swing_weights``).

        Output ports (values of the current tick):
            foot_pose_l (7), foot_pose_r (7): the targets with each sole's orientation replaced
                by C^w·R_BS, C measured on the other (stance) leg; positions unchanged.
            levelling_angle (2): the angle of the correction applied to [l_sole, r_sole], rad
                (2·atan2(|v|, w) of C^w; 0 where w = 0).

        Where a measured foot orientation or the commanded torso is not finite (a sensor fault,
        DESIGN.md §7), a quaternion is zero, or a weight is outside (0, 1], that foot's target
        passes through unchanged.

        Discrete state (16): the last tick vector (the DESIGN.md §3 pattern: one periodic
        update; the outputs do not depend on it).

        Args:
            period_s: the control period, s.
        """

        def _construct(self, period_s=0.001, converter=None):
            LeafSystem_[T].__init__(self, converter)
            self._period_s = CheckPeriod(period_s)
            if T is float:
                self._sqrt, self._atan2 = math.sqrt, math.atan2
            else:
                self._sqrt, self._atan2 = np.sqrt, np.arctan2
            self._feet = [self.DeclareVectorInputPort(f"foot_pose_{s}", 7) for s in "lr"]
            self._torso = self.DeclareVectorInputPort("torso_orientation", 4)
            self._measured = [self.DeclareVectorInputPort(f"foot_orientation_{s}", 4)
                              for s in "lr"]
            self._weights = self.DeclareVectorInputPort("swing_weights", 2)
            initial = np.zeros(_TICK_SIZE)
            initial[0] = initial[7] = 1.0
            self._state_index = self.DeclareDiscreteState(initial)
            self._tick = DeclareTickCache(self, "tick", _TICK_SIZE, self._CalcTick, T)
            DeclareTickOutput(self, "foot_pose_l", self._tick, 0, 7)
            DeclareTickOutput(self, "foot_pose_r", self._tick, 7, 7)
            DeclareTickOutput(self, "levelling_angle", self._tick, 14, 2)
            DeclareTickUpdate(self, self._period_s, self._tick, self._state_index, 0, _TICK_SIZE)

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other._period_s, converter=converter)

        def state_names(self) -> tuple:
            """Names of the discrete state entries: the last outputs."""
            pose = ("qw", "qx", "qy", "qz", "px", "py", "pz")
            return tuple([f"foot_{s}_{c}" for s in "lr" for c in pose]
                         + ["levelling_angle_l", "levelling_angle_r"])

        def _Normalized(self, q):
            norm_sq = q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]
            value = ScalarValue(norm_sq)
            if not (math.isfinite(value) and value > 1e-12):
                return None
            inv = 1.0 / self._sqrt(norm_sq)
            return [c * inv for c in q]

        def _CalcTick(self, context):
            feet = [ReadInput(port, context).tolist() for port in self._feet]
            weights = ReadInput(self._weights, context).tolist()
            if T is float and weights[0] == 0.0 and weights[1] == 0.0:
                # Both feet down or standing (most ticks): the targets pass through.
                return np.array(feet[0] + feet[1] + [0.0, 0.0])
            torso = self._Normalized(ReadInput(self._torso, context).tolist())
            measured = [self._Normalized(ReadInput(port, context).tolist())
                        for port in self._measured]
            out, angles = [], []
            for k in (0, 1):
                target = feet[k]
                stance, w = 1 - k, weights[k]
                w_value = ScalarValue(w)
                q_s = self._Normalized(target[:4])
                q_o = self._Normalized(feet[stance][:4])
                if (not 0.0 < w_value <= 1.0 or torso is None or measured[stance] is None
                        or q_s is None or q_o is None):
                    out += target
                    angles.append(0.0 * w if math.isfinite(w_value) else 0.0)
                    continue
                # Eq. SL1: C = R_BC · R_WaO · R_BOᵀ (quaternions; the sign with a scalar part ≥ 0).
                c = QuaternionProduct(QuaternionProduct(torso, measured[stance]), _QuatConj(q_o))
                if ScalarValue(c[0]) < 0.0:
                    c = [-x for x in c]
                # C^w by normalised linear interpolation between I and C, then eq. SL2.
                c_w = self._Normalized([1.0 - w + w * c[0], w * c[1], w * c[2], w * c[3]])
                q_new = QuaternionProduct(c_w, q_s)
                out += q_new + target[4:]
                v = self._sqrt(c_w[1] * c_w[1] + c_w[2] * c_w[2] + c_w[3] * c_w[3] + 1e-30)
                angles.append(2.0 * self._atan2(v, c_w[0]))
            if T is float:
                return np.array(out + angles, dtype=float)
            return np.array([x if not isinstance(x, float) else T(x) for x in out + angles],
                            dtype=object)

    return Impl


SwingSoleLevelling = SwingSoleLevelling_[None]

class SwingLevellingExtension(Extension):
    """The swing-sole levelling as an extension: the pattern's sole targets through a
    :class:`SwingSoleLevelling`, against the commanded torso and the measured feet.
    """

    NAME = "swing_levelling"
    WALKING_ONLY = True

    def CommandFeet(self, loop):
        """Both sole targets through the levelling."""
        levelling = loop.AddSystem("swing_levelling", SwingSoleLevelling(loop.period_s))
        connect = loop.builder.Connect
        for side in ("l", "r"):
            connect(loop.signals[f"foot_pose_{side}"], levelling.GetInputPort(f"foot_pose_{side}"))
            connect(loop.coman.sensor(f"foot_orientation_{side}"),
                    levelling.GetInputPort(f"foot_orientation_{side}"))
        connect(loop.signals["torso_orientation"], levelling.GetInputPort("torso_orientation"))
        connect(loop.signals["swing_weights"], levelling.GetInputPort("swing_weights"))
        for side in ("l", "r"):
            loop.signals[f"foot_pose_{side}"] = levelling.GetOutputPort(f"foot_pose_{side}")


__all__ = ["SwingLevellingExtension", "SwingSoleLevelling", "SwingSoleLevelling_"]
