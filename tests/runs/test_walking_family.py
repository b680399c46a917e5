"""runs.walking_family and `coman-drake walking`: the walking acceptance over a walking family."""

import json
from pathlib import Path

import pytest

from coman_drake.cli import main
from coman_drake.plotting import PlotWalkingRates
from coman_drake.runs.sweep import ExpandSweep, ParseSweepSpec, WriteRow
from coman_drake.runs.walking_family import (
    FormatWalkingReport,
    PairWalkingRows,
    RunCaseRows,
    WalkingAcceptance,
    WalkingFamilyReport,
)
from coman_drake.scenario import LoadScenario

SPECS = Path(__file__).resolve().parents[2] / "coman_drake" / "runs" / "sweeps"


def _SweepDir(fam, spec_name):
    """``fam`` as `coman-drake sweep` leaves it: the effective spec of the shipped ``spec_name``
    (its base made absolute, what RunSweep writes) as ``sweep.yaml``; returns its path.
    """
    fam.mkdir()
    (fam / "sweep.yaml").write_text(ParseSweepSpec(SPECS / spec_name).text)
    return fam / "sweep.yaml"


def _row(seed, baseline, grf, edge=0.3, fell=False, steps=24, pitch=(-2.0, 1.0), roll=(-1.0, 1.0),
         step_time=1.0, status="ok"):
    return {"run_id": f"{seed}-{baseline}-{step_time}", "seed": seed, "baseline": baseline,
            "walking.pattern.step_time_s": step_time, "status": status, "fell": fell,
            "fall_time_s": 3.0 if fell else None, "diverged": False, "steps": steps,
            "steps_planned": 24, "grf_z_oscillation_N": grf, "cop_at_sole_edge_fraction": edge,
            "torso_pitch_range_deg": list(pitch), "torso_roll_range_deg": list(roll)}


def _family(ratios, edges=None):
    """One case per ratio: the baseline's GRF 10 N, the stabilised 10·ratio."""
    rows = []
    for seed, ratio in enumerate(ratios):
        edge_s, edge_b = (edges[seed] if edges else (0.3, 0.4))
        rows += [_row(seed, None, 10.0 * ratio, edge_s), _row(seed, "no_stabilizer", 10.0, edge_b)]
    return rows


def test_cases_pair_by_seed_and_swept_values_and_ignore_other_baselines():
    """Rows pair into cases by seed and swept values; other baselines are ignored."""
    rows = [_row(0, None, 5.0, step_time=0.8), _row(0, "no_stabilizer", 10.0, step_time=0.8),
            _row(0, None, 6.0, step_time=1.2), _row(0, "no_stabilizer", 3.0, step_time=1.2),
            _row(0, "no_adaptation", 1.0, step_time=0.8)]
    cases = PairWalkingRows(rows)
    assert len(cases) == 2
    by_time = {c["values"]["walking.pattern.step_time_s"]: c for c in cases}
    assert by_time[0.8]["baseline"]["grf_z_oscillation_N"] == 10.0
    assert by_time[1.2]["baseline"]["grf_z_oscillation_N"] == 3.0
    report = WalkingFamilyReport(rows)
    assert sorted(c["grf_ratio"] for c in report["cases"]) == [0.5, 2.0]
    # Rows without the former sampled measure have no sampled ratio; rows with it do, apart.
    assert all(c["grf_ratio_sampled"] is None for c in report["cases"])
    assert report["summary"]["grf_ratio_sampled_median"] is None
    for r, sampled in zip(rows[:4], (6.0, 4.0, 9.0, 3.0)):
        r["grf_z_oscillation_sampled_N"] = sampled
    report = WalkingFamilyReport(rows)
    assert sorted(c["grf_ratio_sampled"] for c in report["cases"]) == [1.5, 3.0]
    assert sorted(c["grf_ratio"] for c in report["cases"]) == [0.5, 2.0]
    assert report["summary"]["grf_ratio_sampled_median"] == pytest.approx(2.25)
    assert "former sampled measure's median 2.25" in FormatWalkingReport(report)



