"""The COM IK's Newton solve for T = float, compiled (numba ``njit(cache=True)``): the same damped,
weighted, joint-limited Newton steps as the scalar-generic path of
:class:`~coman_drake.stabilizer.com_ik_solver.ComIkSolver` (which the AutoDiffXd path runs and
the tests hold it equal to), on the compiled kinematics of the robot's tree
(:mod:`coman_drake.robot.kinematics_kernel`), in one call per tick with no allocation in its
loop beyond numba's small temporaries.

The steps (the solver's docstrings give the method): the task error e (COM, each sole's rotation
log and position), its Jacobian J; per step the Gram matrix of W [e | J], the damping
λ = damping + μ·max(0, ‖W e‖ − r0)², the solve (JᵀWᵀWJ + λI) Δx = JᵀWᵀW e, joints whose step would
cross a limit fixed at it and the rest solved again, the step scaled to the joint and waist step
limits, the joints clamped.
"""

import math

import numpy as np

from coman_drake.robot.kinematics_kernel import TreeKinematicsKernel, njit

#: ``params`` layout of :func:`NewtonSolve`.
PARAM_NAMES = ("max_newton_steps", "min_newton_steps", "damping", "error_damping_threshold",
               "error_damping_gain", "max_joint_step_rad", "max_waist_step_m", "tolerance_m2",
               "tolerance_rad2", "stall_ratio", "at_limit_rad")
#: ``targets`` layout: p_BCom_B (3), R_BLsole (9, row-major), p_BLsole (3), R_BRsole (9), p (3).
TARGETS_SIZE = 27


@njit(cache=True)
def _RotationLog(R, out, o):
    """The rotation vector of R (3×3) into out[o:o + 3] (``scalar_math._RotationLog``)."""
    wx = 0.5 * (R[2, 1] - R[1, 2])
    wy = 0.5 * (R[0, 2] - R[2, 0])
    wz = 0.5 * (R[1, 0] - R[0, 1])
    c = 0.5 * (R[0, 0] + R[1, 1] + R[2, 2] - 1.0)
    s2 = wx * wx + wy * wy + wz * wz
    if s2 > 1e-14:
        s = math.sqrt(s2)
        f = math.atan2(s, c) / s
    elif c > 0.0:
        f = 1.0 + s2 / 6.0
    else:  # θ ≈ π: the axis from the symmetric part (R + I)/2 = a·aᵀ
        B = np.empty((3, 3))
        for i in range(3):
            for j in range(3):
                B[i, j] = 0.25 * (R[i, j] + R[j, i]) + (0.5 if i == j else 0.0)
        k = 0
        for i in range(1, 3):
            if B[i, i] > B[k, k]:
                k = i
        d = math.sqrt(max(B[k, k], 1e-300))
        a0, a1, a2 = B[0, k] / d, B[1, k] / d, B[2, k] / d
        if wx * a0 + wy * a1 + wz * a2 < 0.0:
            a0, a1, a2 = -a0, -a1, -a2
        out[o], out[o + 1], out[o + 2] = math.pi * a0, math.pi * a1, math.pi * a2
        return
    out[o], out[o + 1], out[o + 2] = f * wx, f * wy, f * wz


@njit(cache=True)
def _TaskError(qx, targets, tree, pose, J, work, e, R_err):
    """E (15) at qx; the Jacobian into J[:, 1:] (column 0 is left for e)."""
    ints, floats, subtree, frame_body, frame_pose = tree
    TreeKinematicsKernel(qx, ints, floats, subtree, frame_body, frame_pose, pose, J, 1, work)
    for i in range(3):
        e[i] = targets[i] - pose[i]
    for f in range(2):
        t, o = 3 + 12 * f, 3 + 12 * f  # target R, p at t, t + 9; pose R, p at o, o + 9
        for i in range(3):  # R_err = R_target · R_poseᵀ
            for j in range(3):
                R_err[i, j] = (targets[t + 3 * i] * pose[o + 3 * j]
                               + targets[t + 3 * i + 1] * pose[o + 3 * j + 1]
                               + targets[t + 3 * i + 2] * pose[o + 3 * j + 2])
        _RotationLog(R_err, e, 3 + 6 * f)
        for i in range(3):
            e[6 + 6 * f + i] = targets[t + 9 + i] - pose[o + 9 + i]


