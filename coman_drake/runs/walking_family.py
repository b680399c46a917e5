"""A walking family judged by the walking acceptance: each case stabilised beside its baseline.

A walking family is a sweep (``coman_drake.runs.sweep``) of walking scenarios run with the paper's
baseline beside every point (``baselines: [no_stabilizer]``), e.g. the shipped
``walking_train_*`` and ``walking_heldout_*`` specs. :func:`WalkingFamilyReport` pairs every
stabilised row with the baseline row of the same case (same seed and swept values) and measures,
per case and over the family, what the walking acceptance names (:class:`WalkingAcceptance`):

- no fall or divergence where the baseline walks;
- measured steps (``steps``, counted on the plant) at least ``min_steps`` of the planned ones;
- ``grf_z_oscillation_N`` stabilised ≤ baseline in at least ``grf_not_above_fraction`` of the
  cases, and a median ratio stabilised / baseline at most ``median_grf_ratio_max``;
- the torso's pitch within ±``torso_pitch_abs_max_deg`` and roll within
  ±``torso_roll_abs_max_deg`` (the paper's figures, Figs. 16–18);
- the edge-loading fraction (``cop_at_sole_edge_fraction``) not above the baseline's in the
  median.

A single ``coman-drake run`` of a walking scenario with its baseline beside it (e.g. the shipped
exp5, exp5-sagittal and exp5-lateral) is one case too: :func:`RunCaseRows` turns its
``metrics.json`` into the two rows of that case, so the shipped runs can be judged with a family
or beside it.

The force and edge figures are compared only where both runs walked to the end (neither fell nor
diverged): a run cut short by a fall has a variability over a different window. Such cases are
listed with their outcome and counted against the acceptance's first item where the baseline
walked.
"""

import dataclasses

import numpy as np

from coman_drake.runs.envelope import STABILISED  # the configuration name of baseline-None rows
from coman_drake.runs.sweep import ExpandSweep

#: The swept-value key that names the case of a single run (:func:`RunCaseRows`).
RUN_NAME_KEY = "run.name"


@dataclasses.dataclass(frozen=True)
class WalkingAcceptance:
    """The walking acceptance's thresholds (the torso limits are the paper's figures)."""

    min_steps: int = 20
    grf_not_above_fraction: float = 0.9
    median_grf_ratio_max: float = 0.8
    torso_pitch_abs_max_deg: float = 5.0
    torso_roll_abs_max_deg: float = 10.0


def _CaseKey(row):
    """A case: its seed and every swept value (the dotted scenario fields in the row)."""
    swept = tuple(sorted((k, repr(v)) for k, v in row.items() if "." in k))
    return (row.get("seed"), swept)


def PlatformPeakRates(spec) -> dict:
    """Each stabilised case of a sweep spec: the plate's largest commanded rate, deg/s.

    Args:
        spec: the family's :class:`~coman_drake.runs.sweep.SweepSpec` (its ``sweep.yaml``).

    Returns:
        {case key (seed and swept values, as the rows carry them): [about x, about y], deg/s,
        over the whole run (``PlatformParams.peak_rates_deg_s``)}.
    """
    return {_CaseKey({"seed": r.seed, **r.values}):
            r.scenario.platform.peak_rates_deg_s(r.scenario.duration_s)
            for r in ExpandSweep(spec) if r.baseline is None}


def CaseLabel(case) -> str:
    """A report case's label: its seed, or for a single run (:func:`RunCaseRows`) its name."""
    if case.get("seed") is not None:
        return str(case["seed"])
    return str(case.get("values", {}).get(RUN_NAME_KEY, "–"))


def _MeanOfFeet(values):
    """The mean of a [left, right] metric, None unless both are numbers."""
    if values is None or len(values) != 2 or any(v is None for v in values):
        return None
    return float(np.mean(values))


def _Walked(row) -> bool:
    return row.get("status") == "ok" and not row.get("fell") and not row.get("diverged")


def _Outcome(row) -> str:
    if row is None:
        return "missing"
    if row.get("status") != "ok":
        return "error"
    if row.get("diverged"):
        return "diverged"
    if row.get("fell"):
        return f"fell at {row.get('fall_time_s'):.1f} s" if row.get("fall_time_s") is not None \
            else "fell"
    return "walked"


def _Ratio(pair, compared: bool):
    """The ratio stabilised / baseline of a [stabilised, baseline] figure; None unless both walked."""
    if not compared or pair[0] is None or not pair[1]:
        return None
    return float(pair[0]) / float(pair[1])


