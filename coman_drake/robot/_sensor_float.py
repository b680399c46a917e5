"""The float path of the sensors' arithmetic (``robot.sensors.ComanSensors`` for T = float):
the same quantities as the scalar-generic path, on plain floats with the 3×3 algebra unrolled
(``coman_drake._internal.rows``), as functions of what the block has read this tick.
"""

import math

import numpy as np

from coman_drake._internal import rows as _rows
from coman_drake.robot._sensor_kinematics import _quat_float
from coman_drake.robot.model import ANKLE_TO_FT_M, ANKLE_TO_SOLE_M

#: The sole frame lies this far below the F/T sensor frame, m (coman_facts.md §1, §4).
SENSOR_TO_SOLE_M = ANKLE_TO_SOLE_M - ANKLE_TO_FT_M
#: Below this normal force (N) the COP is reported as [0, 0] (undefined).
COP_FORCE_MIN_N = 1.0


def KinematicOutputs(M_WWaist, M_WFt, rpy, joint_state, lost: bool) -> dict:
    """The kinematic outputs from the poses: "vector" = [imu_rpy (3), joint_state (24),
    foot_orientation_l (4), _r (4), sole_position_l (3), _r (3)], and "M_WWaist", "M_WFt",
    "p_ft", "p_sole", "R_WaistFt" (each foot in the waist frame, rows: the foot orientation
    outputs, and the IMU latency compensation's history reads it).
    """
    R_WaistFt = [_rows.TMul(M_WWaist, M) for M in M_WFt]
    d = SENSOR_TO_SOLE_M
    p_ft = [[M[0][3], M[1][3], M[2][3]] for M in M_WFt]
    p_sole = [[M[0][3] - d * M[0][2], M[1][3] - d * M[1][2], M[2][3] - d * M[2][2]]
              for M in M_WFt]
    # Each sole origin in the waist frame: R_WWaistᵀ·(p_sole − p_WWaist).
    sole_in_waist = [[sum(M_WWaist[i][j] * (p[i] - M_WWaist[i][3]) for i in range(3))
                      for j in range(3)] for p in p_sole]
    vector = np.concatenate((rpy, joint_state, _quat_float(R_WaistFt[0]),
                             _quat_float(R_WaistFt[1]), sole_in_waist[0], sole_in_waist[1]))
    return {"vector": vector, "M_WWaist": M_WWaist, "M_WFt": M_WFt, "p_ft": p_ft,
            "p_sole": p_sole, "R_WaistFt": R_WaistFt}


def EstimatedNormal(a_x, a_y, yaw):
    """Σ_B's z axis in W along the estimated terrain's normal: in the yaw-free IMU frame
    k ∝ [tan α_y, −tan α_x, 1] (eq. 16 inverted), turned by the waist's yaw (rad) into W.
    """
    kx, ky, kz = math.tan(a_y), -math.tan(a_x), 1.0
    n = math.sqrt(kx * kx + ky * ky + kz * kz)
    kx, ky, kz = kx / n, ky / n, kz / n
    cy, sy = math.cos(yaw), math.sin(yaw)
    return cy * kx - sy * ky, sy * kx + cy * ky, kz