def test_the_drift_diagnostics_are_reported_beside_the_acceptance_but_do_not_decide_it():
    """The ratio about the neighbouring cycles and the plate tilt's share of the baseline's
    variability are medians over the compared cases; a family that misses the median GRF
    ratio stays missed whatever they read.
    """
    rows = _family([0.9, 0.95, 1.0])
    assert WalkingFamilyReport(rows)["summary"]["grf_local_ratio_median"] is None
    for k, r in enumerate(rows):  # stabilised, baseline alternate
        stab = r["baseline"] is None
        r["grf_z_oscillation_local_N"] = (1.0 + k) if stab else 4.0
        r["grf_z_oscillation_plate_N"] = 2.0 if stab else 5.0 + k
    report = WalkingFamilyReport(rows)
    s = report["summary"]
    assert [c["grf_local_ratio"] for c in report["cases"]] == [0.25, 0.75, 1.25]
    assert s["grf_local_ratio_median"] == pytest.approx(0.75)
    assert s["grf_plate_share_median"] == pytest.approx(0.8)  # baselines: 6, 8, 10 N of 10 N
    assert not s["items"]["grf_median"] and not s["met"]
    assert s["landing_impact_ratio_median"] is None  # no row has the landing measure
    for k, r in enumerate(rows):
        r["landing_impact_residual_N"] = [5.0, 7.0] if r["baseline"] is None else [20.0, 4.0 * k]
    s = WalkingFamilyReport(rows)["summary"]
    assert s["landing_impact_ratio_median"] == pytest.approx(6.0 / 16.0)  # baselines 12, 16, 20
    text = FormatWalkingReport(report)
    assert "neighbouring cycles (a slow drift removed) 0.75" in text and "median 80%" in text

def test_two_rows_of_one_case_or_no_stabilised_row_are_refused():
    """Two stabilised rows of one case, or none at all, are refused."""
    with pytest.raises(ValueError, match="two stabilised rows"):
        PairWalkingRows([_row(0, None, 1.0), _row(0, None, 2.0) | {"run_id": "other"}])
    with pytest.raises(ValueError, match="no stabilised walking row"):
        PairWalkingRows([_row(0, "no_stabilizer", 1.0)])


def test_the_acceptance_items_follow_the_walking_acceptance_thresholds():
    """Each acceptance item is met or missed at its threshold, independently of the others."""
    # Nine of ten at or below the baseline, median 0.7, edges lower: every item met.
    report = WalkingFamilyReport(_family([0.5, 0.6, 0.6, 0.7, 0.7, 0.7, 0.7, 0.8, 0.9, 1.2]))
    s = report["summary"]
    assert s["grf_not_above_fraction"] == pytest.approx(0.9)
    assert s["grf_ratio_median"] == pytest.approx(0.7)
    assert s["met"] and all(s["items"].values())
    # Median above 0.8: that item alone is missed.
    s = WalkingFamilyReport(_family([0.9] * 9 + [0.5]))["summary"]
    assert not s["items"]["grf_median"] and s["items"]["grf_not_above"] and not s["met"]
    # Two of ten above the baseline (80 % < 90 %).
    s = WalkingFamilyReport(_family([0.5] * 8 + [1.1, 1.2]))["summary"]
    assert not s["items"]["grf_not_above"] and s["items"]["grf_median"]
    # Edge loading above the baseline's in the median.
    s = WalkingFamilyReport(_family([0.5] * 4, edges=[(0.5, 0.3)] * 4))["summary"]
    assert not s["items"]["edge_median"]
    assert s["edge_fraction_median"] == [0.5, 0.3]


def test_a_fall_where_the_baseline_walks_fails_and_is_not_compared():
    """A stabilised fall where the baseline walks is a loss and no ratio; where both fall, not a loss."""
    rows = _family([0.5, 0.5, 0.5])
    rows[0] = _row(0, None, 2.0, fell=True, steps=6)
    report = WalkingFamilyReport(rows)
    s = report["summary"]
    assert s["fell_where_baseline_walks"] == 1 and not s["items"]["no_fall_where_baseline_walks"]
    assert s["fewer_steps_than_min"] == 1 and not s["items"]["steps"]
    assert s["compared"] == 2 and report["cases"][0]["grf_ratio"] is None
    assert report["cases"][0]["outcome"] == "fell at 3.0 s"
    # Where the baseline falls too, the stabilised fall is not a loss (but still few steps).
    rows[1] = _row(0, "no_stabilizer", 10.0, fell=True, steps=5)
    s = WalkingFamilyReport(rows)["summary"]
    assert s["fell_where_baseline_walks"] == 0 and s["baseline_walked"] == 2


def test_torso_limits_are_the_papers():
    """The torso item reads the paper's limits (pitch ±5°, roll ±10°), or stricter ones given."""
    rows = _family([0.5, 0.5])
    rows[0] = _row(0, None, 5.0, pitch=(-5.5, 1.0))
    assert not WalkingFamilyReport(rows)["summary"]["items"]["torso"]
    rows[0] = _row(0, None, 5.0, pitch=(-4.9, 4.9), roll=(-9.9, 9.9))
    assert WalkingFamilyReport(rows)["summary"]["items"]["torso"]
    strict = WalkingAcceptance(torso_roll_abs_max_deg=5.0)
    assert not WalkingFamilyReport(rows, strict)["summary"]["items"]["torso"]