def _Text(value, fmt="{:.2f}") -> str:
    return "–" if value is None else fmt.format(value)


def _RangeText(r) -> str:
    return "–" if r is None else f"{r[0]:.1f}…{r[1]:.1f}"


def _Range(row, key):
    value = row.get(key)
    return None if value is None else [float(value[0]), float(value[1])]


def PairWalkingRows(rows, baseline: str = "no_stabilizer"):
    """The family's cases: one dict per stabilised row with its baseline row (or None).

    Args:
        rows: sweep rows (dicts, ``LoadSweepResults(DIR).to_pylist()``), stabilised rows with
            ``baseline`` None and baseline rows with ``baseline`` = ``baseline``.
        baseline: the baseline configuration to pair with.

    Returns:
        list of ``{"key", "seed", "values", "stabilised", "baseline"}``, ordered by seed.

    Raises:
        ValueError: no stabilised row, or two rows of one configuration for the same case.
    """
    by_case = {}
    for row in rows:
        config = row.get("baseline") or STABILISED
        if config not in (STABILISED, baseline):
            continue
        case = by_case.setdefault(_CaseKey(row), {})
        if config in case:
            raise ValueError(f"two {config} rows for the case seed={row.get('seed')} "
                             f"(run ids {case[config].get('run_id')}, {row.get('run_id')})")
        case[config] = row
    cases = []
    for key, case in by_case.items():
        if STABILISED not in case:
            continue
        stab = case[STABILISED]
        cases.append({"key": key, "seed": stab.get("seed"),
                      "values": {k: v for k, v in stab.items() if "." in k},
                      "stabilised": stab, "baseline": case.get(baseline)})
    if not cases:
        raise ValueError("no stabilised walking row to report on (is this a walking sweep with "
                         f"baseline {baseline!r} beside every point?)")
    return sorted(cases, key=lambda c: (c["seed"] is None, c["seed"], c["key"]))


def RunCaseRows(metrics: dict, baseline: str = "no_stabilizer", scenario=None) -> list:
    """One ``coman-drake run`` of a walking scenario as the two rows of one case.

    Args:
        metrics: the run's ``metrics.json``: the stabilised run's metrics with the baseline's
            under ``"baseline"`` (``coman-drake run exp5 --out DIR``, without
            ``--no-baseline``).
        baseline: the baseline configuration the run must carry beside it (its metrics'
            ``name`` is the scenario's name with ``-no-stabilizer``, as ``ApplyBaseline`` names
            it).
        scenario: optional, the run's :class:`~coman_drake.scenario.Scenario`
            (``scenario.yaml``): the case then carries the plate's largest commanded rate.

    Returns:
        ``[stabilised_row, baseline_row]``: sweep-like rows (``status`` "ok", ``seed`` None,
        ``baseline`` None / ``baseline``) whose case key is the run's name (``run.name``), for
        :func:`WalkingFamilyReport` and :func:`PooledWalkingReport`; with ``scenario``, the
        stabilised row also has ``platform_peak_rate_deg_s`` ([about x, about y], deg/s).

    Raises:
        ValueError: not a walking run (no measured steps), or no baseline of that name beside it.
    """
    if not isinstance(metrics, dict) or not isinstance(metrics.get("name"), str):
        raise ValueError("a run's metrics.json: a dict with the scenario's 'name'")
    name = metrics["name"]
    expected = f"{name}-{baseline.replace('_', '-')}"
    base = metrics.get("baseline")
    if not isinstance(base, dict) or base.get("name") != expected:
        found = base.get("name") if isinstance(base, dict) else None
        raise ValueError(f"run {name!r}: no {baseline} baseline beside it (metrics.json "
                         f"'baseline' named {found!r}, expected {expected!r}; run it without "
                         "--no-baseline)")
    if metrics.get("steps_planned") is None or base.get("steps_planned") is None:
        raise ValueError(f"run {name!r}: not a walking run (no measured steps in metrics.json)")
    rows = []
    for config, m in ((None, metrics), (baseline, base)):
        row = {k: v for k, v in m.items() if k != "baseline"}
        row.update({RUN_NAME_KEY: name, "baseline": config, "seed": None, "status": "ok",
                    "run_id": f"{name}-{config or STABILISED}"})
        rows.append(row)
    if scenario is not None:
        rows[0]["platform_peak_rate_deg_s"] = [
            float(v) for v in scenario.platform.peak_rates_deg_s(scenario.duration_s)]
    return rows


