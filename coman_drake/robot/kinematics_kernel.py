"""Compiled kinematics of the robot's tree for the float path: the bodies' poses, the COM, named
frames' poses and the Jacobians of the COM and of those frames, in one call.

The kernel is generic over a tree of revolute and weld joints under one floating body; what it
computes is read from the plant itself by :class:`TreeKinematics` (every joint's frames on parent
and child, its axis, every body's mass and COM), never typed in. The functions are numba
``njit(cache=True)``: compiled once per machine (the first call on a cold cache compiles them,
about a few seconds; the cache lives in ``__pycache__``), then a call costs microseconds instead
of the several C++ calls and numpy operations it replaces. Without numba the same functions run
as plain Python (slow, the same numbers).

The AutoDiff path does not use this module: it keeps Drake's own (scalar-generic) kinematics;
tests hold the kernel equal to the plant's ``CalcCenterOfMassPositionInWorld``,
``CalcPoseInWorld``, ``CalcJacobianCenterOfMassTranslationalVelocity`` and
``CalcJacobianSpatialVelocity`` to 1e-12 on random configurations.

Conventions: the unknowns are x = [p_WRoot (3, m), q of the listed joints (rad)], the root's
orientation given as a quaternion [w, x, y, z]; the Jacobians are with respect to ẋ = [the
root's translational velocity in W, q̇] (the root's angular velocity held at zero: its
orientation is an input, not an unknown); a frame's Jacobian has rows [ω (3); v (3)] as Drake's
spatial Jacobian.
"""

import numpy as np
from pydrake.multibody.tree import BodyIndex

try:
    from numba import njit
except ImportError:  # pragma: no cover - numba is a dependency; plain Python keeps the numbers
    def njit(*args, **kwargs):
        if args and callable(args[0]):
            return args[0]
        return lambda f: f

#: Joint kinds of the kernel's tree.
ROOT, REVOLUTE, WELD = 0, 1, 2


@njit(cache=True)
def _Compose(A, B, C):
    """C = A·B of 3×3 matrices, written into C (no allocation)."""
    for i in range(3):
        a0, a1, a2 = A[i, 0], A[i, 1], A[i, 2]
        for j in range(3):
            C[i, j] = a0 * B[0, j] + a1 * B[1, j] + a2 * B[2, j]


