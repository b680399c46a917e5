"""The DCM stabiliser's targets: the COM above the support centre and the torso upright, in the
gravity-aligned frame G, re-expressed in Σ_B (the frame the COM IK's targets are given in) from
the robot's own sensors; the DCM's target in G; the feet at their standing poses moved along
their normals by the force difference control.

G and Σ_B (DESIGN.md §2): Σ_B's orientation in the waist frame is ``support_pose_in_waist``'s,
G's is the IMU's roll and pitch (its yaw dropped), so R_BG = R_waist_Bᵀ · R_G_waistᵀ (with exact
sensing the support's tilt from gravity: the waist's own tilt cancels). The support centre is
Σ_B's origin (between the ankles' projections on the sole plane); G's origin is the ankles'
midpoint, o_B in Σ_B. The COM target is the height H straight above the support centre along
gravity, p_B = H · R_BG e_z; the DCM's target at rest is that point's horizontal place in G,
ξ_d = [R_BGᵀ (p_B − o_B)]_xy.
"""

import numpy as np
from pydrake.autodiffutils import AutoDiffXd
from pydrake.systems.framework import LeafSystem_
from pydrake.systems.scalar_conversion import TemplateSystem

from coman_drake._internal.scalar_math import _QuaternionToRotation
from coman_drake._internal.systems import ReadInput, ScalarValue
from coman_drake.controllers.dcm.estimator import _RotationRollPitch


def _RotationToQuaternion(R):
    """[w, x, y, z] of a rotation matrix near the identity (w > 0.5: the trace branch)."""
    w = (1.0 + R[0][0] + R[1][1] + R[2][2]) ** 0.5 * 0.5
    return [w, (R[2][1] - R[1][2]) / (4.0 * w), (R[0][2] - R[2][0]) / (4.0 * w),
            (R[1][0] - R[0][1]) / (4.0 * w)]


@TemplateSystem.define("SupportTargets_", T_list=[float, AutoDiffXd])
def SupportTargets_(T):
    """The COM IK's targets from G, templated on the scalar type T (float, AutoDiffXd)."""

    class Impl(LeafSystem_[T]):
        """The COM IK's targets in Σ_B (module docstring). No state: computed when read.

        Input ports: ``imu_rpy`` (3, rad), ``support_pose_in_waist`` (7),
        ``foot_height_offsets`` (2, m: [left, right], along each foot's normal).

        Output ports: ``com_position`` (3, m, in Σ_B), ``dcm_target_G`` (2, m),
        ``torso_orientation`` (4: the waist upright in G with its own heading, in Σ_B),
        ``foot_pose_l``, ``foot_pose_r`` (7 each: the standing foot poses in Σ_B, moved along
        their normals).

        Args:
            com_height_m: H, the COM target's height above the support centre, m.
            foot_poses: (2, 7) the standing sole poses in Σ_B (``StandingStart.foot_poses``).
            ankle_in_sole_m: the ankle joint in each sole frame, m ([left, right]).
        """

        def _construct(self, com_height_m, foot_poses, ankle_in_sole_m, converter=None):
            LeafSystem_[T].__init__(self, converter)
            self._height = float(com_height_m)
            if not 0.1 < self._height <= 1.0:
                raise ValueError(f"SupportTargets.com_height_m = {com_height_m!r}: accepted "
                                 "(0.1, 1] m")
            self._feet = np.asarray(foot_poses, dtype=float).reshape(2, 7)
            self._ankles = [np.asarray(a, dtype=float).reshape(3) for a in ankle_in_sole_m]
            mids = [self._feet[k, 4:] + _QuaternionToRotation(self._feet[k, :4]) @ a
                    for k, a in enumerate(self._ankles)]
            self._origin_B = 0.5 * (mids[0] + mids[1])  # G's origin in Σ_B, standing
            self._rpy = self.DeclareVectorInputPort("imu_rpy", 3)
            self._support = self.DeclareVectorInputPort("support_pose_in_waist", 7)
            self._heights = self.DeclareVectorInputPort("foot_height_offsets", 2)
            attitude = {self._rpy.ticket(), self._support.ticket()}
            self.DeclareVectorOutputPort("com_position", 3, self._CalcCom,
                                         prerequisites_of_calc=attitude)
            self.DeclareVectorOutputPort("dcm_target_G", 2, self._CalcDcmTarget,
                                         prerequisites_of_calc=attitude)
            self.DeclareVectorOutputPort("torso_orientation", 4, self._CalcTorso,
                                         prerequisites_of_calc=attitude)
            for k, side in enumerate("lr"):
                self.DeclareVectorOutputPort(f"foot_pose_{side}", 7, self._FootCalc(k),
                                             prerequisites_of_calc={self._heights.ticket()})

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other._height, other._feet, other._ankles,
                            converter=converter)

        def _R_BG(self, context):
            rpy = ReadInput(self._rpy, context)
            R_G_waist = _RotationRollPitch(rpy[0], rpy[1])
            R_waist_B = _QuaternionToRotation(ReadInput(self._support, context)[:4])
            return R_waist_B.T @ R_G_waist.T

        def _Com(self, R_BG):
            return self._height * R_BG[:, 2]  # p_B = H · R_BG e_z

        def _CalcCom(self, context, output):
            output.SetFromVector(np.array(list(self._Com(self._R_BG(context)))))

        def _CalcDcmTarget(self, context, output):
            R_BG = self._R_BG(context)
            xi = R_BG.T @ (self._Com(R_BG) - self._origin_B)  # ξ_d = [R_BGᵀ (p_B − o_B)]_xy
            output.SetFromVector(np.array([xi[0], xi[1]]))

        def _CalcTorso(self, context, output):
            # The waist upright in G with its own heading (G's x): R_B_waist = R_BG.
            q = _RotationToQuaternion(self._R_BG(context).tolist())
            output.SetFromVector(np.array(q))

        def _FootCalc(self, k):
            def calc(context, output):
                pose = self._feet[k]
                R = _QuaternionToRotation(pose[:4])
                dz = ReadInput(self._heights, context)[k]
                position = pose[4:] + R[:, 2] * dz  # along the sole's normal
                values = list(pose[:4]) + list(position)
                output.SetFromVector(np.array(values if T is not float else
                                              [ScalarValue(v) for v in values]))
            return calc

    return Impl


SupportTargets = SupportTargets_[None]


__all__ = ["SupportTargets", "SupportTargets_"]