def WalkingFamilyReport(rows, acceptance: WalkingAcceptance = WalkingAcceptance(),
                        baseline: str = "no_stabilizer", name: str = "", spec=None):
    """The acceptance's figures for one walking family (or several families' rows together).

    Args:
        rows: the family's sweep rows (:func:`PairWalkingRows`).
        acceptance: the thresholds.
        baseline: the baseline configuration each case is compared with.
        name: the family's name, for the tables.
        spec: optional, the family's sweep spec: each case then carries the plate's largest
            commanded rate (:func:`PlatformPeakRates`); without it, or for a row the spec
            does not draw, ``platform_peak_rate_deg_s`` is None (unless the stabilised row
            carries it, as :func:`RunCaseRows` rows do).

    Returns:
        dict with ``name``, ``acceptance`` (the thresholds), ``cases`` (per case: ``seed``,
        ``values``, ``outcome`` / ``baseline_outcome``, ``steps`` / ``steps_planned`` /
        ``baseline_steps``, ``grf_z_oscillation_N`` [stabilised, baseline], ``grf_ratio``,
        ``grf_ratio_sampled`` (the same ratio of ``grf_z_oscillation_sampled_N``, the former
        point-sampled measure, for comparison only; None for rows without it),
        ``grf_z_oscillation_local_N`` [stabilised, baseline] and ``grf_local_ratio`` (the
        variability about the neighbouring cycles, a diagnostic), ``grf_z_oscillation_plate_N``
        [stabilised, baseline] (the part the plate's tilt alone makes),
        ``landing_impact_residual_N`` [stabilised, baseline] (the landings' impact scatter
        given the plate's angle, mean of both feet) and ``landing_impact_ratio``,
        ``edge_fraction`` [stabilised, baseline], ``edge_ratio``, ``torso_pitch_range_deg``,
        ``torso_roll_range_deg`` (stabilised), ``baseline_torso_pitch_range_deg`` (a
        diagnostic: the baseline's pitch, deg; not an acceptance item), ``compared`` (both
        walked)) and ``summary``
        (counts, fractions, medians and one boolean per acceptance item, ``met`` if all hold;
        an item over no compared case is False); each case also has
        ``platform_peak_rate_deg_s`` ([about x, about y], deg/s, or None; see ``spec``).
    """
    rates = PlatformPeakRates(spec) if spec is not None else {}
    cases = []
    for pair in PairWalkingRows(rows, baseline):
        s, b = pair["stabilised"], pair["baseline"]
        compared = b is not None and _Walked(s) and _Walked(b)
        grf = [s.get("grf_z_oscillation_N"), None if b is None else b.get("grf_z_oscillation_N")]
        sampled = [s.get("grf_z_oscillation_sampled_N"),
                   None if b is None else b.get("grf_z_oscillation_sampled_N")]
        edge = [s.get("cop_at_sole_edge_fraction"),
                None if b is None else b.get("cop_at_sole_edge_fraction")]
        local = [s.get("grf_z_oscillation_local_N"),
                 None if b is None else b.get("grf_z_oscillation_local_N")]
        plate = [s.get("grf_z_oscillation_plate_N"),
                 None if b is None else b.get("grf_z_oscillation_plate_N")]
        landing = [_MeanOfFeet(s.get("landing_impact_residual_N")),
                   None if b is None else _MeanOfFeet(b.get("landing_impact_residual_N"))]
        cases.append({
            "seed": pair["seed"], "values": pair["values"],
            "outcome": _Outcome(s), "baseline_outcome": _Outcome(b),
            "steps": s.get("steps"), "steps_planned": s.get("steps_planned"),
            "baseline_steps": None if b is None else b.get("steps"),
            "grf_z_oscillation_N": grf, "grf_ratio": _Ratio(grf, compared),
            "grf_ratio_sampled": _Ratio(sampled, compared),
            "grf_z_oscillation_local_N": local, "grf_local_ratio": _Ratio(local, compared),
            "grf_z_oscillation_plate_N": plate,
            "landing_impact_residual_N": landing,
            "landing_impact_ratio": _Ratio(landing, compared),
            "edge_fraction": edge, "edge_ratio": _Ratio(edge, compared),
            "torso_pitch_range_deg": _Range(s, "torso_pitch_range_deg"),
            "torso_roll_range_deg": _Range(s, "torso_roll_range_deg"),
            "baseline_torso_pitch_range_deg": (
                None if b is None else _Range(b, "torso_pitch_range_deg")),
            "compared": compared,
            "platform_peak_rate_deg_s": rates.get(pair["key"],
                                                  s.get("platform_peak_rate_deg_s")),
        })
    a = acceptance
    baseline_walks = [c for c in cases if c["baseline_outcome"] == "walked"]
    lost = [c for c in baseline_walks if c["outcome"] != "walked"]
    ratios = np.array([c["grf_ratio"] for c in cases if c["grf_ratio"] is not None])
    sampled = [c["grf_ratio_sampled"] for c in cases if c["grf_ratio_sampled"] is not None]
    local = [c["grf_local_ratio"] for c in cases if c["grf_local_ratio"] is not None]
    landing = [c["landing_impact_ratio"] for c in cases if c["landing_impact_ratio"] is not None]
    plate_share = [c["grf_z_oscillation_plate_N"][1] / c["grf_z_oscillation_N"][1]
                   for c in cases if c["compared"] and c["grf_z_oscillation_plate_N"][1] is not None
                   and c["grf_z_oscillation_N"][1]]
    compared = [c for c in cases if c["compared"]]
    edge_s = [c["edge_fraction"][0] for c in compared if c["edge_fraction"][0] is not None]
    edge_b = [c["edge_fraction"][1] for c in compared if c["edge_fraction"][1] is not None]
    few_steps = [c for c in cases if c["steps"] is None or c["steps"] < a.min_steps]

    def _within(c, key, limit):
        r = c[key]
        return r is not None and -limit <= r[0] and r[1] <= limit

    torso_out = [c for c in cases if c["outcome"] == "walked" and not (
        _within(c, "torso_pitch_range_deg", a.torso_pitch_abs_max_deg)
        and _within(c, "torso_roll_range_deg", a.torso_roll_abs_max_deg))]
    not_above = float(np.mean(ratios <= 1.0)) if ratios.size else None
    median_ratio = float(np.median(ratios)) if ratios.size else None
    summary = {
        "cases": len(cases), "compared": len(compared),
        "stabilised_walked": sum(c["outcome"] == "walked" for c in cases),
        "baseline_walked": len(baseline_walks),
        "fell_where_baseline_walks": len(lost),
        "fewer_steps_than_min": len(few_steps),
        "grf_not_above_fraction": not_above, "grf_ratio_median": median_ratio,
        "grf_ratio_range": [float(ratios.min()), float(ratios.max())] if ratios.size else None,
        # The former, point-sampled measure (runs.metrics.WalkingMetrics): for comparison only.
        "grf_ratio_sampled_median": float(np.median(sampled)) if sampled else None,
        # Diagnostics, not acceptance (runs.metrics._GrfDrift): the ratio of the variability
        # about the neighbouring cycles, and the share of the baseline's variability that the
        # plate's tilt alone makes (the normal force's cos), medians over the compared cases.
        "grf_local_ratio_median": float(np.median(local)) if local else None,
        "grf_plate_share_median": float(np.median(plate_share)) if plate_share else None,
        # ... and of the landings' impact scatter about a smooth function of the plate's angle
        # (runs.metrics.LandingRegularity, mean of both feet), stabilised / baseline.
        "landing_impact_ratio_median": float(np.median(landing)) if landing else None,
        "edge_fraction_median": [float(np.median(edge_s)) if edge_s else None,
                                 float(np.median(edge_b)) if edge_b else None],
        "torso_outside_limits": len(torso_out),
    }
    items = {
        "no_fall_where_baseline_walks": not lost,
        "steps": not few_steps,
        "grf_not_above": not_above is not None and not_above >= a.grf_not_above_fraction,
        "grf_median": median_ratio is not None and median_ratio <= a.median_grf_ratio_max,
        "torso": not torso_out and summary["stabilised_walked"] > 0,
        "edge_median": bool(edge_s and edge_b and np.median(edge_s) <= np.median(edge_b)),
    }
    summary["items"] = items
    summary["met"] = all(items.values())
    return {"name": name, "acceptance": dataclasses.asdict(a), "cases": cases,
            "summary": summary}


