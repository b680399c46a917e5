"""The COMTEST bench (coman_drake.bench.comtest) and its commands: the trials it builds, the
scorer shared by simulated and recorded trials, the run on Dask (with a stand-in trial that
simulates nothing: tests/bench/fake_trials.py), resume, the records, the figures, the folder's
one schema, and the CLI's errors.
"""

import json
import math
from pathlib import Path

import numpy as np
import pytest
from fake_trials import DELAY_SAMPLES, GAIN, ExecuteFakeTrial

from coman_drake import cli
from coman_drake._internal import comtest
from coman_drake.bench import comtest as bench

SAMPLE_TRIAL = Path(__file__).resolve().parents[1] / "_internal" / "data" / "comtest_prts_sample.csv"


def test_the_default_bench_is_the_protocol():
    """6 PRTS amplitudes and 3 for each transient protocol, 2 axes, 3 configurations: 72
    trials, each id distinct, each scenario the stimulus's length plus the plate's delay.
    """
    runs = bench.BenchRuns(bench.BenchConfig())
    assert len(runs) == (6 + 3 + 3) * 2 * 3
    assert len({r.run_id for r in runs}) == len(runs)
    for run in runs:
        v = run.values
        assert run.baseline == bench.CONFIGURATIONS[v["configuration"]]
        samples = len(bench.Stimulus(v["protocol"], v["amplitude_pp_deg"]))
        assert run.scenario.duration_s == pytest.approx(samples / 100 + 0.06)
        assert run.scenario.analysis.log_sway
        moving = getattr(run.scenario.platform, v["axis"])
        still = run.scenario.platform.roll if v["axis"] == "pitch" else run.scenario.platform.pitch
        assert moving.type == bench.PROTOCOLS[v["protocol"]]
        assert moving.amplitude_pp_deg == v["amplitude_pp_deg"] and still.type == "constant"
    prts = {r.values["amplitude_pp_deg"] for r in runs if r.values["protocol"] == "prts"}
    assert prts == {0.5, 1.0, 2.0, 4.0, 8.0, 16.0}


@pytest.mark.parametrize("field, value, pattern", [
    ("protocols", ["prts", "walk"], r"protocols = \['prts', 'walk'\]: accepted"),
    ("axes", [], r"axes = \[\]: accepted"),
    ("configurations", ["stabilised", "stabilised"], r"configurations .*distinct"),
    ("amplitudes_pp_deg", [0.0], r"amplitudes_pp_deg = \[0.0\]: accepted numbers in \(0, 30\]"),
    ("sensing", "noisy", r"sensing = 'noisy': accepted"),
])
def test_a_bad_bench_configuration_names_the_field(field, value, pattern):
    """Every field of the bench's configuration is checked before anything runs."""
    with pytest.raises(ValueError, match=pattern):
        bench.BenchConfig(**{field: value}).validate()


def test_the_scorer_reads_the_plates_own_motion_as_gain_one():
    """ScoreResponse (the one scorer): a sway equal to the plate's tilt (the stimulus 4
    samples late) scores gain 1, phase 0, coherence 1; the human likeness is a number for the
    1° p-p trial about pitch only.
    """
    stimulus = comtest.PrtsStimulus(1.0)
    plate = np.concatenate([np.zeros(4), stimulus[:-4]])
    score = bench.ScoreResponse("prts", 1.0, plate)
    np.testing.assert_allclose(score["gain"], 1.0, atol=1e-9)
    np.testing.assert_allclose(score["phase_deg"], 0.0, atol=1e-6)
    np.testing.assert_allclose(score["coherence"], 1.0, atol=1e-9)
    assert len(score["frf_real"]) == 11 and math.isfinite(score["human_likeness"])
    assert bench.ScoreResponse("prts", 1.0, plate, axis="roll")["human_likeness"] is None
    assert bench.ScoreResponse("prts", 2.0, 2 * plate)["human_likeness"] is None
    with pytest.raises(ValueError, match="prts scoring: 6000 samples, fewer than the 6193"):
        bench.ScoreResponse("prts", 1.0, plate[:6000])


def test_a_fallen_trial_is_reported_not_scored():
    """A row that fell gives a record with fell true, scored false and no score keys."""
    run = bench.BenchRuns(bench.BenchConfig(protocols=["prts"], axes=["pitch"],
                                            amplitudes_pp_deg=[16.0],
                                            configurations=["no_stabilizer"]))[0]
    record = bench.ScoreTrial(ExecuteFakeTrial(run))
    assert record["fell"] and not record["scored"] and "gain" not in record
    assert record["note"] == "fell: not scored"


def _SmallBench():
    return bench.BenchConfig(protocols=["prts", "raised_cosine", "sinusoid"], axes=["pitch"],
                             amplitudes_pp_deg=[1.0, 16.0])


