"""The Newton solver of the COM inverse kinematics (:mod:`coman_drake.stabilizer.com_inverse_kinematics`).

``ComIkSolver`` holds the robot-only plant (and, for AutoDiffXd, its conversion), the index maps
and the joint limits, and takes the damped, weighted Newton steps of one tick:

    unknowns  x = [p_BWaist_B (3, m), q_legs (12, rad, actuator order)]          (15)
    tasks     e = [p_BCom_B error (3, m),
                   l_sole rotation error (3, rad), l_sole position error (3, m),
                   r_sole rotation error (3, rad), r_sole position error (3, m)]     (15)

on Drake's own Jacobians (``CalcJacobianCenterOfMassTranslationalVelocity``,
``CalcJacobianSpatialVelocity``) for AutoDiffXd, and for float on the compiled kernel of the
robot's tree (:class:`~coman_drake.robot.kinematics_kernel.TreeKinematics`, equal to the
plant's to 1e-12; one call gives the COM, both sole poses and the 15 × 15 Jacobian). The
method, its scalar types and its limits are documented on
:class:`~coman_drake.stabilizer.com_inverse_kinematics.ComInverseKinematics`; the block shell
owns the ports, the state and the tick, and calls :meth:`ComIkSolver.Targets`,
:meth:`ComIkSolver.Solve` and :meth:`ComIkSolver.Clamp`.
"""

import math

import numpy as np
import pydrake.math as pydrake_math
from pydrake.autodiffutils import AutoDiffXd, InitializeAutoDiff
from pydrake.math import RigidTransform
from pydrake.multibody.tree import JacobianWrtVariable

from coman_drake._internal.scalar_math import (
    _AsSlice,
    _AutoDiffValue,
    _FloatValue,
    _Norm2,
    _QuaternionToRotation,
    _QuaternionToRows,
    _RotationLog,
    _SolveLinear,
    _SplitAutoDiff,
)
from coman_drake.robot.kinematics_kernel import TreeKinematics
from coman_drake.robot.model import LEG_JOINT_NAMES, NUM_LEG_JOINTS, LegJoints, SetStandingState
from coman_drake.stabilizer._com_ik_kernel import TARGETS_SIZE, NewtonSolve

#: ``ik_status`` values.
IK_STATUS_CONVERGED = 0
IK_STATUS_NOT_CONVERGED = 1
IK_STATUS_UNREACHABLE = 2

NUM_UNKNOWNS = 3 + NUM_LEG_JOINTS  # waist position + leg joints
_NUM_TASKS = 15  # COM (3) + two sole poses (6 + 6)
_AT_LIMIT_RAD = 1e-12  # a joint this close to a limit counts as "at the limit" (ik_status)
_MIN_QUATERNION_NORM = 1e-6
_STALL_RATIO = 0.99  # a step that leaves > 99 % of the weighted error means "stalled"


