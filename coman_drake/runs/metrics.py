"""The metrics of DESIGN.md §5, computed from a run's log (every function here reads logged
signals only, so a metric can be recomputed from ``log.npz``).

Support polygon and COM margin (:func:`SupportMargins`), the net COP (:func:`NetCop`), the settle
time after an event (:func:`SettleTime`), the run's metrics (:func:`ComputeMetrics`) and the
walking metrics of Exp. V (:func:`WalkingMetrics`).
"""

import numpy as np

from coman_drake.robot.model import SOLE_X_RANGE_M, SOLE_Y_RANGE_M
from coman_drake.scenario import Scenario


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


def SettleTime(t, cop, event_time_s, tolerance_m):
    """Time from the event until the COP stays within ``tolerance_m`` of its final mean (mean of
    the last second) for good; NaN if it never settles within the run.
    """
    after = t >= event_time_s
    final = np.nanmean(cop[t >= t[-1] - 1.0], axis=0)
    err = np.linalg.norm(cop - final, axis=1)
    bad = after & ~(err <= tolerance_m)
    if not bad.any():
        return 0.0
    last_bad = t[np.nonzero(bad)[0][-1]]
    if last_bad >= t[-1] - 1.0:
        return float("nan")
    return float(last_bad - event_time_s)


def ComputeMetrics(log, scenario: Scenario, monitor, wall_s):
    """The metrics of DESIGN.md §5 from a run's log.

    ``settle_time_s`` is None when the COP has not settled within the run (``settled`` false;
    ``settle_window_s`` says how long after the event the run let it settle), or after a fall.
    """
    a = scenario.analysis
    t = log["t"]
    duration = float(t[-1]) if len(t) else 0.0
    margins = SupportMargins(log, a.contact_force_min_N)
    dt = np.diff(t, prepend=t[0])
    est = log["terrain_inclination"]
    true = log["true_platform_angles"]
    late = t >= a.estimate_start_s
    err = np.degrees(est[late] - true[late]) if late.any() else np.zeros((0, 2))
    cop = NetCop(log)
    settle = (SettleTime(t, cop, a.event_time_s, a.settle_tolerance_m)
              if a.event_time_s >= 0 and not monitor.fell else float("nan"))
    settled = bool(np.isfinite(settle))
    finite = np.isfinite(margins)
    m = {
        "name": scenario.name,
        "fell": bool(monitor.fell), "fall_reason": monitor.reason, "fall_time_s": monitor.time_s,
        "duration_s": duration,
        "realtime_factor": duration / wall_s if wall_s > 0 else None,
        "torso_tilt_max_deg": float(np.degrees(np.max(log["true_torso_tilt"]))),
        "com_outside_support_s": float(np.sum(dt[~(margins > 0)])),
        "settle_time_s": float(settle) if settled else None,
        "settled": settled if a.event_time_s >= 0 else None,
        "settle_window_s": float(t[-1] - 1.0 - a.event_time_s) if a.event_time_s >= 0 else None,
        "estimate_error_rms_deg": float(np.sqrt(np.mean(err ** 2))) if err.size else None,
        "estimate_error_max_deg": float(np.max(np.abs(err))) if err.size else None,
        "foot_tilt_max_deg": float(np.degrees(np.max(log["true_foot_tilt"]))),
        "support_margin_min_m": float(np.min(margins[finite])) if finite.any() else None,
        "cop_range_m": [[float(np.nanmin(cop[:, k])), float(np.nanmax(cop[:, k]))]
                        for k in range(2)],
        "estimate_error_rms_xy_deg": [float(np.sqrt(np.mean(err[:, k] ** 2))) if err.size
                                      else None for k in range(2)],
        "platform_amplitude_deg": [float(np.degrees(np.max(np.abs(true[:, k]))))
                                   for k in range(2)],
        "ik_residual_max": float(np.max(log["ik_residual"])),
    }
    if "step_count" in log and scenario.walking.enabled:
        m.update(WalkingMetrics(log, scenario))
    return m