def test_the_bench_runs_on_dask_resumes_and_reads_as_one_table(tmp_path):
    """With the stand-in trial: every trial is a row (sway lists included) written with one
    schema (pyarrow.dataset reads the folder), a second run executes nothing, and every
    record carries the keys DESIGN §9 names, scored by the benchmark's indicators.
    """
    import pyarrow.dataset as ds

    config = _SmallBench()
    first = bench.RunBench(tmp_path, config, workers=2, predict=False, execute=ExecuteFakeTrial)
    assert (first["total"], first["done"], first["failed"]) == (18, 18, 0)
    again = bench.RunBench(tmp_path, config, workers=2, predict=False, execute=ExecuteFakeTrial)
    assert (again["skipped"], again["done"]) == (18, 0)
    table = ds.dataset(tmp_path / "runs").to_table()
    assert table.num_rows == 18
    assert str(table.schema.field("sway_true_deg").type.value_type) == "double"
    records = again["records"]
    assert len(records) == 18
    for r in records:
        for key in ("protocol", "axis", "amplitude_pp_deg", "controller", "baseline", "fell"):
            assert key in r
        if r["fell"]:
            assert r["configuration"] == "no_stabilizer" and r["amplitude_pp_deg"] == 16.0
            continue
        gain = GAIN[r["configuration"]]
        if r["protocol"] == "prts":
            # A bin averages harmonics whose delay phases differ by up to 3.6°: |mean| < 1 by
            # at most 1 − cos(1.8°) ≈ 5e-4.
            np.testing.assert_allclose(r["gain"], gain, rtol=1e-3)
            assert max(r["gain"]) <= gain * (1 + 1e-12)
            f = np.asarray(r["frequencies_hz"])
            # A pure delay of DELAY_SAMPLES: −360°·f·d/100 per bin, within the bin's spread.
            np.testing.assert_allclose(r["phase_deg"], -360 * f * DELAY_SAMPLES / 100, atol=1.0)
            assert r["predicted_gain"] is None  # predict=False
            np.testing.assert_allclose(r["plate"]["gain"], 1.0, atol=1e-9)
        elif r["protocol"] == "sinusoid":
            # The delayed response's window starts with DELAY + 4 samples of the pause.
            assert r["gain"] == pytest.approx(gain, rel=1e-4)
        else:
            assert r["overshoot_pct"] == pytest.approx(0.0, abs=1e-9)


def test_the_linearised_prediction_of_a_noiseless_linear_loop_is_what_the_scorer_measures():
    """PredictPrtsBins on a known discrete system (a first-order lag at the 100 Hz rate, the
    plate a pure follower) equals ScorePrts of that system's simulated PRTS response: the bins
    averaged with the stimulus's own power, as the scorer does.
    """
    from coman_drake.analysis.sway_response import PredictPrtsBins

    a, T = 0.95, 0.01
    model = {"A": np.array([[a]]), "B": np.array([[1 - a, 0.0, 0.0, 0.0],
                                                  [0.0, 0.0, 0.0, 0.0]])[:1],
             "C_sway": np.array([[np.degrees(1.0)], [0.0]]),
             "D_sway": np.zeros((2, 4)), "C_plate": np.zeros((2, 1)),
             "D_plate": np.array([[1.0, 0, 0, 0], [0, 0, 0, 0]]), "period_s": T,
             "eigenvalues": np.array([a]), "right": np.eye(1), "neutral": [],
             "neutral_projector": np.zeros((1, 1))}
    predicted = PredictPrtsBins(model, "roll")
    stimulus = comtest.PrtsStimulus(1.0)
    reference = np.concatenate([np.zeros(4), stimulus[:-4]])  # the plate 40 ms late
    x, sway = 0.0, []
    for u in reference:
        sway.append(x)  # y = C x at the tick, then x⁺ = a x + (1 − a) u
        x = a * x + (1 - a) * u
    score = comtest.ScorePrts(stimulus, np.array(sway))
    np.testing.assert_allclose(predicted["frf"], score.frf, rtol=1e-6)
    np.testing.assert_allclose(np.abs(predicted["plate_frf"]), 1.0)


def test_the_neutral_projector_exists_where_the_eigenvectors_are_not_a_basis():
    """A loop with a neutral mode (z = 1), a stable mode and a pure two-tick delay (a Jordan
    block at 0, so V is singular): the projector onto the neutral mode is idempotent, commutes
    with A, keeps the neutral eigenvector and removes the stable one.
    """
    from coman_drake.analysis.sway_response import _NeutralProjector

    A = np.array([[1.0, 0.0, 0.0, 0.0], [0.0, 0.5, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0],
                  [0.0, 0.0, 0.0, 0.0]])
    S = np.array([[1.0, 0.3, 0.1, 0.2], [0.0, 1.0, 0.4, 0.0], [0.2, 0.0, 1.0, 0.5],
                  [0.0, 0.1, 0.0, 1.0]])  # a change of coordinates mixes the modes
    A = S @ A @ np.linalg.inv(S)
    evals, V = np.linalg.eig(A)
    assert np.linalg.matrix_rank(V, tol=1e-8) < 4
    neutral = [int(np.argmin(np.abs(evals - 1.0)))]
    P = _NeutralProjector(A, evals, V, neutral)
    np.testing.assert_allclose(P @ P, P, atol=1e-10)
    np.testing.assert_allclose(P @ A, A @ P, atol=1e-10)
    np.testing.assert_allclose(P @ S[:, 0], S[:, 0], atol=1e-10)
    np.testing.assert_allclose(P @ S[:, 1], 0.0, atol=1e-10)


