"""Private helpers of :mod:`coman_drake.robot.sensors`: the plant's index maps, the robot-only
kinematics of the float fast path, and small rotation helpers (plain floats where the float path
runs, the same IEEE results as the numpy expressions they replace).
"""

import math

import numpy as np
from pydrake.math import RotationMatrix, RotationMatrix_

from coman_drake.robot.model import LEG_JOINT_NAMES, MakeComanPlant


class _PlantIndices:
    """What the sensor block needs to know about the plant (computed once, scalar-independent)."""

    def __init__(self, plant, robot_instance, platform_instance):
        self.waist = int(plant.GetBodyByName("waist", robot_instance).index())
        self.plate_l = int(plant.GetBodyByName("l_foot_plate", robot_instance).index())
        self.plate_r = int(plant.GetBodyByName("r_foot_plate", robot_instance).index())
        self.weld_l = int(plant.GetJointByName("l_ft_weld", robot_instance).index())
        self.weld_r = int(plant.GetJointByName("r_ft_weld", robot_instance).index())
        self.platform_plate = int(plant.GetBodyByName("platform_plate", platform_instance).index())
        joints = [plant.GetJointByName(n, robot_instance) for n in LEG_JOINT_NAMES]
        self.q_idx = np.array([j.position_start() for j in joints])
        self.v_idx = np.array([j.velocity_start() for j in joints]) + plant.num_positions()
        self.platform_q_idx = np.array([plant.GetJointByName(n, platform_instance).position_start()
                                        for n in ("platform_roll", "platform_pitch")])
        bodies = plant.GetBodyIndices(robot_instance)
        self.bodies = np.array([int(b) for b in bodies])
        self.masses = np.array([plant.get_body(b).default_mass() for b in bodies])
        self.coms = np.array([plant.get_body(b).default_com() for b in bodies])
        self.total_mass = float(self.masses.sum())


class _RobotKinematics:
    """A robot-only plant and context for the float sensor path (the platform pivots at the
    world origin, so robot poses in this plant equal those in the full plant).
    """

    def __init__(self, full_plant, robot_instance, ix):
        self.plant = MakeComanPlant()
        self.context = self.plant.CreateDefaultContext()
        self.waist = self.plant.GetBodyByName("waist")
        self.plates = [self.plant.GetBodyByName("l_foot_plate"),
                       self.plant.GetBodyByName("r_foot_plate")]
        # Index maps into the full plant's state x = [q, v], computed once: the robot's
        # positions (in this plant's order, as GetPositionsFromArray gives them), the waist's
        # angular velocity ω_WB in W (its floating-base velocities start with it) and the
        # encoder readings [q_legs, v_legs].
        nq, nv = full_plant.num_positions(), full_plant.num_velocities()
        q_robot = full_plant.GetPositionsFromArray(
            robot_instance, np.arange(nq, dtype=float)).astype(int)
        contiguous = np.array_equal(q_robot, np.arange(q_robot[0], q_robot[0] + q_robot.size))
        self.q_robot = slice(int(q_robot[0]), int(q_robot[-1]) + 1) if contiguous else q_robot
        v_robot = full_plant.GetVelocitiesFromArray(
            robot_instance, np.arange(nv, dtype=float)).astype(int) + nq
        self.w_waist = v_robot[:3]
        self.joint_state = np.concatenate([ix.q_idx, ix.v_idx])


def _rot(X):
    return X.rotation().matrix()


def _quat(R_matrix, T):
    """Quaternion [w, x, y, z] (w >= 0) of a rotation matrix."""
    if T is float:
        return np.array(_quat_float(R_matrix.tolist()))
    q = RotationMatrix_[T](R_matrix).ToQuaternion()
    return np.array([q.w(), q.x(), q.y(), q.z()])


def _quat_float(rows):
    """``_quat`` of a float matrix given as 3 rows of plain floats (``R.tolist()``; a fourth
    column, as in ``GetAsMatrix34().tolist()``, is ignored), as a list: the same formula on
    plain floats (the same IEEE results), without numpy's per-element overhead.
    """
    r0, r1, r2 = rows
    tr = r0[0] + r1[1] + r2[2]
    if tr != tr:  # NaN rows (no kinematics without every encoder): no orientation
        return [math.nan] * 4
    if tr > 0.0:
        s = 2.0 * math.sqrt(tr + 1.0)
        return [0.25 * s, (r2[1] - r1[2]) / s, (r0[2] - r2[0]) / s, (r1[0] - r0[1]) / s]
    q = RotationMatrix(np.array([r[:3] for r in rows])).ToQuaternion()
    return [q.w(), q.x(), q.y(), q.z()]


def _cross(a, b):
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2],
                     a[0] * b[1] - a[1] * b[0]])


def _normalize(v):
    return v / np.sqrt(v @ v)


def _LatencyTurn(M_WWaist, M_WFt, history, fz_l, fz_r, force_min_N=10.0):
    """The rotation Δ (3×3, in W) that brings a late IMU attitude up to date by leg odometry.

    The IMU reports the waist's attitude of n ticks ago, R_WWaist(t − n); the encoders give each
    foot's orientation in the waist frame now and n ticks ago (``history``: the rows of
    R_WaistFt(t − n), left then right). A foot at rest in W over those n ticks (flat on the
    plate, or turning slowly about an edge) fixes R_WFt, so
    R_WWaist(t) = R_WWaist(t − n) · R_WaistFt(t − n) · R_WaistFt(t)ᵀ. Each foot gives such a
    correction, weighted by its normal force ``fz_l``, ``fz_r`` (N; a swinging foot, unloaded,
    does not count; with less than ``force_min_N`` in all, both count equally); the blend is
    projected back onto a rotation (SVD). Returned in W about the waist:
    Δ = R_WWaist(t − n) · ΔR · R_WWaist(t − n)ᵀ, so the up-to-date kinematics are the late ones
    turned by Δ about the waist origin (:func:`_TurnAboutWaist`).

    ``M_WWaist`` and ``M_WFt`` are poses as 3 rows [R | p] computed with the late attitude.
    """
    R_W = np.array(M_WWaist)[:, :3]
    weights = [max(f, 0.0) if math.isfinite(f) else 0.0 for f in (fz_l, fz_r)]
    if sum(weights) < force_min_N:
        weights = [1.0, 1.0]
    blend = np.zeros((3, 3))
    for k, (M, w) in enumerate(zip(M_WFt, weights)):
        R_now = R_W.T @ np.array(M)[:, :3]  # R_WaistFt(t)
        R_old = np.asarray(history[9 * k:9 * k + 9]).reshape(3, 3)
        blend += w * (R_old @ R_now.T)
    u, _, vt = np.linalg.svd(blend)
    turn = u @ vt
    if np.linalg.det(turn) < 0.0:  # (never for a blend of near-identity rotations)
        turn = u @ np.diag([1.0, 1.0, -1.0]) @ vt
    return R_W @ turn @ R_W.T


def _TurnAboutWaist(turn, M_WWaist, M_WFt, com_W):
    """The poses (3 rows [R | p]) and the COM (3), turned by ``turn`` about the waist origin."""
    p_w = np.array([row[3] for row in M_WWaist])

    def pose(M):
        M = np.array(M)
        return np.hstack([turn @ M[:, :3], (p_w + turn @ (M[:, 3] - p_w))[:, None]]).tolist()

    com = (p_w + turn @ (np.asarray(com_W) - p_w)).tolist()
    return pose(M_WWaist), [pose(M) for M in M_WFt], com
