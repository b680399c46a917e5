"""The paper's Experiments I-IV on the closed loop, shortened where the acceptance allows."""

import json

import numpy as np
import pytest

from coman_drake.runs.experiments import ApplyBaseline, LoadExperiment, RunExperiment
from coman_drake.scenario import ScenarioError


def test_unknown_experiment_and_baseline():
    """Unknown experiment names and baseline flags are refused with the accepted values."""
    with pytest.raises(ScenarioError, match="exp4"):
        LoadExperiment("exp9")
    with pytest.raises(ValueError, match="no_stabilizer"):
        ApplyBaseline(LoadExperiment("exp2"), "no_brakes")


def test_baselines_switch_the_right_flag():
    """Each baseline flag switches exactly the paper's baseline on."""
    sc = LoadExperiment("exp4")
    assert ApplyBaseline(sc, "no_stabilizer").controller.admittance.enabled is False
    assert ApplyBaseline(sc, "no_contact_logic").controller.terrain.use_contact_logic is False
    assert ApplyBaseline(sc, "no_adaptation").controller.terrain.adapt_equilibrium is False
    assert sc.controller.admittance.enabled and sc.controller.terrain.use_contact_logic


@pytest.fixture(scope="module")
def exp1():
    """Experiment I with the contact logic and with the naive estimator (full 16 s)."""
    sc = LoadExperiment("exp1")
    return RunExperiment(sc), RunExperiment(ApplyBaseline(sc, "no_contact_logic"))


def test_exp1_estimate_holds_while_feet_tilt(exp1):
    """Exp. I: with the contact logic the estimate errs < 1° while the feet tilt > 5°."""
    (m, log), _ = exp1
    assert not m["fell"]
    assert m["foot_tilt_max_deg"] > 5.0
    tilted = np.degrees(log["true_foot_tilt"].max(axis=1)) > 5.0
    assert tilted.sum() * 0.005 > 0.3  # the feet stay tilted for a while, not a glitch
    assert m["estimate_error_max_deg"] < 1.0
    # Both the sagittal and the lateral push cause under-actuation (> 5°).
    t = log["t"]
    for phase in ((t > 1.0) & (t < 6.5), (t > 6.5) & (t < 12.0)):
        assert np.degrees(log["true_foot_tilt"][phase].max()) > 5.0


def test_exp1_naive_estimator_errs(exp1):
    """Exp. I: the naive estimator (α_t = α_f) errs by more than 3° in the same experiment."""
    _, (m, _) = exp1
    assert m["estimate_error_max_deg"] > 3.0


@pytest.fixture(scope="module")
def exp2():
    """Experiment II with and without stabilisation (full 8 s)."""
    sc = LoadExperiment("exp2")
    return RunExperiment(sc), RunExperiment(ApplyBaseline(sc, "no_stabilizer"))


def test_exp2_settles_fast_with_stabilizer(exp2):
    """Exp. II: with stabilisation the COP settles in under 1 s after the release."""
    (m, _), _ = exp2
    assert not m["fell"]
    assert m["settled"] and m["settle_time_s"] < 1.0


def test_exp2_rocks_longer_without(exp2):
    """Exp. II: without stabilisation the COP takes over 3 s (or does not settle); no fall."""
    _, (m, _) = exp2
    assert not m["fell"]
    assert (not m["settled"] and m["settle_window_s"] > 3.0) or m["settle_time_s"] > 3.0


def test_exp3_logic_prevents_the_fall():
    """Exp. III: with the contact logic the robot survives the impact; without it the robot
    falls or tilts clearly further.
    """
    sc = LoadExperiment("exp3")
    sc.duration_s = 3.0
    m, log = RunExperiment(sc)
    mb, _ = RunExperiment(ApplyBaseline(sc, "no_contact_logic"))
    assert not m["fell"]
    assert m["foot_tilt_max_deg"] > 3.0  # the impact does cause under-actuation
    assert mb["fell"] or mb["foot_tilt_max_deg"] > 2 * m["foot_tilt_max_deg"]


@pytest.fixture(scope="module")
def exp4():
    """Experiment IV shortened to 12 s (both axes reach their amplitudes), and its baseline."""
    sc = LoadExperiment("exp4")
    sc.duration_s = 12.0
    return RunExperiment(sc), RunExperiment(ApplyBaseline(sc, "no_adaptation"))


def test_exp4_balances_on_the_changing_slope(exp4):
    """Exp. IV: no fall, COM inside the support polygon throughout, estimate RMS error < 1°."""
    (m, _), _ = exp4
    assert not m["fell"]
    assert m["platform_amplitude_deg"][0] == pytest.approx(5.0, abs=0.1)
    assert m["platform_amplitude_deg"][1] == pytest.approx(8.0, abs=0.1)
    assert m["com_outside_support_s"] == 0.0 and m["support_margin_min_m"] > 0.0
    assert m["estimate_error_rms_deg"] < 1.0


def test_exp4_torso_stays_near_upright(exp4):
    """Exp. IV: the torso stays within 2.5° of upright (the paper: within about 2°)."""
    (m, _), _ = exp4
    assert m["torso_tilt_max_deg"] < 2.5


def test_exp4_without_adaptation_torso_follows_platform(exp4):
    """Exp. IV without adaptation: the torso follows the platform (> 5°) and the support margin
    is smaller than with adaptation.
    """
    (m, _), (mb, _) = exp4
    assert mb["torso_tilt_max_deg"] > 5.0
    assert mb["support_margin_min_m"] < m["support_margin_min_m"]


def test_cli_run_writes_outputs(tmp_path):
    """`coman-drake run exp2 --duration 1 --meshcat` writes metrics, logs, scenario, figure and
    a self-contained replay.
    """
    from coman_drake import cli
    assert cli.main(["run", "exp2", "--duration", "1.0", "--out", str(tmp_path), "--quiet",
                     "--meshcat"]) == 0
    m = json.loads((tmp_path / "metrics.json").read_text())
    for key in ("fell", "duration_s", "realtime_factor", "torso_tilt_max_deg",
                "com_outside_support_s", "settle_time_s", "estimate_error_rms_deg",
                "estimate_error_max_deg", "foot_tilt_max_deg", "support_margin_min_m",
                "cop_range_m", "baseline"):
        assert key in m
    assert m["baseline"]["name"] == "exp2-no-stabilizer"
    for name in ("log.npz", "log_baseline.npz", "scenario.yaml", "exp2.png", "replay.html"):
        assert (tmp_path / name).stat().st_size > 1000
