"""The metrics of DESIGN.md §5, computed from a run's log (every function here reads logged
signals only, so a metric can be recomputed from ``log.npz``).

The settle time after an event (:func:`SettleTime`) and the run's metrics
(:func:`ComputeMetrics`); the support polygon and the net COP are :mod:`.support`'s, the walking
metrics of Exp. V :mod:`.walking_metrics`' (both re-exported here).
"""

import warnings

import numpy as np

from coman_drake.runs.support import NetCop, SupportMargin, SupportMargins
from coman_drake.runs.walking_metrics import (
    LandingRegularity,
    MeasuredSteps,
    PhaseAveragedForce,
    SoleClearance,
    TouchdownTiming,
    WalkingMetrics,
)
from coman_drake.scenario import Scenario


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
    true = log["true_platform_angles"]
    late = t >= a.estimate_start_s
    # A stabiliser without an inclination estimate (or per-foot ones) has no error to report.
    estimates = late.any() and "terrain_inclination" in log
    err = (np.degrees(log["terrain_inclination"][late] - true[late]) if estimates
           else np.zeros((0, 2)))
    foot_err = (np.degrees(np.concatenate([log[f"foot_inclination_{s}"][late] - true[late]
                                           for s in "lr"]))
                if late.any() and "foot_inclination_l" in log else np.zeros((0, 2)))
    ik_residual = np.max(log["ik_residual"]) if "ik_residual" in log else None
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
        "extensions": (list(scenario.controller.ActiveExtensions())
                       if scenario.controller.kind == "paper" else []),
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
        "ik_residual_max": None if ik_residual is None else _Finite(ik_residual),
    }
    if any(v is None for pair in cop_range for v in pair):
        m["cop_range_m_note"] = "no sample with a loaded foot: the net COP is undefined"
    if ik_residual is not None and not np.isfinite(ik_residual):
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


__all__ = ["ComputeMetrics", "LandingRegularity", "MeasuredSteps", "NetCop", "PhaseAveragedForce",
           "SettleTime", "SoleClearance", "StrictJson", "SupportMargin", "SupportMargins",
           "TouchdownTiming", "WalkingMetrics"]