@njit(cache=True)
def _Converged(e, params):
    """(converged, ‖e‖²) against the tolerances (``ComIkSolver._Converged``)."""
    b = np.zeros(5)
    for k in range(5):
        b[k] = e[3 * k] ** 2 + e[3 * k + 1] ** 2 + e[3 * k + 2] ** 2
    tol_m2, tol_rad2 = params[7], params[8]
    converged = (b[0] <= tol_m2 and b[1] <= tol_rad2 and b[2] <= tol_m2 and b[3] <= tol_rad2
                 and b[4] <= tol_m2)
    return converged, b[0] + b[1] + b[2] + b[3] + b[4]


@njit(cache=True)
def _Damping(norm, params):
    excess = norm - params[3]
    if excess <= 0.0:
        return params[2]
    return params[2] + params[4] * excess * excess


@njit(cache=True)
def _Solve(A, b):
    """X with A x = b (Gaussian elimination with partial pivoting, as LAPACK's gesv)."""
    n = b.shape[0]
    M = A.copy()
    x = b.copy()
    for k in range(n):
        p = k
        for i in range(k + 1, n):
            if abs(M[i, k]) > abs(M[p, k]):
                p = i
        if p != k:
            for j in range(n):
                M[k, j], M[p, j] = M[p, j], M[k, j]
            x[k], x[p] = x[p], x[k]
        pivot = M[k, k]
        for i in range(k + 1, n):
            factor = M[i, k] / pivot
            if factor != 0.0:
                for j in range(k, n):
                    M[i, j] -= factor * M[k, j]
                x[i] -= factor * x[k]
    for k in range(n - 1, -1, -1):
        s = x[k]
        for j in range(k + 1, n):
            s -= M[k, j] * x[j]
        x[k] = s / M[k, k]
    return x


@njit(cache=True)
def _Normal(Jw, ew, damping):
    """(JwᵀJw + λI, Jwᵀ ew)."""
    n = Jw.shape[1]
    A = np.zeros((n, n))
    b = np.zeros(n)
    rows = Jw.shape[0]
    for i in range(n):
        for j in range(i, n):
            s = 0.0
            for r in range(rows):
                s += Jw[r, i] * Jw[r, j]
            A[i, j] = s
            A[j, i] = s
        A[i, i] += damping
        s = 0.0
        for r in range(rows):
            s += Jw[r, i] * ew[r]
        b[i] = s
    return A, b


@njit(cache=True)
def _StepScale(dx, params):
    largest = 0.0
    for i in range(3, dx.shape[0]):
        largest = max(largest, abs(dx[i]))
    waist = math.sqrt(dx[0] * dx[0] + dx[1] * dx[1] + dx[2] * dx[2])
    scale = 1.0
    if largest > params[5]:
        scale = params[5] / largest
    if waist * scale > params[6]:
        scale = params[6] / waist
    return scale


@njit(cache=True)
def _Crossing(x0, dx, lower, upper, fixed):
    """Joints (not fixed) whose step crosses a limit."""
    n = lower.shape[0]
    crossing = np.zeros(n, dtype=np.bool_)
    for i in range(n):
        v = x0[3 + i] + dx[3 + i]
        crossing[i] = (not fixed[3 + i]) and (v < lower[i] or v > upper[i])
    return crossing


@njit(cache=True)
def _Direction(x0, Jw, ew, lower, upper, params):
    """The step with the joints that would cross a limit fixed at it (``_Direction``)."""
    nx = x0.shape[0]
    damping = _Damping(math.sqrt(np.sum(ew * ew)), params)
    A, b = _Normal(Jw, ew, damping)
    dx = _Solve(A, b)
    fixed = np.zeros(nx, dtype=np.bool_)
    crossing = _Crossing(x0, dx, lower, upper, fixed)
    if np.any(crossing):
        d_F = np.zeros(nx)
        for _ in range(lower.shape[0]):
            for i in range(lower.shape[0]):
                if crossing[i]:
                    v = x0[3 + i] + dx[3 + i]
                    bound = lower[i] if v < lower[i] else upper[i]
                    fixed[3 + i] = True
                    d_F[3 + i] = bound - x0[3 + i]
            Jf = Jw.copy()
            for j in range(nx):
                if fixed[j]:
                    Jf[:, j] = 0.0
            r = ew.copy()
            for row in range(Jw.shape[0]):
                s = 0.0
                for j in range(nx):
                    s += Jw[row, j] * d_F[j]
                r[row] -= s
            A, b = _Normal(Jf, r, damping)
            dx = _Solve(A, b) + d_F
            crossing = _Crossing(x0, dx, lower, upper, fixed)
            if not np.any(crossing):
                break
    return dx, _StepScale(dx, params)


