"""Private helpers of :mod:`coman_drake.robot.sensors`: the plant's index maps, the robot-only
kinematics of the float fast path, and small rotation helpers (plain floats where the float path
runs, the same IEEE results as the numpy expressions they replace).
"""

import math

import numpy as np
from pydrake.math import RotationMatrix, RotationMatrix_

from coman_drake.robot.kinematics_kernel import TreeKinematics
from coman_drake.robot.model import LEG_JOINT_NAMES, MakeComanPlant, RobotModelOf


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
    """The robot-only plant's compiled kinematics for the float sensor path (the platform
    pivots at the world origin, so robot poses in this plant equal those in the full plant).
    """

    def __init__(self, full_plant, robot_instance, ix):
        # The controller's model of the robot simulated (the whole body's arms welded at the
        # named pose the servos hold).
        self.plant = MakeComanPlant(model=RobotModelOf(full_plant, robot_instance))
        # The compiled kinematics on this plant's own positions [quaternion, p, legs in their
        # position order]: the waist's and the plates' poses (a body's own frame) and the COM.
        joints = sorted((self.plant.get_joint(i) for i in self.plant.GetJointIndices()
                         if self.plant.get_joint(i).num_positions() == 1),
                        key=lambda j: j.position_start())
        if [j.position_start() for j in joints] != list(range(7, 7 + len(joints))) or \
                self.plant.num_positions() != 7 + len(joints):
            raise ValueError("the robot-only plant's positions are not [quaternion, p, joints]")
        # Index maps into the full plant's state x = [q, v], computed once: the robot's
        # positions in this plant's order (the waist's 7, then its joints by name; the whole
        # body's arm joints are not among them), the waist's angular velocity ω_WB in W (its
        # floating-base velocities start with it) and the encoder readings [q_legs, v_legs].
        nq = full_plant.num_positions()
        waist = full_plant.GetBodyByName("waist", robot_instance)
        q_robot = np.concatenate([
            waist.floating_positions_start() + np.arange(7),
            [full_plant.GetJointByName(j.name(), robot_instance).position_start()
             for j in joints]]).astype(int)
        contiguous = np.array_equal(q_robot, np.arange(q_robot[0], q_robot[0] + q_robot.size))
        self.q_robot = slice(int(q_robot[0]), int(q_robot[-1]) + 1) if contiguous else q_robot
        self.w_waist = nq + waist.floating_velocities_start_in_v() + np.arange(3)
        self.joint_state = np.concatenate([ix.q_idx, ix.v_idx])
        self.kinematics = TreeKinematics(self.plant, joints,
                                         ("waist", "l_foot_plate", "r_foot_plate"))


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