@njit(cache=True)
def TreeKinematicsKernel(qx, ints, floats, subtree, frame_body, frame_pose, out, J_out,
                         j_offset, work):
    """Poses, COM and Jacobians of the tree at ``qx``, written into ``out`` and ``J_out``.

    The arguments are packed into few arrays (each argument of a compiled call costs its type
    check) and nothing is allocated (the buffers are the caller's):

    Args:
        qx: [the root's quaternion w, x, y, z (normalised here); x = p_WRoot (3, m), the joint
            positions (rad)].
        ints: (n, 3) per body in topological order: its parent's index (−1: the root), its
            joint's kind (:data:`ROOT`, :data:`REVOLUTE`, :data:`WELD`), its joint's entry in x
            (−1: none).
        floats: (n, 31) per body: R_PF (9, row-major) and p_PF (3) of the joint's frame F in the
            parent body; the revolute axis in F (3); R_MB (9) and p_MB (3) of the child body in
            the joint's frame M (for a weld, X_FM folded in); the mass (kg) and the COM in the
            body (3, m).
        subtree: (n, n) booleans, [k, i] True when body i lies under joint k (itself included).
        frame_body: (m,) the named frames' bodies (indices into the bodies).
        frame_pose: (m, 12) their poses in those bodies: R (9, row-major), p (3).
        out: (3 + 12 m,) written: com_W (3), then per frame R_WFr (9, row-major), p_WFr (3).
        J_out: (3 + 6 m, ≥ j_offset + len(x)); the Jacobians [COM; per frame ω, v] are written
            into its columns from ``j_offset`` on (columns before it are left as they are).
        j_offset: the first column written; negative: no Jacobian (``J_out`` is not touched).
        work: (n + 3, 3, 7) scratch: per body the columns [R_WB (0-2) | p_WB (3) | its COM in
            W (4) | its joint's axis in W (5) | its joint's origin p_WF (6)]; then three 3×3
            matrices for products.
    """
    n = ints.shape[0]
    nx = qx.shape[0] - 4
    w, x, y, z = qx[0], qx[1], qx[2], qx[3]
    s = 2.0 / (w * w + x * x + y * y + z * z)  # the quaternion normalised by its norm²
    T1, T2 = work[n, :, 0:3], work[n + 1, :, 0:3]
    for k in range(n):
        R = work[k, :, 0:3]
        g = floats[k]
        if ints[k, 1] == ROOT:
            R[0, 0] = 1.0 - s * (y * y + z * z)
            R[0, 1] = s * (x * y - w * z)
            R[0, 2] = s * (x * z + w * y)
            R[1, 0] = s * (x * y + w * z)
            R[1, 1] = 1.0 - s * (x * x + z * z)
            R[1, 2] = s * (y * z - w * x)
            R[2, 0] = s * (x * z - w * y)
            R[2, 1] = s * (y * z + w * x)
            R[2, 2] = 1.0 - s * (x * x + y * y)
            for i in range(3):
                work[k, i, 3] = qx[4 + i]
            continue
        P = work[ints[k, 0]]
        for i in range(3):  # R_WF = R_WP R_PF, p_WF = p_WP + R_WP p_PF
            for j in range(3):
                T1[i, j] = P[i, 0] * g[j] + P[i, 1] * g[3 + j] + P[i, 2] * g[6 + j]
            work[k, i, 6] = P[i, 3] + P[i, 0] * g[9] + P[i, 1] * g[10] + P[i, 2] * g[11]
        if ints[k, 1] == REVOLUTE:  # R_WM = R_WF · AxisAngle(a, q) (Rodrigues)
            a0, a1, a2 = g[12], g[13], g[14]
            q = qx[4 + ints[k, 2]]
            c, sn = np.cos(q), np.sin(q)
            t = 1.0 - c
            T2[0, 0] = c + a0 * a0 * t
            T2[0, 1] = a0 * a1 * t - a2 * sn
            T2[0, 2] = a0 * a2 * t + a1 * sn
            T2[1, 0] = a1 * a0 * t + a2 * sn
            T2[1, 1] = c + a1 * a1 * t
            T2[1, 2] = a1 * a2 * t - a0 * sn
            T2[2, 0] = a2 * a0 * t - a1 * sn
            T2[2, 1] = a2 * a1 * t + a0 * sn
            T2[2, 2] = c + a2 * a2 * t
            for i in range(3):  # the axis in W, kept in column 5
                work[k, i, 5] = T1[i, 0] * a0 + T1[i, 1] * a1 + T1[i, 2] * a2
            M = work[n + 2, :, 0:3]
            _Compose(T1, T2, M)
        else:
            M = T1
        for i in range(3):  # R_WB = R_WM R_MB; p_WB = p_WF + R_WM p_MB
            for j in range(3):
                R[i, j] = M[i, 0] * g[15 + j] + M[i, 1] * g[18 + j] + M[i, 2] * g[21 + j]
            work[k, i, 3] = work[k, i, 6] + M[i, 0] * g[24] + M[i, 1] * g[25] + M[i, 2] * g[26]
    total = 0.0
    c0 = c1 = c2 = 0.0
    for k in range(n):  # each body's COM in W, kept in column 4
        B, g = work[k], floats[k]
        for i in range(3):
            B[i, 4] = B[i, 3] + B[i, 0] * g[28] + B[i, 1] * g[29] + B[i, 2] * g[30]
        c0 += g[27] * B[0, 4]
        c1 += g[27] * B[1, 4]
        c2 += g[27] * B[2, 4]
        total += g[27]
    out[0], out[1], out[2] = c0 / total, c1 / total, c2 / total
    m_frames = frame_body.shape[0]
    for f in range(m_frames):
        B, h, o = work[frame_body[f]], frame_pose[f], 3 + 12 * f
        for i in range(3):
            for j in range(3):
                out[o + 3 * i + j] = B[i, 0] * h[j] + B[i, 1] * h[3 + j] + B[i, 2] * h[6 + j]
            out[o + 9 + i] = B[i, 3] + B[i, 0] * h[9] + B[i, 1] * h[10] + B[i, 2] * h[11]
    if j_offset < 0:
        return
    rows = 3 + 6 * m_frames
    for r in range(rows):
        for col in range(nx):
            J_out[r, j_offset + col] = 0.0
    for i in range(3):  # the root's translation moves the COM and every frame one to one
        J_out[i, j_offset + i] = 1.0
        for f in range(m_frames):
            J_out[3 + 6 * f + 3 + i, j_offset + i] = 1.0
    for k in range(n):
        if ints[k, 1] != REVOLUTE:
            continue
        col = j_offset + ints[k, 2]
        K = work[k]
        a0, a1, a2 = K[0, 5], K[1, 5], K[2, 5]
        o0, o1, o2 = K[0, 6], K[1, 6], K[2, 6]
        m0 = m1 = m2 = 0.0
        for i in range(n):
            if subtree[k, i]:
                mi, B = floats[i, 27], work[i]
                d0, d1, d2 = B[0, 4] - o0, B[1, 4] - o1, B[2, 4] - o2
                m0 += mi * (a1 * d2 - a2 * d1)
                m1 += mi * (a2 * d0 - a0 * d2)
                m2 += mi * (a0 * d1 - a1 * d0)
        J_out[0, col], J_out[1, col], J_out[2, col] = m0 / total, m1 / total, m2 / total
        for f in range(m_frames):
            if subtree[k, frame_body[f]]:
                o, r = 3 + 12 * f, 3 + 6 * f
                d0, d1, d2 = out[o + 9] - o0, out[o + 10] - o1, out[o + 11] - o2
                J_out[r, col], J_out[r + 1, col], J_out[r + 2, col] = a0, a1, a2
                J_out[r + 3, col] = a1 * d2 - a2 * d1
                J_out[r + 4, col] = a2 * d0 - a0 * d2
                J_out[r + 5, col] = a0 * d1 - a1 * d0