@njit(cache=True)
def _Step(x, e, J, weights, lower, upper, params):
    """One Newton step from x (in place) at the Jacobian J[:, 1:] of the last task error."""
    rows, nx = J.shape[0], x.shape[0]
    Jw = np.empty((rows, nx))
    ew = np.empty(rows)
    for r in range(rows):
        ew[r] = weights[r] * e[r]
        for j in range(nx):
            Jw[r, j] = weights[r] * J[r, 1 + j]
    damping = _Damping(math.sqrt(np.sum(ew * ew)), params)
    A, b = _Normal(Jw, ew, damping)
    dx = _Solve(A, b)
    finite = math.isfinite(np.sum(dx))
    fixed = np.zeros(nx, dtype=np.bool_)
    if not finite or np.any(_Crossing(x, dx, lower, upper, fixed)):
        dx, scale = _Direction(x, Jw, ew, lower, upper, params)
    else:
        scale = _StepScale(dx, params)
    for i in range(nx):
        x[i] += scale * dx[i]
    for i in range(lower.shape[0]):
        x[3 + i] = min(max(x[3 + i], lower[i]), upper[i])


@njit(cache=True)
def NewtonSolve(qx, targets, weights, lower, upper, params, tree, pose, J, work, result):
    """Damped Newton steps of the COM IK from the warm start in ``qx`` = [torso quaternion (4),
    x (15)], x updated in place; ``result`` = [residual, status (0 converged, 1 not converged,
    2 unreachable)] (``ComIkSolver.Solve``). ``tree`` is the kinematics kernel's packed arrays;
    ``pose``, ``J``, ``work`` its buffers.
    """
    x_prev = qx[4:].copy()
    x = qx[4:]
    rows = J.shape[0]
    e = np.empty(rows)
    R_err = np.empty((3, 3))
    _TaskError(qx, targets, tree, pose, J, work, e, R_err)
    converged, norm2 = _Converged(e, params)
    max_steps, min_steps = int(params[0]), int(params[1])
    converged = min_steps == 0 and converged
    e_before = np.empty(rows)
    stepped = False
    for step in range(max_steps):
        if converged and step >= min_steps:
            break
        _Step(x, e, J, weights, lower, upper, params)
        stepped = True
        e_before[:] = e
        _TaskError(qx, targets, tree, pose, J, work, e, R_err)
        converged, norm2 = _Converged(e, params)
    if not stepped:  # no step taken: a warm start set outside the limits is clamped
        for i in range(lower.shape[0]):
            x[3 + i] = min(max(x[3 + i], lower[i]), upper[i])
    residual = math.sqrt(norm2)
    if not math.isfinite(residual):  # a numerical failure: hold the previous solution
        x[:] = x_prev
        for i in range(lower.shape[0]):
            x[3 + i] = min(max(x[3 + i], lower[i]), upper[i])
        result[0], result[1] = np.inf, 2.0
        return
    result[0] = residual
    if converged:
        result[1] = 0.0
        return
    at_limit = False
    for i in range(lower.shape[0]):
        if x[3 + i] <= lower[i] + params[10] or x[3 + i] >= upper[i] - params[10]:
            at_limit = True
    stalled = False
    if stepped:
        now = np.sum((weights * e) ** 2)
        before = np.sum((weights * e_before) ** 2)
        stalled = now >= params[9] ** 2 * before
    result[1] = 2.0 if (at_limit or stalled) else 1.0


__all__ = ["NewtonSolve", "PARAM_NAMES", "TARGETS_SIZE"]