def PooledWalkingReport(families, acceptance: WalkingAcceptance = WalkingAcceptance(),
                        baseline: str = "no_stabilizer") -> dict:
    """The acceptance's figures over the cases of several families at once, reported beside the
    per-family reading: the cases of every family taken as one set (e.g. the held-out families
    with exp5, exp5-sagittal and exp5-lateral); one group's miss can hide in the pool, so the
    per-family figures are always given with it.

    Args:
        families: ``[(name, rows), …]`` or ``[(name, rows, spec), …]``, each family's name, sweep
            rows and optionally its sweep spec (its cases then keep the plate's peak rate, as
            in :func:`WalkingFamilyReport`); a case keeps its family in its key (the same seed
            in two families is two cases).
        acceptance: the thresholds (as :func:`WalkingFamilyReport`).
        baseline: the baseline configuration each case is compared with.

    Returns:
        :func:`WalkingFamilyReport`'s dict, named "all families pooled".
    """
    rows = []
    for name, family, *spec in families:
        rates = PlatformPeakRates(spec[0]) if spec and spec[0] is not None else {}
        for r in family:
            row = dict(r, **{"sweep.family": name})
            rate = rates.get(_CaseKey(r)) if r.get("baseline") is None else None
            if rate is not None:  # the key changes with the family: the rate travels in the row
                row["platform_peak_rate_deg_s"] = rate
            rows.append(row)
    return WalkingFamilyReport(rows, acceptance, baseline, name="all families pooled")