def test_markdown_lists_every_case_and_every_item():
    """The markdown report has a row per case and a line per acceptance item."""
    report = WalkingFamilyReport(_family([0.5, 1.5]), name="fam")
    text = FormatWalkingReport(report)
    assert text.startswith("## fam: 2 cases, 2 where both walked")
    assert text.count("**missed**") + text.count("**met**") == 6
    assert "| 1 | – | walked | walked | 24 / 24 | 15.00 / 10.00 | 1.50 |" in text


def test_cli_walking_writes_the_report_table_and_figure(tmp_path, capsys):
    """`coman-drake walking DIR` judges one family and writes walking.json, .md and .png."""
    fam = tmp_path / "fam"
    _SweepDir(fam, "walking_train_constant.yaml")
    for r in _family([0.5, 0.7, 1.1]):
        WriteRow(fam / "runs", r)
    assert main(["walking", str(fam), "--out", str(tmp_path / "out")]) == 0
    out = capsys.readouterr().out
    assert "walking_train_constant: 3 cases" in out and "GRF ratio median 0.70" in out
    assert "acceptance missed (grf_not_above)" in out  # 1.1 of 3: 67 % at or below
    written = json.loads((tmp_path / "out" / "walking.json").read_text())
    assert written["pooled"] is None  # one family: nothing to pool
    report = written["families"][0]
    assert report["summary"]["grf_ratio_median"] == pytest.approx(0.7)
    assert (tmp_path / "out" / "walking.png").stat().st_size > 10_000
    assert "walking_train_constant" in (tmp_path / "out" / "walking.md").read_text()
    # These rows' values are not the spec's draws: no rates, so no rates figure.
    assert not (tmp_path / "out" / "walking_rates.png").exists()


def test_cli_walking_pools_several_families(tmp_path, capsys):
    """Two families: each judged alone, then all their cases together (the same seeds in both
    families stay two cases).
    """
    for name, ratios in (("constant", [0.5, 0.7]), ("ramp", [0.9, 0.95])):
        fam = tmp_path / name
        _SweepDir(fam, f"walking_train_{name}.yaml")
        for r in _family(ratios):
            WriteRow(fam / "runs", r)
    assert main(["walking", str(tmp_path / "constant"), str(tmp_path / "ramp"), "--out",
                 str(tmp_path / "out")]) == 0
    out = capsys.readouterr().out
    assert "walking_train_ramp: 2 cases" in out and "GRF ratio median 0.93" in out
    assert "all families pooled: 4 cases" in out and "GRF ratio median 0.80" in out
    pooled = json.loads((tmp_path / "out" / "walking.json").read_text())["pooled"]
    assert pooled["summary"]["compared"] == 4
    assert pooled["summary"]["grf_ratio_median"] == pytest.approx(0.8)
    assert "## all families pooled: 4 cases" in (tmp_path / "out" / "walking.md").read_text()


def test_cli_walking_refuses_a_directory_that_is_not_a_sweep(tmp_path, capsys):
    """`walking` on a directory without sweep.yaml is refused, and writes nothing."""
    assert main(["walking", str(tmp_path), "--out", str(tmp_path / "out")]) != 0
    assert "no sweep.yaml" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()


def test_the_baselines_torso_pitch_is_reported_but_does_not_decide_the_torso_item():
    """The baseline's pitch range is a per-case diagnostic column (a levelled
    baseline that rocks); the torso item reads the stabilised runs only.
    """
    rows = [_row(0, None, 5.0), _row(0, "no_stabilizer", 10.0, pitch=(-7.0, 7.5)),
            _row(1, None, 5.0), _row(1, "no_stabilizer", 10.0, fell=True, pitch=(-30.0, 2.0))]
    report = WalkingFamilyReport(rows)
    assert [c["baseline_torso_pitch_range_deg"] for c in report["cases"]] == [[-7.0, 7.5],
                                                                              [-30.0, 2.0]]
    assert report["summary"]["items"]["torso"]
    text = FormatWalkingReport(report)
    assert "baseline torso pitch deg" in text and "-7.0…7.5 |" in text
    lone = WalkingFamilyReport([_row(2, None, 5.0)])
    assert lone["cases"][0]["baseline_torso_pitch_range_deg"] is None
    assert "| -2.0…1.0 | -1.0…1.0 | – |" in FormatWalkingReport(lone)


