"""The metrics of DESIGN.md §5, computed from a run's log (every function here reads logged
signals only, so a metric can be recomputed from ``log.npz``).

Support polygon and COM margin (:func:`SupportMargins`), the net COP (:func:`NetCop`), the settle
time after an event (:func:`SettleTime`), the run's metrics (:func:`ComputeMetrics`) and the
walking metrics of Exp. V (:func:`WalkingMetrics`).
"""

import warnings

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
    """Time (s) from the event until the COP stays within ``tolerance_m`` (m) of its final mean
    (the mean over the last second) for good.

    NaN when it does not settle before the last second of the run, and also when the run leaves
    no log sample between the event and that last second (no data: nothing to judge).
    """
    t = np.asarray(t)
    t_final = t[-1] - 1.0
    after = t >= event_time_s
    if not np.any(after & (t < t_final)):
        return float("nan")  # no data between the event and the final window
    with np.errstate(invalid="ignore"), warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # an all-NaN final window
        final = np.nanmean(cop[t >= t_final], axis=0)
    err = np.linalg.norm(cop - final, axis=1)
    bad = after & ~(err <= tolerance_m)
    if not bad.any():
        return 0.0
    last_bad = t[np.nonzero(bad)[0][-1]]
    if last_bad >= t_final:
        return float("nan")
    return float(last_bad - event_time_s)


def SoleClearance(log, side: str) -> np.ndarray:
    """Per logged sample: the height (m) of the lowest corner of sole ``side`` ("l"/"r") above
    the plate, along the plate's normal (0 with the sole flat on the plate).
    """
    corners = np.array([[x, y, 0.0] for x in SOLE_X_RANGE_M for y in SOLE_Y_RANGE_M])
    out = np.empty(len(log["t"]))
    for i in range(len(log["t"])):
        P = log["true_platform_pose_W"][i]
        S = log[f"true_sole_pose_{side}_W"][i]
        R_WP, R_WS = _quat_R(P[:4]), _quat_R(S[:4])
        p_W = S[4:] + corners @ R_WS.T  # the four corners in W
        out[i] = np.min((p_W - P[4:]) @ R_WP[:, 2])
    return out