def SupportFrame(kin, z_axis=None) -> dict:
    """Σ_B on plain floats from the kinematics (``KinematicOutputs`` and the COM): origin at the
    midpoint of the sole origins, z along ``z_axis`` (in W; None: the normalised sum of the sole
    normals), x along the feet's mean forward direction. Returns "R_BW" (rows: its axes in W),
    "p_WB", "com_B" and "support_vector" = [sensor_position_l (3), sensor_position_r (3),
    com_B (3)].
    """
    L, R = kin["M_WFt"]
    if z_axis is None:  # the normalised sum of the sole normals (column 2 of R_WFt_l + R_WFt_r)
        zx, zy, zz = L[0][2] + R[0][2], L[1][2] + R[1][2], L[2][2] + R[2][2]
        n = math.sqrt(zx * zx + zy * zy + zz * zz)
        zx, zy, zz = zx / n, zy / n, zz / n
    else:
        zx, zy, zz = z_axis
    mx, my, mz = L[0][0] + R[0][0], L[1][0] + R[1][0], L[2][0] + R[2][0]
    d = zx * mx + zy * my + zz * mz
    xx, xy, xz = mx - zx * d, my - zy * d, mz - zz * d
    n = math.sqrt(xx * xx + xy * xy + xz * xz)
    xx, xy, xz = xx / n, xy / n, xz / n
    yx, yy, yz = zy * xz - zz * xy, zz * xx - zx * xz, zx * xy - zy * xx  # y = z × x
    (slx, sly, slz), (srx, sry, srz) = kin["p_sole"]
    ox, oy, oz = 0.5 * (slx + srx), 0.5 * (sly + sry), 0.5 * (slz + srz)
    out = []
    for px, py, pz in kin["p_ft"] + [kin["com_W"]]:  # sensors, COM → Σ_B
        px, py, pz = px - ox, py - oy, pz - oz
        out += [xx * px + xy * py + xz * pz, yx * px + yy * py + yz * pz,
                zx * px + zy * py + zz * pz]
    return {"support_vector": np.array(out), "R_BW": ((xx, xy, xz), (yx, yy, yz), (zx, zy, zz)),
            "p_WB": (ox, oy, oz), "com_B": out[6:9]}


def SoleForces(ft):
    """[cop_l (2), cop_r (2), force_z_l, force_z_r] from the F/T state (a list; the
    generic path's expressions on plain floats).
    """
    d = SENSOR_TO_SOLE_M
    values = []
    for k in (0, 6):
        tau_x, tau_y, _, f_x, f_y, fz = ft[k:k + 6]
        if fz > COP_FORCE_MIN_N:
            # Ground force at the sole point (x, y, −d) of the sensor frame: τ = p × f.
            values += [(-tau_y - d * f_x) / fz, (tau_x - d * f_y) / fz]
        else:
            values += [0.0 * fz, 0.0 * fz]  # undefined: [0, 0] (as np.zeros(2) * fz)
    return np.array(values + [ft[5], ft[11]])

def WrenchesInSupport(ft, R_BW, M_WFt):
    """[wrench_l (6), wrench_r (6)] in Σ_B from the F/T state (a list): per foot,
    R_B_ft = R_WBᵀ R_WFt, then R_B_ft τ and R_B_ft f.
    """
    out = []
    for k, M in enumerate(M_WFt):
        R_B_ft = _rows.Mul(R_BW, M)
        out += _rows.MulVec(R_B_ft, ft[6 * k:6 * k + 3])
        out += _rows.MulVec(R_B_ft, ft[6 * k + 3:6 * k + 6])
    return np.array(out)

def Truth(kin, support, platform_q_idx):
    """The truth vector (true_com_B is the com_B output); ``platform_q_idx``: the platform's
    joint positions in the plant state.
    """
    M_WWaist, M_WFt, p_sole = kin["M_WWaist"], kin["M_WFt"], kin["p_sole"]
    angles = kin["x"][platform_q_idx]
    roll, pitch = angles.tolist()
    # X_WP = [R_x(roll) R_y(pitch) | 0] (the plate pivots at the world origin), the
    # product written out (its structural zeros and ones are exact).
    cr, sr, cp, sp = math.cos(roll), math.sin(roll), math.cos(pitch), math.sin(pitch)
    R_WP = ((cp, 0.0, sp), (sr * sp, cr, -sr * cp), (-cr * sp, sr, cr * cp))
    n_P = (sp, -sr * cp, cr * cp)
    cos_tilts = [M_WWaist[2][2]] + [M[0][2] * n_P[0] + M[1][2] * n_P[1] + M[2][2] * n_P[2]
                                    for M in M_WFt]
    tilts = [math.acos(min(1.0, max(-1.0, c))) for c in cos_tilts]
    return np.concatenate((
        angles, kin["com_W"], support["com_B"], tilts[:1], _quat_float(M_WFt[0]),
        p_sole[0], _quat_float(M_WFt[1]), p_sole[1], tilts[1:], _quat_float(R_WP),
        (0.0, 0.0, 0.0)))


__all__ = ["COP_FORCE_MIN_N", "EstimatedNormal", "KinematicOutputs", "SENSOR_TO_SOLE_M",
           "SoleForces", "SupportFrame", "Truth", "WrenchesInSupport"]