def _spec_rows(spec, ratio=0.5):
    """Rows for every case the spec draws (its own seeds and values), the baseline's GRF 10 N."""
    rows = []
    for run in ExpandSweep(spec):
        grf = 10.0 * (ratio if run.baseline is None else 1.0)
        rows.append({**_row(run.seed, run.baseline, grf), **run.values,
                     "run_id": run.run_id})
    return rows


def test_each_case_carries_the_plates_peak_rate_drawn_by_the_spec():
    """With the family's spec, each case has the plate's largest commanded rate, deg/s: on the
    ramp family |target_deg|/ramp_s per axis (offset 0, and the ramp ends inside the run).
    """
    spec = ParseSweepSpec(SPECS / "walking_train_ramp.yaml")
    rows = _spec_rows(spec)
    report = WalkingFamilyReport(rows, spec=spec)
    assert len(report["cases"]) == 8
    base = LoadScenario(spec.base)  # the ramps' start and the run's length: the base scenario's
    assert base.duration_s == 34.0 and spec.duration_s is None
    for c in report["cases"]:
        v = c["values"]
        for axis in ("roll", "pitch"):
            assert getattr(base.platform, axis).start_s + v[f"platform.{axis}.ramp_s"] < 34.0
        expected = [abs(v[f"platform.{a}.target_deg"]) / v[f"platform.{a}.ramp_s"]
                    for a in ("roll", "pitch")]
        assert c["platform_peak_rate_deg_s"] == pytest.approx(expected, rel=1e-9)
    text = FormatWalkingReport(report)
    c = report["cases"][0]
    rate = c["platform_peak_rate_deg_s"]
    assert f"| {c['seed']} | {rate[0]:.1f} / {rate[1]:.1f} | walked |" in text
    # Without the spec, or for a case the spec does not draw, there is no rate.
    assert all(c["platform_peak_rate_deg_s"] is None
               for c in WalkingFamilyReport(rows)["cases"])
    assert all(c["platform_peak_rate_deg_s"] is None
               for c in WalkingFamilyReport(_family([0.5, 0.7]), spec=spec)["cases"])


def test_the_rates_figure_needs_rates():
    """The rates figure refuses reports whose cases carry no plate rate."""
    with pytest.raises(ValueError, match="platform_peak_rate_deg_s"):
        PlotWalkingRates([WalkingFamilyReport(_family([0.5, 0.7]))])


def test_cli_walking_draws_the_outcomes_against_the_plates_rate(tmp_path, capsys):
    """With the spec's own draws `walking` writes the outcomes against the plate's rate."""
    fam = tmp_path / "fam"
    _SweepDir(fam, "walking_train_ramp.yaml")
    spec = ParseSweepSpec(fam / "sweep.yaml")
    for r in _spec_rows(spec):
        WriteRow(fam / "runs", r)
    assert main(["walking", str(fam), "--out", str(tmp_path / "out")]) == 0
    assert "walking_rates.png" in capsys.readouterr().out
    assert (tmp_path / "out" / "walking_rates.png").stat().st_size > 10_000
    report = json.loads((tmp_path / "out" / "walking.json").read_text())["families"][0]
    assert all(len(c["platform_peak_rate_deg_s"]) == 2 for c in report["cases"])


def _run_metrics(name, grf, base_grf, fell=False, edge=(0.25, 0.3)):
    """A `coman-drake run` metrics.json of a walking scenario with its baseline beside it."""
    def one(label, g, e, f):
        return {"name": label, "fell": f, "fall_time_s": 9.0 if f else None, "diverged": False,
                "steps": 5 if f else 25, "steps_planned": 25, "grf_z_oscillation_N": g,
                "cop_at_sole_edge_fraction": e, "torso_pitch_range_deg": [-1.0, 0.5],
                "torso_roll_range_deg": [-0.7, 0.6]}
    metrics = one(name, grf, edge[0], fell)
    metrics["baseline"] = one(f"{name}-no-stabilizer", base_grf, edge[1], False)
    return metrics