def WalkingMetrics(log, scenario: Scenario) -> dict:
    """The walking metrics of Exp. V.

    Returns:
        ``steps`` (steps completed, from the pattern's count: touch-downs passed before the end
        of the run or the fall), ``grf_z_oscillation_N`` (standard deviation, over both feet
        and the walking phase, of the vertical GRF about its cycle average: the force folded on
        the step-pair period 2T and averaged per phase bin of one logging period, over the
        complete cycles walked; None if no full cycle ran),
        ``torso_roll_range_deg`` and ``torso_pitch_range_deg`` ([min, max] of the IMU roll and
        pitch, relative to upright, over the run), ``cop_x_range_m`` / ``cop_y_range_m``
        ([min, max] of the net COP of both feet in Σ_B while walking, m; the paper's Fig. 18
        quantity) and ``cop_at_sole_edge_fraction`` (the share of loaded-foot samples, F_z >
        ``analysis.contact_force_min_N``, while walking whose COP in its sole frame lies within
        5 mm of the sole's edge, ``SOLE_X_RANGE_M`` × ``SOLE_Y_RANGE_M``: the foot rolling on
        an edge; None without walking samples).
    """
    p = scenario.walking.pattern
    t = log["t"]
    rpy = np.degrees(log["imu_rpy"])
    period = 2.0 * p.step_time_s
    walking = (t >= p.walk_start_s()) & (t < min(p.walk_end_s(), t[-1]))
    walking &= t < p.walk_start_s() + period * np.floor((min(p.walk_end_s(), t[-1])
                                                          - p.walk_start_s()) / period)
    oscillation = None
    if walking.any():
        # One phase bin per logging period (the cycle is sampled at the same phases each time).
        bins = max(8, int(round(period / np.median(np.diff(t)))))
        phase = np.floor(((t[walking] - p.walk_start_s()) % period) / period * bins).astype(int)
        residuals = []
        for key in ("force_z_l", "force_z_r"):
            f = log[key].reshape(-1)[walking]
            mean = np.array([f[phase == b].mean() if np.any(phase == b) else np.nan
                             for b in range(bins)])
            residuals.append(f - mean[phase])
        oscillation = float(np.nanstd(np.concatenate(residuals)))
    cop_x = cop_y = edge = None
    during = (t >= p.walk_start_s()) & (t < p.walk_end_s())
    if during.any():
        net = NetCop(log)[during]
        net = net[np.all(np.isfinite(net), axis=1)]
        if len(net):
            cop_x = [float(np.min(net[:, 0])), float(np.max(net[:, 0]))]
            cop_y = [float(np.min(net[:, 1])), float(np.max(net[:, 1]))]
        margin, f_min = 0.005, scenario.analysis.contact_force_min_N
        at_edge = loaded = 0
        for side in ("l", "r"):
            fz = log[f"force_z_{side}"].reshape(-1)[during]
            cop = log[f"cop_{side}"][during][fz > f_min]
            loaded += len(cop)
            at_edge += int(np.sum((cop[:, 0] <= SOLE_X_RANGE_M[0] + margin)
                                  | (cop[:, 0] >= SOLE_X_RANGE_M[1] - margin)
                                  | (cop[:, 1] <= SOLE_Y_RANGE_M[0] + margin)
                                  | (cop[:, 1] >= SOLE_Y_RANGE_M[1] - margin)))
        edge = at_edge / loaded if loaded else None
    return {
        "steps": int(np.max(log["step_count"])) if len(t) else 0,
        "cop_x_range_m": cop_x,
        "cop_y_range_m": cop_y,
        "cop_at_sole_edge_fraction": edge,
        "grf_z_oscillation_N": oscillation,
        "torso_roll_range_deg": [float(np.min(rpy[:, 0])), float(np.max(rpy[:, 0]))],
        "torso_pitch_range_deg": [float(np.min(rpy[:, 1])), float(np.max(rpy[:, 1]))],
    }


__all__ = ["ComputeMetrics", "NetCop", "SettleTime", "SupportMargin", "SupportMargins",
           "WalkingMetrics"]
