"""The walking metrics of Experiment V, from a run's log: the steps the plant took
(:func:`MeasuredSteps`), the swing sole's clearance, the landings (:func:`TouchdownTiming`,
:func:`LandingRegularity`) and the cycle-to-cycle variability of the vertical forces
(:func:`PhaseAveragedForce`, :func:`WalkingMetrics`). Read from logged signals only.
"""

import numpy as np

from coman_drake.robot.model import SOLE_X_RANGE_M, SOLE_Y_RANGE_M
from coman_drake.runs.support import NetCop, _quat_R
from coman_drake.scenario import Scenario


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
    """When each foot landed, against the end of its planned swing (a diagnostic of the landings).

    For every planned swing of a foot (the pattern's ``support_phase`` at the other foot's
    stance) that ends within [``walk_start_s``, ``walk_end_s``], the touch-down is the first
    sample after the swing's midpoint with that foot's F_z > ``force_N`` (N), looked for up to
    ``after_s`` after the planned end; its lag is the touch-down time minus the planned end, s
    (negative: the foot landed early). The first contact (F_z > ``contact_N``) is timed the
    same way; a landing *rebounds* when F_z falls back below ``contact_N`` between the first
    contact and the firm one (F_z > ``force_N``): the foot touched lightly and lifted again, and
    its firm landing comes one rebound later (docs: walking).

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
    """How regular the landings are *given the plate's angle* (docs: walking).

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
    from cycle to cycle whenever the cycle is not a multiple of the log period (on a training
    case the same run read 8.5-10.0 N depending only on the sampling offset).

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
    """Diagnostics of ``grf_z_oscillation_N``: how much of it is a slow drift (docs: walking).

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
        ``grf_z_oscillation_sampled_N`` (the former measure: one logged sample per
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
        # The former measure, kept to compare with figures measured with it: one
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


__all__ = ["LandingRegularity", "MeasuredSteps", "PhaseAveragedForce", "SoleClearance",
           "TouchdownTiming", "WalkingMetrics"]