def _PlannedSwings(t, phase, other_stance: int, walk_start_s: float, walk_end_s: float):
    """The planned swings of one foot (``support_phase`` == ``other_stance``, the other foot's
    stance) that end within [``walk_start_s``, ``walk_end_s``]: (middle, last) sample indices.
    """
    swing = phase == other_stance
    begins = np.flatnonzero(~swing[:-1] & swing[1:]) + 1
    ends = np.flatnonzero(swing[:-1] & ~swing[1:])  # last sample of each swing
    out = []
    for end in ends:
        before = begins[begins <= end]
        if len(before) and walk_start_s <= t[end] <= walk_end_s:
            out.append(((before[-1] + end) // 2, end))
    return out


def TouchdownTiming(log, walk_start_s: float, walk_end_s: float, force_N: float = 30.0,
                    after_s: float = 0.4, contact_N: float = 10.0) -> dict:
    """When each foot landed, against the end of its planned swing (issue 16's analysis).

    For every planned swing of a foot (the pattern's ``support_phase`` at the other foot's
    stance) that ends within [``walk_start_s``, ``walk_end_s``], the touch-down is the first
    sample after the swing's midpoint with that foot's F_z > ``force_N`` (N), looked for up to
    ``after_s`` after the planned end; its lag is the touch-down time minus the planned end, s
    (negative: the foot landed early). The first contact (F_z > ``contact_N``) is timed the
    same way; a landing *rebounds* when F_z falls back below ``contact_N`` between the first
    contact and the firm one (F_z > ``force_N``): the foot touched lightly and lifted again, and
    its firm landing comes one rebound later (README, "Why the stabiliser does not help on
    slopes").

    Returns:
        ``touchdown_lag_mean_ms`` and ``touchdown_lag_std_ms`` (the firm landing),
        ``first_contact_lag_mean_ms`` and ``first_contact_lag_std_ms``: [left, right], ms;
        ``touchdown_rebound_fraction``: [left, right], the share of landings that rebound
        (None for a foot without a detected landing, and for a log without ``support_phase``).
    """
    keys = ("touchdown_lag_mean_ms", "touchdown_lag_std_ms", "first_contact_lag_mean_ms",
            "first_contact_lag_std_ms", "touchdown_rebound_fraction")
    if "support_phase" not in log:  # a log without the walking pattern's signals
        return {key: [None, None] for key in keys}
    t = log["t"]
    phase = np.asarray(log["support_phase"]).reshape(-1).round().astype(int)
    out = {key: [] for key in keys}
    for side, other_stance in (("l", 2), ("r", 1)):
        force = log[f"force_z_{side}"].reshape(-1)
        lags, firsts, rebounds = [], [], []
        for mid, end in _PlannedSwings(t, phase, other_stance, walk_start_s, walk_end_s):
            after = (t > t[mid]) & (t <= t[end] + after_s)
            firm = np.flatnonzero(after & (force > force_N))
            first = np.flatnonzero(after & (force > contact_N))
            if len(firm) and len(first):
                lags.append(t[firm[0]] - t[end])
                firsts.append(t[first[0]] - t[end])
                rebounds.append(bool(np.any(force[first[0]:firm[0] + 1] < contact_N)))
        for key, values, scale in (("touchdown_lag_mean_ms", lags, 1e3),
                                   ("first_contact_lag_mean_ms", firsts, 1e3),
                                   ("touchdown_rebound_fraction", rebounds, 1.0)):
            out[key].append(float(np.mean(values)) * scale if values else None)
        for key, values in (("touchdown_lag_std_ms", lags), ("first_contact_lag_std_ms", firsts)):
            out[key].append(float(np.std(values)) * 1e3 if values else None)
    return out


def LandingRegularity(log, walk_start_s: float, walk_end_s: float, contact_N: float = 10.0,
                      impact_window_s: float = 0.005, after_s: float = 0.4) -> dict:
    """How regular the landings are *given the plate's angle* (README, issue 16 D).

    From the tick-rate F_z log, for every planned swing of a foot that ends within
    [``walk_start_s``, ``walk_end_s``]: the first contact (the first tick after the swing's
    midpoint, up to ``after_s`` after its planned end, with F_z > ``contact_N``), its lag
    behind the planned end, ms, and the impact, the largest F_z over the ``impact_window_s``
    from it, N. On a plate that turns, both move smoothly with the plate's angle (the swing sole
    meets a plate at another angle); what a smooth function of the angle does not explain is
    the irregularity. Each is fitted per foot by least squares on 1, roll, pitch, roll²,
    pitch², roll·pitch of the plate at the planned end (on a still plate, the mean), and the
    residual's standard deviation is returned (an axis the plate turned about by less than 1°
    has no terms).

    Returns:
        ``landing_lag_residual_ms`` and ``landing_impact_residual_N`` ([left, right]: the
        residuals' std), ``landing_impact_range_N`` ([left, right] of [min, max]); None per
        foot with fewer than 8 landings, and for a log without ``force_z_tick``, ``t_tick``,
        ``support_phase`` or ``true_platform_angles``.
    """
    keys = ("landing_lag_residual_ms", "landing_impact_residual_N", "landing_impact_range_N")
    if not all(k in log for k in ("force_z_tick", "t_tick", "support_phase",
                                  "true_platform_angles")):
        return {key: [None, None] for key in keys}
    t, ts = log["t"], log["t_tick"]
    phase = np.asarray(log["support_phase"]).reshape(-1).round().astype(int)
    angles = np.asarray(log["true_platform_angles"], dtype=float)
    window = max(1, int(round(impact_window_s / float(np.median(np.diff(ts))))))
    out = {key: [] for key in keys}
    for k, other_stance in ((0, 2), (1, 1)):  # the left foot swings while the right stands
        force = log["force_z_tick"][:, k]
        rows = []
        for mid, end in _PlannedSwings(t, phase, other_stance, walk_start_s, walk_end_s):
            ticks = np.flatnonzero((ts > t[mid]) & (ts <= t[end] + after_s))
            touch = ticks[force[ticks] > contact_N]
            if len(touch):
                first = touch[0]
                roll, pitch = angles[end]
                rows.append((1e3 * (ts[first] - t[end]), force[first:first + window].max(),
                             roll, pitch))
        if len(rows) < 8:
            for key in keys:
                out[key].append(None)
            continue
        lag, impact, roll, pitch = np.array(rows).T
        # An axis the plate did not turn about (range under 1°) has no term: fitted on the
        # numerical noise of a still plate, its terms would absorb the landings' irregularity.
        turns = [np.ptp(a) > np.radians(1.0) for a in (roll, pitch)]
        columns = [np.ones_like(roll)]
        columns += [x for x, on in ((roll, turns[0]), (pitch, turns[1]), (roll ** 2, turns[0]),
                                    (pitch ** 2, turns[1]), (roll * pitch, all(turns))) if on]
        basis = np.column_stack(columns)
        for key, y in (("landing_lag_residual_ms", lag), ("landing_impact_residual_N", impact)):
            coef = np.linalg.lstsq(basis, y, rcond=None)[0]
            out[key].append(float(np.std(y - basis @ coef)))
        out["landing_impact_range_N"].append([float(impact.min()), float(impact.max())])
    return out


def MeasuredSteps(log, force_min_N: float = 10.0, lift_min_m: float = 0.005,
                  reload_min_s: float = 0.1, unload_min_s: float = 0.05) -> dict:
    """Steps the plant took, from the F/T sensors and the soles' poses (not from any plan).

    A *swing* of a foot: it unloads (F_z ≤ ``force_min_N``) after being loaded, stays unloaded
    at least ``unload_min_s``, and later reloads (F_z > ``force_min_N`` for at least
    ``reload_min_s``). A shorter loading — the sole bouncing at the threshold just after
    touch-down, measured for ~0.15 s in exp5 with F_z between 3 and 26 N — belongs to the swing;
    a shorter unloading — F_z dipping below the threshold for 5-15 ms while the weight shifts,
    before lift-off — is a *brief unload*, counted apart. A swing is a *step* when the sole rose
    at least ``lift_min_m`` above the plate meanwhile (its clearance: the largest
    lowest-corner height of :func:`SoleClearance` during the swing); a foot unloading without
    lifting (rocking on an edge, shuffling) is a swing, not a step.

    Returns:
        ``steps`` (count), ``swings`` (count of completed unload-reload episodes, steps
        included), ``swing_clearance_min_m`` / ``swing_clearance_mean_m`` (over every completed
        swing, m; None without one), ``brief_unloads`` (count), ``step_times_s`` (the reload
        times of the steps, s).
    """
    t = log["t"]
    clearances, step_times, brief = [], [], 0
    for side in ("l", "r"):
        loaded = log[f"force_z_{side}"].reshape(-1) > force_min_N
        # Loaded runs shorter than reload_min_s, after the first, count as unloaded.
        edges = np.flatnonzero(np.diff(np.concatenate(([0], loaded.astype(int), [0]))))
        for begin, end in zip(edges[::2], edges[1::2]):  # loaded on [begin, end)
            if begin > 0 and end < len(t) and t[end] - t[begin] < reload_min_s:
                loaded[begin:end] = False
        height = SoleClearance(log, side)
        start = None
        for i in range(1, len(t)):
            if loaded[i - 1] and not loaded[i]:
                start = i
            elif start is not None and loaded[i] and not loaded[i - 1]:
                if t[i] - t[start] < unload_min_s:
                    brief += 1
                else:
                    clearance = float(np.max(height[start:i]))
                    clearances.append(clearance)
                    if clearance >= lift_min_m:
                        step_times.append(float(t[i]))
                start = None
    return {
        "steps": len(step_times),
        "swings": len(clearances),
        "swing_clearance_min_m": float(np.min(clearances)) if clearances else None,
        "swing_clearance_mean_m": float(np.mean(clearances)) if clearances else None,
        "brief_unloads": brief,
        "step_times_s": sorted(step_times),
    }


def _EventBefore(scenario: Scenario, time_s):
    """The disturbance a failure at ``time_s`` follows: (name, onset time s) — the latest push
    started before it, else ``analysis.event_time_s`` when set, else the start of the run.
    """
    pushes = [(i, p.start_s) for i, p in enumerate(scenario.pushes) if p.start_s <= time_s]
    if pushes:
        i, start = max(pushes, key=lambda x: x[1])
        return f"pushes[{i}] onset", float(start)
    if 0.0 <= scenario.analysis.event_time_s <= time_s:
        return "analysis.event_time_s", float(scenario.analysis.event_time_s)
    return "start of the run", 0.0


def ComputeMetrics(log, scenario: Scenario, monitor, wall_s, counters=None):
    """The metrics of DESIGN.md §5 from a run's log.

    How the run ended: ``fell`` (a physical fall: ``fall_reason``, ``fall_time_s``, and
    ``fall_time_after_event_s`` after ``fall_event``, the disturbance it follows) or
    ``diverged`` (non-finite state or solver failure: ``divergence_reason``,
    ``divergence_time_s``), else neither.

    ``settle_time_s`` is None when the COP has not settled within the run (``settled`` false,
    ``settle_note`` says why: not settled, no data after the event, or the run ended early;
    ``settle_window_s`` says how long after the event the run let it settle).

    Support: ``support_margin_min_m`` is the smallest signed margin over every sample, None if
    some sample had no support polygon at all (then ``no_support_s`` > 0 says for how long, and
    ``support_margin_min_with_support_m`` is the smallest over the samples with one). COMAN's
    gaits here have no flight phase, so every sample counts.

    ``counters`` (from the run's context): ``nonfinite_command_ticks`` (SEA ticks whose
    reference was non-finite and held), ``ik_held_ticks`` (COM IK ticks that held the previous
    solution). Every value is finite or None (strict JSON: :func:`StrictJson`).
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
    foot_err = np.degrees(np.concatenate([log[f"foot_inclination_{s}"][late] - true[late]
                                          for s in "lr"])) if late.any() else np.zeros((0, 2))
    cop = NetCop(log)
    has_event = a.event_time_s >= 0
    ended = monitor.fell or monitor.diverged
    settle = (SettleTime(t, cop, a.event_time_s, a.settle_tolerance_m)
              if has_event and not ended else float("nan"))
    settled = bool(np.isfinite(settle))
    window = max(0.0, float(t[-1] - 1.0 - a.event_time_s)) if has_event else None
    note = None
    if has_event and not settled:
        note = ("the run ended early (fall or divergence)" if ended else
                "no log sample between the event and the run's last second" if window <= 0 else
                "the COP did not settle before the run's last second")
    no_support = ~np.isfinite(margins)
    with_support = margins[~no_support]
    fall_event = fall_after = None
    if monitor.fell:
        fall_event, onset = _EventBefore(scenario, monitor.time_s)
        fall_after = monitor.time_s - onset
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # all-NaN COP (no foot loaded)
        cop_range = [[_Finite(np.nanmin(cop[:, k])), _Finite(np.nanmax(cop[:, k]))]
                     for k in range(2)]
    m = {
        "name": scenario.name,
        # The stabiliser and the extensions on ([] for the paper's controller alone).
        "controller": scenario.controller.kind,
        "extensions": list(scenario.controller.ActiveExtensions()),
        "fell": bool(monitor.fell),
        "fall_reason": monitor.reason if monitor.fell else "",
        "fall_time_s": monitor.time_s if monitor.fell else None,
        "fall_event": fall_event,
        "fall_time_after_event_s": fall_after,
        "diverged": bool(monitor.diverged),
        "divergence_reason": monitor.reason if monitor.diverged else "",
        "divergence_time_s": monitor.time_s if monitor.diverged else None,
        "duration_s": duration,
        "realtime_factor": duration / wall_s if wall_s > 0 else None,
        "torso_tilt_max_deg": float(np.degrees(np.max(log["true_torso_tilt"]))),
        "com_outside_support_s": float(np.sum(dt[~(margins > 0)])),
        "settle_time_s": float(settle) if settled else None,
        "settled": settled if has_event else None,
        "settle_window_s": window,
        "settle_note": note,
        "estimate_error_rms_deg": float(np.sqrt(np.mean(err ** 2))) if err.size else None,
        "estimate_error_max_deg": float(np.max(np.abs(err))) if err.size else None,
        "foot_inclination_error_max_deg": float(np.max(np.abs(foot_err))) if foot_err.size
        else None,
        "foot_inclination_error_max_xy_deg": [float(np.max(np.abs(foot_err[:, k])))
                                              if foot_err.size else None for k in range(2)],
        "foot_tilt_max_deg": float(np.degrees(np.max(log["true_foot_tilt"]))),
        "support_margin_min_m": float(np.min(margins)) if not no_support.any() else None,
        "support_margin_min_with_support_m": float(np.min(with_support)) if with_support.size
        else None,
        "no_support_s": float(np.sum(dt[no_support])),
        "cop_range_m": cop_range,
        "estimate_error_rms_xy_deg": [float(np.sqrt(np.mean(err[:, k] ** 2))) if err.size
                                      else None for k in range(2)],
        # Mean and standard deviation of the estimate's error per axis [about x (lateral),
        # about y (sagittal)]: on flat ground the paper's "average estimation" and its σ (§3.1).
        "estimate_error_mean_xy_deg": [float(np.mean(err[:, k])) if err.size else None
                                       for k in range(2)],
        "estimate_error_std_xy_deg": [float(np.std(err[:, k])) if err.size else None
                                      for k in range(2)],
        "platform_amplitude_deg": [float(np.degrees(np.max(np.abs(true[:, k]))))
                                   for k in range(2)],
        "ik_residual_max": _Finite(np.max(log["ik_residual"])),
    }
    if any(v is None for pair in cop_range for v in pair):
        m["cop_range_m_note"] = "no sample with a loaded foot: the net COP is undefined"
    if not np.isfinite(np.max(log["ik_residual"])):
        m["ik_residual_note"] = "non-finite: the IK had invalid inputs on some tick"
    m.update({k: int(v) for k, v in (counters or {}).items()})
    if "step_count" in log and scenario.walking.enabled:
        m.update(WalkingMetrics(log, scenario))
    return StrictJson(m)


def _Finite(x):
    """``x`` as a float, or None when it is NaN or ±inf."""
    x = float(x)
    return x if np.isfinite(x) else None


def StrictJson(value):
    """``value`` made strict-JSON safe: numpy scalars as Python ones, and every NaN or ±inf
    replaced by None — with, in the dict that holds it, a sibling ``<key>_note`` saying that a
    non-finite value was there (the metrics say why a value is missing; they never carry a
    non-finite number). The metrics of this module set their None and notes themselves; this is
    the guarantee for anything else.
    """
    def clean(v):
        if isinstance(v, np.ndarray):
            v = v.tolist()
        if isinstance(v, dict):
            return StrictJson(v), False
        if isinstance(v, (list, tuple)):
            items = [clean(x) for x in v]
            return [x for x, _ in items], any(bad for _, bad in items)
        if isinstance(v, (bool, np.bool_)):
            return bool(v), False
        if isinstance(v, (int, np.integer)):
            return int(v), False
        if isinstance(v, (float, np.floating)):
            return (float(v), False) if np.isfinite(v) else (None, True)
        return v, False

    if not isinstance(value, dict):
        return clean(value)[0]
    out = {}
    for k, v in value.items():
        out[k], bad = clean(v)
        if bad and f"{k}_note" not in value:
            out[f"{k}_note"] = "non-finite value(s) replaced by null"
    return out


def PhaseAveragedForce(t, force, start_s: float, period_s: float, cycles: int,
                       window_s: float) -> np.ndarray:
    """A force averaged over windows at the same phases of every cycle: (cycles, bins), N.

    Each cycle [start_s + c·period_s, start_s + (c + 1)·period_s) is cut into
    ``bins = round(period_s / window_s)`` windows of equal width period_s / bins, and each
    window's value is the force's mean over it: the impulse through the window divided by its
    width. ``force`` is taken as held from each sample time to the next (the discrete plant's
    output is constant over a tick), so with a tick-rate log the means are exact.

    Why not one sample per window: an impact lasts a tick or two (1-2 ms at the 1 kHz control
    rate) and carries hundreds of newtons. Sampled every ``log_period_s`` (5 ms), a sample
    catches it or not depending on where the landing falls between two samples, which drifts
    from cycle to cycle whenever the cycle is not a multiple of the log period (README, issue
    16: on a training case the same run read 8.5-10.0 N depending only on the sampling offset).

    Args:
        t: sample times, s (uniformly spaced, increasing).
        force: the samples, N.
        start_s: the first cycle's start, s.
        period_s: the cycle, s (> 0).
        cycles: complete cycles to fold (>= 1, all inside the log).
        window_s: the window width, s (> 0).
    """
    t = np.asarray(t, dtype=float)
    force = np.asarray(force, dtype=float).reshape(-1)
    if period_s <= 0 or window_s <= 0 or cycles < 1:
        raise ValueError(f"PhaseAveragedForce: period_s = {period_s}, window_s = {window_s} "
                         f"must be > 0 and cycles = {cycles} >= 1")
    if len(t) < 2 or len(t) != len(force):
        raise ValueError("PhaseAveragedForce: t and force need the same length, at least 2")
    dt = float(np.median(np.diff(t)))
    bins = max(1, int(round(period_s / window_s)))
    width = period_s / bins
    edges = np.concatenate([t, [t[-1] + dt]])
    impulse = np.concatenate([[0.0], np.cumsum(force * np.diff(edges))])  # N·s at each edge
    a = start_s + np.arange(cycles)[:, None] * period_s + np.arange(bins)[None, :] * width
    if a[0, 0] < edges[0] - 1e-9 or a[-1, -1] + width > edges[-1] + 1e-9:
        raise ValueError(f"PhaseAveragedForce: cycles [{a[0, 0]:.3f}, {a[-1, -1] + width:.3f}] s "
                         f"reach outside the log [{edges[0]:.3f}, {edges[-1]:.3f}] s")
    return (np.interp(a + width, edges, impulse) - np.interp(a, edges, impulse)) / width


def _GrfDrift(log, scenario: Scenario, folded, cycles: int) -> dict:
    """Diagnostics of ``grf_z_oscillation_N``: how much of it is a slow drift (README, issue 16 D).

    ``folded`` is the window-averaged F_z, (feet, cycles, windows), N, that the measure folds
    (None: no complete cycles). The measure is the spread about *one* cycle average for the
    whole walk, so whatever makes the cycles differ slowly — the plate's tilt scaling the
    normal force by cos, the landings moving with the plate's angle, the pattern's start and
    stop — counts as variability. These separate that from the irregularity between
    neighbouring cycles; none of them enters the acceptance.

    Returns:
        ``grf_z_oscillation_per_cycle_N`` (per complete step pair, the RMS over both feet and
        its windows of F_z about the cycle average, N; None without two cycles),
        ``grf_z_oscillation_local_N`` (the RMS over both feet, the interior cycles and their
        windows of c − (c₋₁ + c₊₁)/2, divided by √1.5 so that a cycle-to-cycle noise of σ
        reads σ, as the measure would; a drift linear over three cycles reads 0; None with
        fewer than three cycles) and ``grf_z_oscillation_plate_N`` (what the plate's tilt alone
        would make: the cycle average of F_z / cos(tilt) scaled by each window's mean
        cos(roll)·cos(pitch) of the plate, the normal force of a weight on a tilted plane, with
        the measure taken of that; None without ``true_platform_angles`` in the log), N.
    """
    out = {"grf_z_oscillation_per_cycle_N": None, "grf_z_oscillation_local_N": None,
           "grf_z_oscillation_plate_N": None}
    if folded is None or cycles < 2:
        return out
    mean = folded.mean(axis=1, keepdims=True)
    out["grf_z_oscillation_per_cycle_N"] = [
        float(v) for v in np.sqrt(np.mean(np.square(folded - mean), axis=(0, 2)))]
    if cycles >= 3:
        local = folded[:, 1:-1] - 0.5 * (folded[:, :-2] + folded[:, 2:])
        out["grf_z_oscillation_local_N"] = float(np.sqrt(np.mean(np.square(local)) / 1.5))
    if "true_platform_angles" in log:
        p = scenario.walking.pattern
        angles = np.asarray(log["true_platform_angles"], dtype=float)
        normal = np.cos(angles[:, 0]) * np.cos(angles[:, 1])  # the plate normal's z
        cos = PhaseAveragedForce(log["t"], normal, p.walk_start_s(), 2.0 * p.step_time_s,
                                 cycles, scenario.analysis.log_period_s)  # (cycles, windows)
        # F_z / cos averaged per window ≈ the window's mean F_z over its mean cos (cos varies
        # by < 0.1 % over a 5 ms window).
        level = (folded / cos[None]).mean(axis=1, keepdims=True)  # (feet, 1, windows), N
        plate = level * cos[None]
        out["grf_z_oscillation_plate_N"] = float(np.std(plate - plate.mean(axis=1,
                                                                           keepdims=True)))
    return out


def WalkingMetrics(log, scenario: Scenario) -> dict:
    """The walking metrics of Exp. V.

    Returns:
        ``steps`` (steps the plant took, :func:`MeasuredSteps`: a foot unloads, its sole rises
        at least 5 mm above the plate and it reloads), ``swings`` (unload-reload episodes,
        lifted or not), ``swing_clearance_min_m`` / ``swing_clearance_mean_m`` (m, over the
        swings), ``brief_unloads`` (F_z dips below the threshold shorter than a swing),
        ``steps_planned`` (the pattern's count of touch-downs passed before the end of
        the run or the fall: what was commanded, not what happened),
        ``grf_z_oscillation_N`` (the cycle-to-cycle variability of the vertical force: the
        standard deviation, over both feet and the walking phase, of the vertical GRF about its
        cycle average — the force folded on the step-pair period 2T, each cycle cut into
        windows of one logging period at the same phases and the force averaged over each
        window (:func:`PhaseAveragedForce`, from the tick-rate log ``force_z_tick`` where the
        run has one), over the complete cycles walked; None unless two full cycles ran),
        ``grf_z_oscillation_sampled_N`` (the measure before 2026-12-18: one logged sample per
        phase bin instead of the window's mean; it aliases the landing impacts and is kept
        only to compare with earlier figures), ``grf_z_gait_amplitude_N`` (the gait-locked
        part: half the peak-to-peak of that cycle average, mean of both feet, N; the load
        transfer the gait itself makes), ``grf_z_oscillation_per_cycle_N``,
        ``grf_z_oscillation_local_N`` and ``grf_z_oscillation_plate_N`` (diagnostics of how
        much of the variability is a slow drift rather than an irregularity, :func:`_GrfDrift`),
        ``torso_roll_range_deg`` and ``torso_pitch_range_deg`` ([min, max] of the IMU roll and
        pitch, relative to upright, over the run), ``cop_x_range_m`` / ``cop_y_range_m``
        ([min, max] of the net COP of both feet in Σ_B while walking, m; the paper's Fig. 18
        quantity) and ``cop_at_sole_edge_fraction`` (the share of loaded-foot samples, F_z >
        ``analysis.contact_force_min_N``, while walking whose COP in its sole frame lies within
        5 mm of the sole's edge, ``SOLE_X_RANGE_M`` × ``SOLE_Y_RANGE_M``: the foot rolling on
        an edge; None without walking samples), ``touchdown_lag_mean_ms`` /
        ``touchdown_lag_std_ms``, ``first_contact_lag_mean_ms`` / ``first_contact_lag_std_ms``
        and ``touchdown_rebound_fraction`` (:func:`TouchdownTiming` over the walking phase after
        each foot's first landing, [left, right]); ``landing_lag_residual_ms``,
        ``landing_impact_residual_N`` and ``landing_impact_range_N`` (:func:`LandingRegularity`,
        over the same landings: how regular they are given the plate's angle).
    """
    p = scenario.walking.pattern
    t = log["t"]
    rpy = np.degrees(log["imu_rpy"])
    period = 2.0 * p.step_time_s
    # The complete step pairs walked (until the end of the walk or of the log).
    cycles = int(np.floor((min(p.walk_end_s(), t[-1]) - p.walk_start_s()) / period))
    walking = (t >= p.walk_start_s()) & (t < min(p.walk_end_s(), t[-1]))
    walking &= t < p.walk_start_s() + period * cycles
    oscillation = amplitude = sampled = None
    drift = _GrfDrift(log, scenario, None, cycles)
    if walking.any() and cycles >= 2:  # one cycle is its own average: no variability to see
        # The force averaged over windows of one logging period at the same phases of every
        # cycle, from the tick-rate log where the run has one (PhaseAveragedForce).
        tick = "force_z_tick" in log and "t_tick" in log
        folded, amplitudes = [], []
        for k, key in enumerate(("force_z_l", "force_z_r")):
            ts, f = (log["t_tick"], log["force_z_tick"][:, k]) if tick else \
                (t, log[key].reshape(-1))
            folded.append(PhaseAveragedForce(ts, f, p.walk_start_s(), period, cycles,
                                             scenario.analysis.log_period_s))
            mean = folded[-1].mean(axis=0)
            amplitudes.append(0.5 * (np.max(mean) - np.min(mean)))
        folded = np.stack(folded)  # (feet, cycles, windows), N
        residual = folded - folded.mean(axis=1, keepdims=True)
        oscillation = float(np.std(residual))
        amplitude = float(np.mean(amplitudes))
        drift = _GrfDrift(log, scenario, folded, cycles)
        # The former measure, kept to compare with figures measured before 2026-12-18: one
        # sample per phase bin of one logging period (aliases the impacts, see above).
        bins = max(8, int(round(period / np.median(np.diff(t)))))
        phase = np.floor(((t[walking] - p.walk_start_s()) % period) / period * bins).astype(int)
        residuals = []
        for key in ("force_z_l", "force_z_r"):
            f = log[key].reshape(-1)[walking]
            mean = np.array([f[phase == b].mean() if np.any(phase == b) else np.nan
                             for b in range(bins)])
            residuals.append(f - mean[phase])
        sampled = float(np.nanstd(np.concatenate(residuals)))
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
    measured = MeasuredSteps(log, scenario.analysis.contact_force_min_N)
    return {
        "steps": measured["steps"],
        "swings": measured["swings"],
        "swing_clearance_min_m": measured["swing_clearance_min_m"],
        "swing_clearance_mean_m": measured["swing_clearance_mean_m"],
        "brief_unloads": measured["brief_unloads"],
        "steps_planned": int(np.max(log["step_count"])) if len(t) else 0,
        "cop_x_range_m": cop_x,
        "cop_y_range_m": cop_y,
        "cop_at_sole_edge_fraction": edge,
        "grf_z_oscillation_N": oscillation,
        "grf_z_oscillation_sampled_N": sampled,
        "grf_z_gait_amplitude_N": amplitude,
        **drift,
        # From the second landing of each foot on (the first follows the start ramp).
        **TouchdownTiming(log, p.walk_start_s() + 2.0 * p.step_time_s, p.walk_end_s()),
        **LandingRegularity(log, p.walk_start_s() + 2.0 * p.step_time_s, p.walk_end_s()),
        "torso_roll_range_deg": [float(np.min(rpy[:, 0])), float(np.max(rpy[:, 0]))],
        "torso_pitch_range_deg": [float(np.min(rpy[:, 1])), float(np.max(rpy[:, 1]))],
    }


__all__ = ["ComputeMetrics", "LandingRegularity", "MeasuredSteps", "NetCop", "PhaseAveragedForce",
           "SettleTime", "SoleClearance", "StrictJson", "SupportMargin", "SupportMargins",
           "TouchdownTiming", "WalkingMetrics"]
