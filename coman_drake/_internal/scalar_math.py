"""Scalar-generic helpers of the COM IK's Newton solver (``stabilizer.com_ik_solver``):
quaternions to rotations, the rotation log, small linear solves and AutoDiffXd splitting; they
work on floats and AutoDiffXd alike.
"""

import math

import numpy as np


def _QuaternionToRotation(q):
    """3×3 rotation matrix (numpy) of a unit quaternion [w, x, y, z] (float or AutoDiffXd)."""
    w, x, y, z = q
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


def _RotationLog(R, sqrt, atan2, value):
    """Rotation vector ω (|ω| = angle ≤ π) with R = exp([ω]×), smooth through the identity.

    Scalar-generic: ``sqrt``/``atan2`` are ``math``'s for floats and ``pydrake.math``'s for
    AutoDiffXd; ``value`` maps a scalar to its float value and is used for branch decisions only
    (the AutoDiffXd derivative is that of the branch taken). ``R`` is a 3×3 array or its 3 rows
    as lists. Returns a tuple of 3 scalars.
    """
    rows = R.tolist() if isinstance(R, np.ndarray) else R
    (r00, r01, r02), (r10, r11, r12), (r20, r21, r22) = rows
    wx, wy, wz = 0.5 * (r21 - r12), 0.5 * (r02 - r20), 0.5 * (r10 - r01)  # sinθ·axis
    c = 0.5 * (r00 + r11 + r22 - 1.0)  # cosθ
    s2 = wx * wx + wy * wy + wz * wz
    if value(s2) > 1e-14:
        s = sqrt(s2)
        f = atan2(s, c) / s
    elif value(c) > 0.0:
        f = 1.0 + s2 / 6.0  # θ/sinθ = 1 + θ²/6 + O(θ⁴)
    else:  # θ ≈ π: the axis from the symmetric part, (R + I)/2 = a·aᵀ (values only)
        B = np.array([[value(r) for r in row] for row in rows])
        B = 0.25 * (B + B.T) + 0.5 * np.eye(3)
        i = int(np.argmax(np.diag(B)))
        axis = B[:, i] / np.sqrt(max(B[i, i], 1e-300))
        if value(wx) * axis[0] + value(wy) * axis[1] + value(wz) * axis[2] < 0.0:
            axis = -axis
        return (np.pi * axis[0] + 0.0 * wx, np.pi * axis[1] + 0.0 * wy,
                np.pi * axis[2] + 0.0 * wz)
    return (f * wx, f * wy, f * wz)


def _Norm2(v):
    return float(v @ v)


def _QuaternionToRows(q):
    """``_QuaternionToRotation`` as 3 rows of plain floats (the same expressions)."""
    w, x, y, z = q
    return ((1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)),
            (2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)),
            (2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)))


try:  # the LAPACK gufunc behind np.linalg.solve (numpy 1.x and 2.x)
    from numpy.linalg import _umath_linalg as _UMATH_LINALG
    _SOLVE1 = _UMATH_LINALG.solve1
except (ImportError, AttributeError):  # pragma: no cover - another numpy layout
    _SOLVE1 = None


def _SolveLinear(A, b):
    """``np.linalg.solve(A, b)`` for a float square A and vector b, bit for bit, ~3× faster.

    np.linalg.solve spends most of its ~6 µs on a 15×15 system in Python-level checks and an
    ``errstate`` context; this calls the same LAPACK gufunc directly. A non-finite result (a
    singular or non-finite A; never the case for the damped, positive definite A here) is
    recomputed by np.linalg.solve itself, so errors and NaNs are exactly those of numpy.
    """
    if _SOLVE1 is not None:
        x = _SOLVE1(A, b)
        if math.isfinite(x @ x):  # every entry finite (an overflow only costs the fallback)
            return x
    return np.linalg.solve(A, b)


def _AsSlice(indices):
    """A slice equal to an increasing run of consecutive indices (faster to index with), else
    the index array itself.
    """
    indices = np.asarray(indices, dtype=int)
    if indices.size and np.array_equal(indices, np.arange(indices[0], indices[-1] + 1)):
        return slice(int(indices[0]), int(indices[-1]) + 1)
    return indices


def _AutoDiffValue(x):
    return x.value()


def _FloatValue(x):
    return x


def _SplitAutoDiff(a):
    """(values, gradients) of an AutoDiffXd array; gradients have shape a.shape + (k,)."""
    flat = np.asarray(a).reshape(-1)
    values = np.array([v.value() for v in flat])
    derivatives = [v.derivatives() for v in flat]
    k = max((d.size for d in derivatives), default=0)
    grad = np.zeros((flat.size, k))
    for i, d in enumerate(derivatives):
        if d.size:
            grad[i, :d.size] = d
    return values.reshape(np.shape(a)), grad.reshape(np.shape(a) + (k,))