class TreeKinematics:
    """The kernel's arrays read from a finalised robot-only plant (one floating root, revolute
    and weld joints), and a call that evaluates them.

    Args:
        plant: a finalised float MultibodyPlant whose only free body is the root.
        joints: the joints whose positions follow the root's translation in x, in that order
            (e.g. ``LegJoints(plant)``).
        frames: names of the frames whose poses and Jacobians are wanted (e.g. the soles).
    """

    def __init__(self, plant, joints, frames):
        bodies = [plant.get_body(BodyIndex(i)) for i in range(1, plant.num_bodies())]  # no world
        index = {}
        order = []
        joint_of = {int(plant.get_joint(j).child_body().index()): plant.get_joint(j)
                    for j in plant.GetJointIndices()}
        pending = list(bodies)
        while pending:  # topological order: a body after its parent
            progressed = False
            for body in list(pending):
                joint = joint_of.get(int(body.index()))
                parent = joint.parent_body() if joint is not None else None
                if parent is None or parent.index() == plant.world_body().index() or \
                        int(parent.index()) in index:
                    index[int(body.index())] = len(order)
                    order.append(body)
                    pending.remove(body)
                    progressed = True
            if not progressed:
                raise ValueError("TreeKinematics: the bodies do not form a tree under one root")
        n = len(order)
        columns = {int(j.index()): 3 + k for k, j in enumerate(joints)}
        self.parent = np.full(n, -1, dtype=np.int64)
        self.kind = np.zeros(n, dtype=np.int64)
        self.column = np.full(n, -1, dtype=np.int64)
        self.R_PF = np.tile(np.eye(3), (n, 1, 1))
        self.p_PF = np.zeros((n, 3))
        self.axis_F = np.zeros((n, 3))
        self.R_MB = np.tile(np.eye(3), (n, 1, 1))
        self.p_MB = np.zeros((n, 3))
        self.mass = np.array([b.default_mass() for b in order], dtype=float)
        self.com_B = np.array([b.default_com() for b in order], dtype=float).reshape(n, 3)
        roots = 0
        for k, body in enumerate(order):
            joint = joint_of.get(int(body.index()))
            if joint is None or joint.parent_body().index() == plant.world_body().index():
                if joint is not None and joint.num_positions() != 7:
                    raise ValueError(f"TreeKinematics: the root {body.name()!r} is not free")
                self.kind[k], roots = ROOT, roots + 1
                continue
            self.parent[k] = index[int(joint.parent_body().index())]
            X_PF = joint.frame_on_parent().GetFixedPoseInBodyFrame()
            X_MB = joint.frame_on_child().GetFixedPoseInBodyFrame().inverse()
            if joint.type_name() == "revolute":
                self.kind[k] = REVOLUTE
                self.axis_F[k] = joint.revolute_axis()
                if int(joint.index()) not in columns:
                    raise ValueError(f"TreeKinematics: revolute joint {joint.name()!r} is not "
                                     "among the joints of x")
                self.column[k] = columns[int(joint.index())]
            elif joint.type_name() == "weld":
                self.kind[k] = WELD
                X_MB = joint.X_FM().multiply(X_MB)
            else:
                raise ValueError(f"TreeKinematics: joint {joint.name()!r} of type "
                                 f"{joint.type_name()!r}: accepted revolute and weld")
            self.R_PF[k], self.p_PF[k] = X_PF.rotation().matrix(), X_PF.translation()
            self.R_MB[k], self.p_MB[k] = X_MB.rotation().matrix(), X_MB.translation()
        if roots != 1:
            raise ValueError(f"TreeKinematics: {roots} roots, accepted one floating body")
        self.subtree = np.zeros((n, n), dtype=np.bool_)
        for i in range(n):
            k = i
            while k >= 0:
                self.subtree[k, i] = True
                k = self.parent[k]
        self.frame_body = np.array([index[int(plant.GetFrameByName(f).body().index())]
                                    for f in frames], dtype=np.int64)
        poses = [plant.GetFrameByName(f).GetFixedPoseInBodyFrame() for f in frames]
        self.R_BFr = np.array([X.rotation().matrix() for X in poses]).reshape(len(frames), 3, 3)
        self.p_BFr = np.array([X.translation() for X in poses]).reshape(len(frames), 3)
        self.num_x = 3 + len(joints)
        self.num_frames = len(frames)
        self.num_rows = 3 + 6 * len(frames)
        self.total_mass_kg = float(self.mass.sum())
        # the kernel's packed arguments
        self.ints = np.ascontiguousarray(np.stack([self.parent, self.kind, self.column], axis=1))
        self.floats = np.ascontiguousarray(np.concatenate([
            self.R_PF.reshape(n, 9), self.p_PF, self.axis_F, self.R_MB.reshape(n, 9), self.p_MB,
            self.mass[:, None], self.com_B], axis=1))
        self.frame_pose = np.ascontiguousarray(np.concatenate(
            [self.R_BFr.reshape(-1, 9), self.p_BFr], axis=1))
        self.out = np.empty(3 + 12 * len(frames))
        self.work = np.zeros((n + 3, 3, 7))
        self._no_jacobian = np.zeros((1, 1))

    def Evaluate(self, quaternion, x, J_out=None, j_offset: int = 0):
        """(com_W, R_WFr, p_WFr, J): the kernel at (quaternion, x) as new arrays; J is
        ``J_out`` (allocated when None, (rows, num_x)) with the Jacobians in its columns from
        ``j_offset``. :meth:`EvaluateInto` is the allocation-free call of the hot path.
        """
        if J_out is None:
            J_out = np.empty((self.num_rows, j_offset + self.num_x))
        qx = np.concatenate([np.asarray(quaternion, dtype=float), np.asarray(x, dtype=float)])
        out = self.EvaluateInto(qx, J_out, j_offset)
        m = self.num_frames
        poses = out[3:].reshape(m, 12)
        return (out[0:3].copy(), poses[:, :9].reshape(m, 3, 3).copy(), poses[:, 9:].copy(),
                J_out)

    def Poses(self, qx):
        """The pose buffer of :meth:`EvaluateInto` without the Jacobians (com_W and the
        frames' poses only): the float path that needs no derivative.
        """
        TreeKinematicsKernel(qx, self.ints, self.floats, self.subtree, self.frame_body,
                             self.frame_pose, self.out, self._no_jacobian, -1, self.work)
        return self.out

    def EvaluateInto(self, qx, J_out, j_offset: int = 0):
        """The kernel at ``qx`` = [quaternion (4), x] (float64, contiguous): writes the
        Jacobians into ``J_out`` from column ``j_offset`` and returns the (reused) pose buffer
        [com_W (3), per frame R_WFr (9, row-major), p_WFr (3)].
        """
        TreeKinematicsKernel(qx, self.ints, self.floats, self.subtree, self.frame_body,
                             self.frame_pose, self.out, J_out, j_offset, self.work)
        return self.out


__all__ = ["ROOT", "REVOLUTE", "WELD", "TreeKinematics", "TreeKinematicsKernel"]