@pytest.mark.parametrize("protocol", ["raised_cosine", "sinusoid"])
def test_the_indicator_table_has_a_number_in_every_cell_of_a_scored_trial(protocol):
    """The table's columns are the indicators the scorer returns (none missing, none renamed)."""
    from coman_drake.plotting.comtest import IndicatorTable

    stimulus = bench.Stimulus(protocol, 4.0)
    record = {"protocol": protocol, "axis": "pitch", "configuration": "stabilised",
              "amplitude_pp_deg": 4.0, "scored": True,
              **bench.ScoreResponse(protocol, 4.0, 0.5 * stimulus)}
    row = IndicatorTable([record], protocol).strip().splitlines()[-1]
    cells = [c.strip() for c in row.strip("|").split("|")]
    assert "–" not in cells and "" not in cells


def test_cli_comtest_run_writes_the_records_figures_and_tables(tmp_path, monkeypatch, capsys):
    """``comtest run`` (its trials the stand-in's, no linearisation) writes comtest.json (a list
    of records), comtest_summary.json, the Bode figure per axis and the indicator tables.
    """
    import functools

    from coman_drake.cli import comtest as cli_comtest

    monkeypatch.setattr(cli_comtest, "RunBench", functools.partial(
        bench.RunBench, predict=False, execute=ExecuteFakeTrial))
    out = tmp_path / "bench"
    assert cli.main(["comtest", "run", "--out", str(out), "--axes", "pitch", "--amplitudes",
                     "1,16", "--workers", "1", "--quiet"]) == 0
    records = json.loads((out / "comtest.json").read_text())
    assert isinstance(records, list) and len(records) == 18
    assert (out / "comtest_bode_pitch.png").stat().st_size > 10_000
    assert "| pitch | stabilised | 1 |" in (out / "comtest.md").read_text()
    summary = json.loads((out / "comtest_summary.json").read_text())
    assert summary["total"] == 18 and "trials" in summary["wall_time_s"]
    assert "18 trials" in capsys.readouterr().out


def test_cli_comtest_score_scores_the_published_human_trial(tmp_path, capsys):
    """``comtest score`` on the published sample trial writes the FRF (lists of 11) and the
    published human-likeness score (4.49), and a Bode figure.
    """
    out = tmp_path / "score"
    assert cli.main(["comtest", "score", str(SAMPLE_TRIAL), "--protocol", "prts",
                     "--amplitude-pp-deg", "1", "--out", str(out)]) == 0
    record = json.loads((out / "comtest.json").read_text())
    for key in ("frequencies_hz", "frf_real", "frf_imag", "gain", "phase_deg", "coherence"):
        assert len(record[key]) == 11
    assert record["human_likeness"] == pytest.approx(4.4926, abs=1e-3)
    assert record["samples"] == 6370
    assert (out / "comtest.png").is_file()
    assert "human likeness 4.493" in capsys.readouterr().out


@pytest.mark.parametrize("rows, pattern", [
    (6000, r"6000 data rows, fewer than the 6193 required"),
    ("gap", r"gap"),
])
def test_cli_comtest_score_refuses_a_short_or_gapped_trial_in_one_line(tmp_path, capsys, rows,
                                                                       pattern):
    """A record shorter than the windows, or with a gap, fails with one line naming the file
    and the problem (exit code 2), and writes nothing.
    """
    lines = SAMPLE_TRIAL.read_text().splitlines()
    body = lines[1:6001] if rows == 6000 else lines[1:3000] + lines[3001:]
    trial = tmp_path / "trial.csv"
    trial.write_text("\n".join([lines[0]] + body) + "\n")
    assert cli.main(["comtest", "score", str(trial), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("coman-drake: error:") and "trial.csv" in err
    assert __import__("re").search(pattern, err), err
    assert len(err.strip().splitlines()) == 1 and not (tmp_path / "o").exists()


def test_cli_comtest_rejects_bad_lists_before_running(tmp_path, capsys):
    """A protocol, axis or amplitude outside what the bench knows is refused naming the
    option; --dry-run lists the trials and runs none.
    """
    assert cli.main(["comtest", "run", "--out", str(tmp_path), "--protocols", "prts,walk"]) == 2
    assert "--protocols 'prts,walk'" in capsys.readouterr().err
    assert cli.main(["comtest", "run", "--out", str(tmp_path), "--amplitudes", "1,40"]) == 2
    assert "--amplitudes '1,40'" in capsys.readouterr().err
    assert cli.main(["comtest", "run", "--out", str(tmp_path / "d"), "--dry-run",
                     "--protocols", "prts", "--axes", "roll"]) == 0
    out = capsys.readouterr().out
    assert "18 trials" in out and not (tmp_path / "d").exists()
