"""The support polygon and the COP from a run's log: where the COM stands against the soles in
contact (:func:`SupportMargins`) and the net COP of both feet (:func:`NetCop`). Read from logged
signals only, so they can be recomputed from ``log.npz``; the fall monitor uses them too.
"""

import numpy as np

from coman_drake.robot.model import SOLE_X_RANGE_M, SOLE_Y_RANGE_M


def _quat_R(q):
    w, x, y, z = q / np.linalg.norm(q)
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def _convex_hull(points):
    """Monotone-chain convex hull of 2-D points, counter-clockwise."""
    pts = sorted(map(tuple, points))
    if len(pts) < 3:
        return np.array(pts)

    def cross(o, a, b):
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])
    lower, upper = [], []
    for p in pts:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], p) <= 0:
            lower.pop()
        lower.append(p)
    for p in reversed(pts):
        while len(upper) >= 2 and cross(upper[-2], upper[-1], p) <= 0:
            upper.pop()
        upper.append(p)
    return np.array(lower[:-1] + upper[:-1])


def SupportMargin(point, hull):
    """Signed distance (m) from a 2-D point to the edge of a convex polygon: > 0 inside."""
    n = len(hull)
    if n == 2:  # a line of support (a foot or both feet on an edge): distance to the segment
        a, b = hull
        t = np.clip((point - a) @ (b - a) / max((b - a) @ (b - a), 1e-12), 0.0, 1.0)
        return -float(np.linalg.norm(point - (a + t * (b - a))))
    if n < 3:
        return -np.inf
    dists = []
    for i in range(n):
        a, b = hull[i], hull[(i + 1) % n]
        e = b - a
        normal = np.array([e[1], -e[0]]) / np.linalg.norm(e)  # outward for a CCW polygon
        dists.append(-(point - a) @ normal)
    inside = min(dists)
    if inside >= 0:
        return inside
    # Outside: distance to the polygon.
    best = np.inf
    for i in range(n):
        a, b = hull[i], hull[(i + 1) % n]
        t = np.clip((point - a) @ (b - a) / ((b - a) @ (b - a)), 0.0, 1.0)
        best = min(best, np.linalg.norm(point - (a + t * (b - a))))
    return -best


def SupportMargins(log, force_min_N=10.0, corner_height_max_m=0.005):
    """Per logged sample: the COM ground projection's signed distance to the support polygon, m.

    The polygon is the convex hull, in the plate's plane, of the sole corners of the loaded feet
    (F_z > ``force_min_N``) that lie within ``corner_height_max_m`` of the plate — so a foot
    tilted about an edge contributes only that edge. −inf when no corner touches.
    """
    corners = np.array([[x, y, 0.0] for x in SOLE_X_RANGE_M for y in SOLE_Y_RANGE_M])
    out = np.empty(len(log["t"]))
    for i in range(len(log["t"])):
        P = log["true_platform_pose_W"][i]
        R_WP, p_WP = _quat_R(P[:4]), P[4:]
        pts = []
        for side in ("l", "r"):
            if log[f"force_z_{side}"][i, 0] <= force_min_N:
                continue
            S = log[f"true_sole_pose_{side}_W"][i]
            R_WS = _quat_R(S[:4])
            for c in corners:
                p_P = R_WP.T @ (S[4:] + R_WS @ c - p_WP)
                if p_P[2] < corner_height_max_m:
                    pts.append(p_P[:2])
        com_P = R_WP.T @ (log["true_com_W"][i] - p_WP)
        up_P = R_WP.T @ np.array([0.0, 0.0, 1.0])
        proj = com_P - com_P[2] / up_P[2] * up_P  # along the world vertical onto the plate
        hull = _convex_hull(np.array(pts)) if pts else np.zeros((0, 2))
        out[i] = SupportMargin(proj[:2], hull) if len(hull) >= 2 else -np.inf
    return out


def NetCop(log):
    """The net COP of both feet in Σ_B (x, y), m, from the F/T sensors (NaN when unloaded)."""
    fl, fr = log["force_z_l"][:, 0], log["force_z_r"][:, 0]
    pl = log["sensor_position_l"][:, :2] + log["cop_l"]
    pr = log["sensor_position_r"][:, :2] + log["cop_r"]
    total = fl + fr
    with np.errstate(invalid="ignore", divide="ignore"):
        cop = (fl[:, None] * pl + fr[:, None] * pr) / total[:, None]
    cop[total < 10.0] = np.nan
    return cop


__all__ = ["NetCop", "SupportMargin", "SupportMargins"]