def FormatWalkingReport(report) -> str:
    """The report as Markdown: the acceptance items, then one row per case."""
    s, a = report["summary"], report["acceptance"]
    f = _Text
    it = {k: "**met**" if ok else "**missed**" for k, ok in s["items"].items()}
    lines = [f"## {report['name'] or 'walking family'}: {s['cases']} cases, "
             f"{s['compared']} where both walked", "",
             "| acceptance | measured | |", "|---|---|---|",
             f"| no fall or divergence where the baseline walks | {s['fell_where_baseline_walks']}"
             f" of {s['baseline_walked']} lost | {it['no_fall_where_baseline_walks']} |",
             f"| measured steps >= {a['min_steps']} | {s['fewer_steps_than_min']} cases fewer |"
             f" {it['steps']} |",
             f"| GRF variability stabilised <= baseline in >= "
             f"{a['grf_not_above_fraction']:.0%} | {f(s['grf_not_above_fraction'], '{:.0%}')} |"
             f" {it['grf_not_above']} |",
             f"| median GRF ratio <= {a['median_grf_ratio_max']} | {f(s['grf_ratio_median'])}"
             f" (range {f(s['grf_ratio_range'] and s['grf_ratio_range'][0])}–"
             f"{f(s['grf_ratio_range'] and s['grf_ratio_range'][1])}; the former sampled "
             f"measure's median {f(s.get('grf_ratio_sampled_median'))}) | {it['grf_median']} |",
             f"| torso pitch within ±{a['torso_pitch_abs_max_deg']:g}°, roll ±"
             f"{a['torso_roll_abs_max_deg']:g}° | {s['torso_outside_limits']} walking cases "
             f"outside | {it['torso']} |",
             f"| edge loading median not above the baseline's | "
             f"{f(s['edge_fraction_median'][0], '{:.0%}')} vs "
             f"{f(s['edge_fraction_median'][1], '{:.0%}')} | {it['edge_median']} |", "",
             f"Diagnostics (not acceptance items): the median ratio of the variability about "
             f"the neighbouring cycles (a slow drift removed) {f(s.get('grf_local_ratio_median'))}"
             f"; the plate tilt's part of the baseline's variability, median "
             f"{f(s.get('grf_plate_share_median'), '{:.0%}')}; the median ratio of the "
             f"landings' impact scatter given the plate's angle "
             f"{f(s.get('landing_impact_ratio_median'))}.", "",
             "| seed | plate's peak rate deg/s (x / y) | stabilised | baseline | steps | GRF N "
             "(stab / base) | ratio | edge (stab / base) | torso pitch deg | torso roll deg | "
             "baseline torso pitch deg |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    for c in report["cases"]:
        g, e = c["grf_z_oscillation_N"], c["edge_fraction"]
        p, r = c["torso_pitch_range_deg"], c["torso_roll_range_deg"]
        rate = c.get("platform_peak_rate_deg_s")
        rate = "–" if rate is None else f"{rate[0]:.1f} / {rate[1]:.1f}"
        lines.append(f"| {CaseLabel(c)} | {rate} | {c['outcome']} | {c['baseline_outcome']} | "
                     f"{c['steps']} / {c['baseline_steps']} | {f(g[0])} / {f(g[1])} | "
                     f"{f(c['grf_ratio'])} | {f(e[0], '{:.0%}')} / {f(e[1], '{:.0%}')} | "
                     f"{_RangeText(p)} | {_RangeText(r)} | "
                     f"{_RangeText(c['baseline_torso_pitch_range_deg'])} |")
    return "\n".join(lines) + "\n"


__all__ = ["FormatWalkingReport", "PairWalkingRows", "PlatformPeakRates", "PooledWalkingReport",
           "RUN_NAME_KEY", "CaseLabel", "RunCaseRows", "WalkingAcceptance", "WalkingFamilyReport"]