class ComIkSolver:
    """Warm-started damped Newton steps of the COM IK, on a float or AutoDiffXd plant.

    Args:
        plant: the float robot-only plant (``MakeComanPlant()``), finalised and checked by the
            block; its world frame is Σ_B.
        params: the block's ``ComInverseKinematicsParams`` (validated).
        is_autodiff: take the steps on ``plant.ToAutoDiffXd()`` and differentiate them.

    Note: one plant context per solver (not per Context) for speed. Each calculation sets all
    plant positions first, so results never depend on history, but two threads must not use the
    same solver at once.
    """

    def __init__(self, plant, params, is_autodiff: bool):
        self._plant = plant
        self._params = params
        self._is_autodiff = bool(is_autodiff)
        self._value = _AutoDiffValue if self._is_autodiff else _FloatValue
        self._sqrt = pydrake_math.sqrt if self._is_autodiff else math.sqrt
        self._atan2 = pydrake_math.atan2 if self._is_autodiff else math.atan2
        self._dtype = object if self._is_autodiff else float
        self._plant_T = plant.ToAutoDiffXd() if self._is_autodiff else plant
        self._context_T = self._plant_T.CreateDefaultContext()
        self._world_T = self._plant_T.world_frame()
        self._sole_l_T = self._plant_T.GetFrameByName("l_sole")
        self._sole_r_T = self._plant_T.GetFrameByName("r_sole")
        zero = AutoDiffXd(0.0) if self._is_autodiff else 0.0
        self._p_zero = np.array([zero, zero, zero], dtype=object if self._is_autodiff
                                else float)

        # Index maps (positions [quaternion, p_WB, legs]; velocities [ω, v, legs]).
        waist = plant.GetBodyByName("waist")
        q0, v0 = waist.floating_positions_start(), waist.floating_velocities_start_in_v()
        joints = LegJoints(plant)
        self._q_quaternion = np.arange(q0, q0 + 4)
        self._q_waist = np.arange(q0 + 4, q0 + 7)
        self._q_legs = np.array([j.position_start() for j in joints])
        v_columns = np.concatenate([np.arange(v0 + 3, v0 + 6),
                                    [j.velocity_start() for j in joints]]).astype(int)
        self._v_columns = _AsSlice(v_columns)
        # Slices where the index runs are contiguous (they are for MakeComanPlant()).
        self._q_x = _AsSlice(np.concatenate([self._q_waist, self._q_legs]))
        self._q_quaternion = _AsSlice(self._q_quaternion)
        self._q_template = np.zeros(plant.num_positions(), dtype=self._dtype)

        margin = self._params.joint_limit_margin_rad
        lower = plant.GetPositionLowerLimits()[self._q_legs] + margin
        upper = plant.GetPositionUpperLimits()[self._q_legs] - margin
        knees = [i for i, name in enumerate(LEG_JOINT_NAMES) if name.endswith("KneeSag")]
        lower[knees] = np.maximum(lower[knees], self._params.knee_min_rad)
        if np.any(lower >= upper):
            name = LEG_JOINT_NAMES[int(np.argmax(lower >= upper))]
            raise ValueError(f"ComInverseKinematicsParams.joint_limit_margin_rad = {margin} "
                             f"and knee_min_rad = {self._params.knee_min_rad}: leave no "
                             f"range for joint {name}")
        self._lower, self._upper = lower, upper
        self._lower_list, self._upper_list = lower.tolist(), upper.tolist()
        self._lower_at, self._upper_at = lower + _AT_LIMIT_RAD, upper - _AT_LIMIT_RAD
        self._tolerance2 = np.array([self._params.tolerance_m, self._params.tolerance_rad,
                                     self._params.tolerance_m, self._params.tolerance_rad,
                                     self._params.tolerance_m]) ** 2
        self._tolerance_m2 = float(self._tolerance2[0])
        self._tolerance_rad2 = float(self._tolerance2[1])
        self._kV = JacobianWrtVariable.kV
        self._weights = np.ones(_NUM_TASKS)
        self._weights[3:] = self._params.foot_weight
        self._weights_column = self._weights[:, None].copy()  # W as a 15×1 column
        # (sole quaternion targets [l; r], their rotation matrices) of the last float tick.
        self._sole_rotations = (None, None)
        # T = float: the compiled kinematics and Newton solve, the input [torso quaternion, x]
        # and the Jacobian buffer [· | J_x] (column 0 is the kernel's spare).
        self._kinematics = None
        if not self._is_autodiff:
            self._kinematics = TreeKinematics(plant, joints, ("l_sole", "r_sole"))
            self._qx = np.zeros(4 + NUM_UNKNOWNS)
            self._J_kernel = np.zeros((_NUM_TASKS, 1 + NUM_UNKNOWNS))
            k = self._kinematics
            self._tree = (k.ints, k.floats, k.subtree, k.frame_body, k.frame_pose)
            self._targets = np.zeros(TARGETS_SIZE)
            self._result = np.zeros(2)
            p = self._params
            self._kernel_params = np.array([
                p.max_newton_steps, p.min_newton_steps, p.damping, p.error_damping_threshold,
                p.error_damping_gain, p.max_joint_step_rad, p.max_waist_step_m,
                self._tolerance_m2, self._tolerance_rad2, _STALL_RATIO, _AT_LIMIT_RAD],
                dtype=float)

    def StandingWarmStart(self, q_legs):
        """The warm start [p_BWaist_B (3, m), q_legs (12, rad)] of ``SetStandingState`` with the
        soles' midpoint at the Σ_B origin, for the leg angles ``q_legs``.
        """
        context = self._plant.CreateDefaultContext()
        SetStandingState(self._plant, context, q_legs, RigidTransform())
        q = self._plant.GetPositions(context)
        return np.concatenate([q[self._q_waist], q[self._q_legs]])

    def Targets(self, com, torso, pose_l, pose_r):
        """Normalised targets, or None when an input is non-finite or a quaternion is ~0.

        Returns (p_BCom_B, unit torso quaternion, R_BLsole, p_BLsole_B, R_BRsole, p_BRsole_B);
        for T = float the positions are lists and the rotations rows of plain floats
        (``_SolveFloat``).
        """
        value = self._value
        if self._is_autodiff:
            raw = np.concatenate([com, torso, pose_l, pose_r])
            if not np.all(np.isfinite(np.array([v.value() for v in raw]))):
                return None
            quaternions = (torso.tolist(), pose_l[:4].tolist(), pose_r[:4].tolist())
        else:  # plain floats: the same test, without numpy's per-call overhead
            com, torso = com.tolist(), torso.tolist()
            raw_l, raw_r = pose_l.tolist(), pose_r.tolist()
            if not all(map(math.isfinite, com + torso + raw_l + raw_r)):
                return None
            if raw_l[:4] + raw_r[:4] == self._sole_rotations[0]:
                # The sole orientation targets of the last float tick (constant while
                # standing): their rotation matrices, a pure function of these 8 numbers.
                R_l, R_r = self._sole_rotations[1]
                w, x, y, z = torso
                norm2 = w * w + x * x + y * y + z * z
                if not norm2 > _MIN_QUATERNION_NORM ** 2:
                    return None
                inverse = 1.0 / math.sqrt(norm2)
                return (com, [w * inverse, x * inverse, y * inverse, z * inverse],
                        R_l, raw_l[4:], R_r, raw_r[4:])
            quaternions = (torso, raw_l[:4], raw_r[:4])
            pose_l, pose_r = raw_l, raw_r
        units = []
        for q in quaternions:
            w, x, y, z = q
            norm2 = w * w + x * x + y * y + z * z
            if not value(norm2) > _MIN_QUATERNION_NORM ** 2:
                return None
            inverse = 1.0 / self._sqrt(norm2)
            units.append((w * inverse, x * inverse, y * inverse, z * inverse))
        if self._is_autodiff:
            R_l, R_r = _QuaternionToRotation(units[1]), _QuaternionToRotation(units[2])
            return (com, np.array(units[0], dtype=self._dtype), R_l, pose_l[4:], R_r,
                    pose_r[4:])
        # T = float: rows of plain floats (tuples: immutable, shared by later ticks).
        R_l, R_r = _QuaternionToRows(units[1]), _QuaternionToRows(units[2])
        self._sole_rotations = (pose_l[:4] + pose_r[:4], (R_l, R_r))
        return (com, list(units[0]), R_l, pose_l[4:], R_r, pose_r[4:])

    def Solve(self, x_prev, targets):
        """Damped Newton steps from ``x_prev``; returns (x, residual, status)."""
        if not self._is_autodiff:
            return self._SolveFloat(x_prev, targets)
        p = self._params
        q_full = self._q_template.copy()
        q_full[self._q_quaternion] = targets[1]
        x = x_prev
        e = self._TaskError(q_full, x, targets)
        e_value = self._Values(e)
        e_before = None
        converged = p.min_newton_steps == 0 and self._Converged(e_value)
        for step in range(p.max_newton_steps):
            if converged and step >= p.min_newton_steps:
                break
            x = self._Step(x, self._TaskJacobian(), e)
            e = self._TaskError(q_full, x, targets)
            e_before, e_value = e_value, self._Values(e)
            converged = self._Converged(e_value)
        if x is x_prev:  # no step taken: a warm start set outside the limits is clamped
            x = self.Clamp(x)
        residual = math.sqrt(float(e_value @ e_value))
        if not math.isfinite(residual):  # a numerical failure: hold the previous solution
            return self.Clamp(x_prev), np.inf, IK_STATUS_UNREACHABLE
        if converged:
            return x, residual, IK_STATUS_CONVERGED
        legs = self._Values(x[3:])
        at_limit = np.any(legs <= self._lower_at) or np.any(legs >= self._upper_at)
        w = self._weights
        stalled = e_before is not None and \
            _Norm2(w * e_value) >= _STALL_RATIO ** 2 * _Norm2(w * e_before)
        unreachable = at_limit or stalled
        return x, residual, IK_STATUS_UNREACHABLE if unreachable else IK_STATUS_NOT_CONVERGED

    def _SolveFloat(self, x_prev, targets):
        """``Solve`` for T = float: the same steps and decisions in one compiled call
        (:func:`~coman_drake.stabilizer._com_ik_kernel.NewtonSolve`, on the compiled
        kinematics).
        """
        com, torso, R_l, p_l, R_r, p_r = targets
        t = self._targets
        t[0:3] = com
        t[3:12] = R_l[0] + R_l[1] + R_l[2]
        t[12:15] = p_l
        t[15:24] = R_r[0] + R_r[1] + R_r[2]
        t[24:27] = p_r
        qx = self._qx
        qx[:4] = torso
        qx[4:] = x_prev
        k = self._kinematics
        NewtonSolve(qx, t, self._weights, self._lower, self._upper, self._kernel_params,
                    self._tree, k.out, self._J_kernel, k.work, self._result)
        residual, status = self._result.tolist()
        return qx[4:].copy(), residual, int(status)

    def _Values(self, a):
        return np.array([v.value() for v in a]) if self._is_autodiff else a

    def _Converged(self, e):
        # Squared norms of [COM, l rotation, l position, r rotation, r position] errors
        # against _tolerance2 (each 3-block summed on plain floats, in order).
        s = (e * e).tolist()
        tol_m2, tol_rad2 = self._tolerance_m2, self._tolerance_rad2
        return (s[0] + s[1] + s[2] <= tol_m2 and s[3] + s[4] + s[5] <= tol_rad2
                and s[6] + s[7] + s[8] <= tol_m2 and s[9] + s[10] + s[11] <= tol_rad2
                and s[12] + s[13] + s[14] <= tol_m2)

    def _TaskError(self, q_full, x, targets):
        """Sets the plant positions to (torso, x); returns the 15 task errors (AutoDiffXd: the
        float solve runs compiled, :meth:`_SolveFloat`).
        """
        com, _, R_l, p_l, R_r, p_r = targets
        plant, context = self._plant_T, self._context_T
        q_full[self._q_x] = x
        plant.SetPositions(context, q_full)
        p_com = plant.CalcCenterOfMassPositionInWorld(context)
        X_l = self._sole_l_T.CalcPoseInWorld(context).GetAsMatrix34()
        X_r = self._sole_r_T.CalcPoseInWorld(context).GetAsMatrix34()
        e = np.empty(_NUM_TASKS, dtype=self._dtype)
        e[0:3] = com - p_com
        e[3:6] = _RotationLog(R_l @ X_l[:, :3].T, self._sqrt, self._atan2, self._value)
        e[6:9] = p_l - X_l[:, 3]
        e[9:12] = _RotationLog(R_r @ X_r[:, :3].T, self._sqrt, self._atan2, self._value)
        e[12:15] = p_r - X_r[:, 3]
        return e

    def _TaskJacobian(self):
        """15×15 ∂(task)/∂x at the positions set by the last ``_TaskError`` (AutoDiffXd)."""
        plant, context, world, kV = self._plant_T, self._context_T, self._world_T, self._kV
        J = np.empty((_NUM_TASKS, self._plant_T.num_velocities()), dtype=self._dtype)
        J[0:3] = plant.CalcJacobianCenterOfMassTranslationalVelocity(context, kV, world,
                                                                     world)
        J[3:9] = plant.CalcJacobianSpatialVelocity(context, kV, self._sole_l_T,
                                                   self._p_zero, world, world)
        J[9:15] = plant.CalcJacobianSpatialVelocity(context, kV, self._sole_r_T,
                                                    self._p_zero, world, world)
        return J[:, self._v_columns]

    def _Direction(self, x0, Jw, ew):
        """The damped, weighted Newton step on values, respecting the joint limits.

        ``Jw`` = W J and ``ew`` = W e come weighted. The step solves A·Δx_free = Jfᵀ r with
        A = JfᵀJf + λI (λ from ``_Damping``): joints whose step would cross a limit are
        fixed to reach it exactly (their step d_F = limit − x), Jf is W J with their columns
        zeroed and r = W e − W J d_F; this repeats until no free joint crosses. Δx = Δx_free
        + d_F is continuous as a joint approaches its limit. Finally ``scale`` ≤ 1 limits
        the step length.

        Returns (Δx, scale, binding, Jf, A, r, fixed, d_F): ``binding`` names the step limit
        that set ``scale`` (None, "joint" or "waist"); ``fixed`` is the mask of fixed
        unknowns (None when there are none).
        """
        p = self._params
        damping = self._Damping(ew)[0]
        A = Jw.T @ Jw
        A.flat[::NUM_UNKNOWNS + 1] += damping  # + λI (the same sums as adding λ·eye)
        dx = _SolveLinear(A, Jw.T @ ew)
        Jf, r, fixed, d_F = Jw, ew, None, None
        new = x0[3:] + dx[3:]
        crossing = (new < self._lower) | (new > self._upper)
        if np.count_nonzero(crossing):  # (cheaper than crossing.any())
            fixed = np.zeros(NUM_UNKNOWNS, dtype=bool)
            d_F = np.zeros(NUM_UNKNOWNS)
            for _ in range(NUM_LEG_JOINTS):
                legs = np.flatnonzero(crossing)
                bound = np.where(new[legs] < self._lower[legs], self._lower[legs],
                                 self._upper[legs])
                fixed[3 + legs] = True
                d_F[3 + legs] = bound - x0[3 + legs]
                Jf = Jw * (~fixed)
                r = ew - Jw @ d_F
                A = Jf.T @ Jf
                A.flat[::NUM_UNKNOWNS + 1] += damping
                dx = _SolveLinear(A, Jf.T @ r) + d_F
                new = x0[3:] + dx[3:]
                crossing = ~fixed[3:] & ((new < self._lower) | (new > self._upper))
                if not np.count_nonzero(crossing):
                    break
        largest_joint = float(np.abs(dx[3:]).max())
        waist_step = math.sqrt(float(dx[:3] @ dx[:3]))
        scale, binding = 1.0, None
        if largest_joint > p.max_joint_step_rad:
            scale, binding = p.max_joint_step_rad / largest_joint, "joint"
        if waist_step * scale > p.max_waist_step_m:
            scale, binding = p.max_waist_step_m / waist_step, "waist"
        return dx, scale, binding, Jf, A, r, fixed, d_F

    def _Damping(self, ew):
        """λ = damping + μ·max(0, ‖W e‖ − r0)² and the factor g with dλ = g·(ew·d(ew))."""
        return self._DampingFromNorm(math.sqrt(float(ew @ ew)))

    def _DampingFromNorm(self, norm):
        """``_Damping`` given ‖W e‖."""
        p = self._params
        excess = norm - p.error_damping_threshold
        if excess <= 0.0:
            return p.damping, 0.0
        return p.damping + p.error_damping_gain * excess ** 2, \
            2.0 * p.error_damping_gain * excess / norm

    def _Step(self, x, J, e):
        """One damped Newton step from x within the joint limits (see ``_Direction``)."""
        w = self._weights
        if not self._is_autodiff:
            dx, scale = self._Direction(x, self._weights_column * J, w * np.asarray(e))[:2]
            return self.Clamp(x + scale * dx, copy=False)
        (J0, dJ), (e0, de), (x0, dx0) = _SplitAutoDiff(J), _SplitAutoDiff(e), \
            _SplitAutoDiff(x)
        k = max(dJ.shape[-1], de.shape[-1], dx0.shape[-1])
        dJ = np.pad(dJ, ((0, 0), (0, 0), (0, k - dJ.shape[-1]))) * w[:, None, None]
        de = np.pad(de, ((0, 0), (0, k - de.shape[-1]))) * w[:, None]
        dx0 = np.pad(dx0, ((0, 0), (0, k - dx0.shape[-1])))
        Jw, ew = w[:, None] * J0, w * e0
        dx, scale, binding, Jf, A, r, fixed, d_F = self._Direction(x0, Jw, ew)
        # Exact derivative of A·Δx_free = Jfᵀ r: d(Δx_free) = A⁻¹ (d(Jfᵀ r) − dA·Δx_free)
        # with dA = dJfᵀ Jf + Jfᵀ dJf + dλ·I (dλ from ``_Damping``), dJf = d(W J) on the
        # free columns, dr = d(W e) − d(W J)·d_F − W J·d(d_F) and d(d_F) = −dx on the fixed
        # unknowns. Branch decisions (which joints are fixed, which limit binds) use values.
        dr = de
        d_step_fixed = np.zeros((NUM_UNKNOWNS, k))
        dJf = dJ
        dx_free = dx
        if fixed is not None:
            d_step_fixed[fixed] = -dx0[fixed]
            dJf = dJ * (~fixed)[None, :, None]
            dr = de - np.einsum("ijn,j->in", dJ, d_F) - Jw @ d_step_fixed
            dx_free = dx - d_F
        d_damping = self._Damping(ew)[1] * (ew @ de)
        dA_dx = np.einsum("jin,j->in", dJf, Jf @ dx_free) + \
            Jf.T @ np.einsum("jkn,k->jn", dJf, dx_free) + np.outer(dx_free, d_damping)
        db = np.einsum("jin,j->in", dJf, r) + Jf.T @ dr
        d_dx = np.linalg.solve(A, db - dA_dx) + d_step_fixed
        # The step limit scale = limit/|Δx_i| or limit/‖Δx_waist‖ is differentiated too.
        if binding == "joint":
            i = 3 + int(np.argmax(np.abs(dx[3:])))
            d_scale = -scale / dx[i] * d_dx[i]
        elif binding == "waist":
            d_scale = -scale / (dx[:3] @ dx[:3]) * (dx[:3] @ d_dx[:3])
        else:
            d_scale = np.zeros(k)
        step = InitializeAutoDiff(scale * dx, scale * d_dx + np.outer(dx, d_scale))
        return self.Clamp(x + step.reshape(-1))

    def Clamp(self, x, copy=True):
        """Returns x with the joints clamped to the limits (after a step: round-off only).

        ``copy=False`` (float only) clamps a freshly computed x in place.
        """
        if not self._is_autodiff:
            if copy:
                x = x.copy()
            legs = x[3:]
            np.maximum(legs, self._lower, out=legs)
            np.minimum(legs, self._upper, out=legs)
            return x
        x = x.copy()
        for i in range(3, NUM_UNKNOWNS):
            v = x[i].value()
            if v < self._lower[i - 3]:
                x[i] = AutoDiffXd(self._lower[i - 3])
            elif v > self._upper[i - 3]:
                x[i] = AutoDiffXd(self._upper[i - 3])
        return x


__all__ = ["ComIkSolver", "IK_STATUS_CONVERGED", "IK_STATUS_NOT_CONVERGED", "IK_STATUS_UNREACHABLE",
           "NUM_UNKNOWNS"]