def test_a_single_walking_run_is_one_case_named_by_its_scenario():
    """A `coman-drake run` of a walking scenario with its baseline is one case, by its name."""
    rows = RunCaseRows(_run_metrics("exp5-lateral", 4.0, 5.0))
    assert [r["baseline"] for r in rows] == [None, "no_stabilizer"]
    report = WalkingFamilyReport(rows + RunCaseRows(_run_metrics("exp5", 1.0, 4.0)))
    by_name = {c["values"]["run.name"]: c for c in report["cases"]}
    assert by_name["exp5-lateral"]["grf_ratio"] == pytest.approx(0.8)
    assert by_name["exp5"]["grf_ratio"] == pytest.approx(0.25)
    assert report["summary"]["grf_ratio_median"] == pytest.approx(0.525)
    assert "| exp5-lateral | – | walked | walked | 25 / 25 | 4.00 / 5.00 | 0.80 |" in \
        FormatWalkingReport(report)
    # A stabilised fall where the baseline walks is a lost case, not a ratio.
    fell = WalkingFamilyReport(RunCaseRows(_run_metrics("exp5", 1.0, 4.0, fell=True)))
    assert fell["summary"]["fell_where_baseline_walks"] == 1
    assert fell["cases"][0]["grf_ratio"] is None


def test_a_run_without_its_baseline_or_without_walking_is_refused():
    """A run without its no-stabilizer baseline, with another one, or not walking is refused."""
    alone = _run_metrics("exp5", 1.0, 4.0)
    del alone["baseline"]
    with pytest.raises(ValueError, match="no no_stabilizer baseline beside it"):
        RunCaseRows(alone)
    other = _run_metrics("exp5", 1.0, 4.0)
    other["baseline"]["name"] = "exp5-no-adaptation"
    with pytest.raises(ValueError, match="expected 'exp5-no-stabilizer'"):
        RunCaseRows(other)
    standing = _run_metrics("exp4", 1.0, 4.0)
    standing["steps_planned"] = None
    with pytest.raises(ValueError, match="not a walking run"):
        RunCaseRows(standing)


def test_cli_walking_judges_runs_alone_and_pooled_with_a_family(tmp_path, capsys):
    """--runs: the runs form one more group, judged alone and in the pooled reading."""
    fam = tmp_path / "fam"
    _SweepDir(fam, "walking_train_constant.yaml")
    for r in _family([0.5, 0.6, 0.7]):
        WriteRow(fam / "runs", r)
    dirs = []
    for name, grf in (("exp5", 1.0), ("exp5-sagittal", 3.6), ("exp5-lateral", 3.7)):
        d = tmp_path / name
        d.mkdir()
        (d / "metrics.json").write_text(json.dumps(_run_metrics(name, grf, 4.0)))
        dirs.append(str(d))
    assert main(["walking", str(fam), "--runs", *dirs, "--out", str(tmp_path / "out")]) == 0
    out = capsys.readouterr().out
    assert "runs: exp5, exp5-sagittal, exp5-lateral: 3 cases" in out
    assert "GRF ratio median 0.90; acceptance missed (grf_median)" in out  # 0.25, 0.9, 0.925
    assert "all families pooled: 6 cases" in out and "GRF ratio median 0.65" in out
    written = json.loads((tmp_path / "out" / "walking.json").read_text())
    assert written["families"][1]["summary"]["items"]["grf_median"] is False
    assert written["pooled"]["summary"]["met"] is True
    # Runs alone, without a family, are a report too; a directory without metrics.json is not.
    assert main(["walking", "--runs", dirs[0], "--out", str(tmp_path / "out2")]) == 0
    capsys.readouterr()
    assert main(["walking", "--runs", str(fam), "--out", str(tmp_path / "out3")]) != 0
    assert "no metrics.json" in capsys.readouterr().err
    assert main(["walking", "--out", str(tmp_path / "out4")]) != 0
    assert "at least one sweep DIR or SPEC, or one --runs" in capsys.readouterr().err


def test_the_pooled_reading_keeps_each_cases_plate_rate(tmp_path, capsys):
    """Pooling adds the family to a case's key; the plate's peak rate drawn by the family's spec
    stays with the case (and a single run's rate from its scenario).
    """
    dirs = []
    for name in ("constant", "ramp"):
        fam = tmp_path / name
        _SweepDir(fam, f"walking_train_{name}.yaml")
        for r in _spec_rows(ParseSweepSpec(fam / "sweep.yaml")):
            WriteRow(fam / "runs", r)
        dirs.append(str(fam))
    assert main(["walking", *dirs, "--out", str(tmp_path / "out")]) == 0
    capsys.readouterr()
    written = json.loads((tmp_path / "out" / "walking.json").read_text())
    per_family = [c["platform_peak_rate_deg_s"] for f in written["families"] for c in f["cases"]]
    pooled = [c["platform_peak_rate_deg_s"] for c in written["pooled"]["cases"]]
    assert all(r is not None and len(r) == 2 for r in pooled)
    assert sorted(map(tuple, pooled)) == sorted(map(tuple, per_family))
