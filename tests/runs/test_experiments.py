"""The paper's Experiments I-IV on the closed loop, shortened where the acceptance allows."""

import json
import sys
from pathlib import Path

import numpy as np
import pytest

import coman_drake
from coman_drake.runs.experiments import (
    EXPERIMENTS,
    ApplyBaseline,
    LoadExperiment,
    PaperOnly,
    RunExperiment,
)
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


def test_exp1_estimate_holds_while_the_raw_foot_inclination_errs(exp1):
    """Exp. I, the paper's in-run comparison (§3.1, Figs. 8-9): in the stabilised run, while the
    feet tilt > 5° about their edges, the estimate α̂ errs < 1° from the true (flat) plate and
    the raw foot inclination α_f — what the estimate would be without eq. (18) — errs > 5°.
    """
    (m, log), _ = exp1
    assert not m["fell"] and not m["diverged"]
    assert m["foot_tilt_max_deg"] > 5.0
    tilted = np.degrees(log["true_foot_tilt"].max(axis=1)) > 5.0
    assert tilted.sum() * 0.005 > 0.3  # the feet stay tilted for a while, not a glitch
    assert m["estimate_error_max_deg"] < 1.0
    assert m["foot_inclination_error_max_deg"] > 5.0
    # α_f itself is the feet's tilt: its error tracks the true foot tilt (within 1°).
    assert m["foot_inclination_error_max_deg"] == pytest.approx(m["foot_tilt_max_deg"], abs=1.0)
    # Both the sagittal and the lateral push cause under-actuation (> 5°).
    t = log["t"]
    for phase in ((t > 1.0) & (t < 6.5), (t > 6.5) & (t < 12.0)):
        assert np.degrees(log["true_foot_tilt"][phase].max()) > 5.0


def test_exp1_naive_estimator_follows_the_feet_and_falls(exp1):
    """Exp. I, second comparison (closed loop with α_t = α_f): the estimate follows the tilting
    feet (> 3° error), the equilibrium steered by it tilts them further (Fig. 5a) and the robot
    falls by torso tilt during the first (sagittal) push, its feet tilted far beyond the
    stabilised run's.
    """
    (m, _), (mb, log) = exp1
    assert mb["estimate_error_max_deg"] > 3.0
    assert mb["fell"] and mb["fall_reason"].startswith("torso tilt")
    assert mb["fall_event"] == "pushes[0] onset" and 0.0 < mb["fall_time_after_event_s"] < 4.0
    assert mb["foot_tilt_max_deg"] > 2.0 * m["foot_tilt_max_deg"]
    # Just before the fall the estimate has followed α_f (within 1/3 of the feet's tilt).
    late = log["t"] > mb["fall_time_s"] - 0.1
    est = np.degrees(np.abs(log["terrain_inclination"][late, 1])).max()
    foot = np.degrees(np.abs(log["foot_inclination_l"][late, 1])).max()
    assert foot > 10.0 and est > foot / 3.0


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
    """Exp. III: with the contact logic the robot survives the impact, the estimate held near 0
    while the feet rotate about their heels; without it the estimate follows the heels' tilt
    and the robot falls backwards by torso tilt, after standing on its heels (measured 1.07 s
    after ``event_time_s``; the paper's robot fell ~0.9 s after the impact).
    """
    sc = LoadExperiment("exp3")
    sc.duration_s = 3.0
    m, log = RunExperiment(sc)
    mb, log_b = RunExperiment(ApplyBaseline(sc, "no_contact_logic"))
    assert not m["fell"] and not m["diverged"]
    assert m["foot_tilt_max_deg"] > 3.0  # the impact does cause under-actuation
    assert np.degrees(np.abs(log["terrain_inclination"][:, 1]).max()) < 0.5
    assert mb["fell"] and mb["fall_reason"].startswith("torso tilt")
    assert mb["fall_event"] == "analysis.event_time_s"
    assert 0.0 < mb["fall_time_after_event_s"] < 2.0
    assert np.degrees(np.abs(log_b["terrain_inclination"][:, 1]).max()) > 3.0
    # Backwards: the waist pitched back (the COM behind the ankles, x < 0) when it fell.
    assert log_b["true_com_W"][-1, 0] < -0.01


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
    """Exp. IV: the torso stays within 2° of upright (the acceptance: the paper's "within about
    2°", Fig. 14).
    """
    (m, _), _ = exp4
    assert m["torso_tilt_max_deg"] < 2.0


def test_exp4_without_adaptation_torso_follows_platform(exp4):
    """Exp. IV without adaptation: the torso follows the platform (> 5°) and the support margin
    is smaller than with adaptation.
    """
    (m, _), (mb, _) = exp4
    assert mb["torso_tilt_max_deg"] > 5.0
    # Over the samples with a support polygon the margin is smaller; when it falls, the last
    # samples have none at all (a foot lifted, the other on an edge): counted, not dropped.
    assert mb["support_margin_min_with_support_m"] < m["support_margin_min_m"]
    assert mb["support_margin_min_m"] is None or not mb["fell"]
    assert (mb["no_support_s"] > 0.0) == (mb["support_margin_min_m"] is None)


def _refuse(name):
    raise ValueError(f"non-strict JSON constant {name}")


def test_cli_run_writes_outputs(tmp_path):
    """`coman-drake run exp2 --duration 3.5 --meshcat` (the shortest run the release at 2.5 s
    allows) writes strict-JSON metrics, logs, scenario, figure and a self-contained replay.
    """
    from coman_drake import cli
    assert cli.main(["run", "exp2", "--duration", "3.5", "--out", str(tmp_path), "--quiet",
                     "--meshcat"]) == 0
    m = json.loads((tmp_path / "metrics.json").read_text(), parse_constant=_refuse)
    for key in ("fell", "duration_s", "realtime_factor", "torso_tilt_max_deg",
                "com_outside_support_s", "settle_time_s", "estimate_error_rms_deg",
                "estimate_error_max_deg", "foot_tilt_max_deg", "support_margin_min_m",
                "cop_range_m", "baseline"):
        assert key in m
    assert m["baseline"]["name"] == "exp2-no-stabilizer"
    assert m["settle_window_s"] == pytest.approx(0.0, abs=0.01)  # 3.5 − 1 − 2.5
    assert m["settled"] is False and m["settle_time_s"] is None and m["settle_note"]
    for name in ("log.npz", "log_baseline.npz", "scenario.yaml", "exp2.png", "replay.html"):
        assert (tmp_path / name).stat().st_size > 1000


#: Shortest durations that keep each shipped experiment valid (its event ≥ 1 s before the end);
#: pushes starting later are dropped.
_SHORT_S = {"exp1": 2.0, "exp2": 3.5, "exp3": 1.5, "exp4": 1.0, "exp5": 1.0,
            "exp5-sagittal": 1.0, "exp5-lateral": 1.0}


@pytest.mark.parametrize("name", sorted(EXPERIMENTS))
def test_every_experiments_metrics_are_strict_json(name):
    """Every shipped experiment and its baseline (shortened) give metrics a strict JSON parser
    reads: no NaN or Infinity anywhere, and the outcome keys present.
    """
    sc = LoadExperiment(name)
    sc.duration_s = _SHORT_S[name]
    sc.pushes = [p for p in sc.pushes if p.start_s < sc.duration_s]
    for scenario in (sc, ApplyBaseline(sc, EXPERIMENTS[name][1])):
        m, _ = RunExperiment(scenario)
        text = json.dumps(m, allow_nan=False)
        back = json.loads(text, parse_constant=_refuse)
        for key in ("fell", "diverged", "no_support_s", "nonfinite_command_ticks",
                    "ik_held_ticks", "foot_inclination_error_max_deg"):
            assert key in back, key
        assert back["nonfinite_command_ticks"] == 0 and not back["diverged"]


#: The package's extensions folder, and its registry (names → extensions, the presets), which
#: every run consults to learn which extensions are on — none, under --paper-only.
_EXTENSIONS_DIR = Path(coman_drake.__file__).resolve().parent / "extensions"
_REGISTRY = _EXTENSIONS_DIR / "__init__.py"


def _FunctionsRun(scenario):
    """(file, function name) of every Python function called while RunExperiment(scenario)
    builds and simulates the closed loop (``sys.setprofile``: every call, from Python or from
    Drake's C++).
    """
    called = set()

    def profile(frame, event, arg):
        if event == "call":
            called.add((frame.f_code.co_filename, frame.f_code.co_name))

    sys.setprofile(profile)
    try:
        metrics, _ = RunExperiment(scenario)
    finally:
        sys.setprofile(None)
    assert not metrics["fell"] and not metrics["diverged"]
    return {(Path(f).resolve(), name) for f, name in called if not f.startswith("<")}


def _ExtensionFunctions(called):
    """The functions of ``called`` that lie under coman_drake/extensions/, the registry apart."""
    return {(f.relative_to(_EXTENSIONS_DIR).as_posix(), name) for f, name in called
            if f.is_relative_to(_EXTENSIONS_DIR) and f != _REGISTRY}


def test_no_extension_code_runs_under_paper_only():
    """A 0.2 s closed loop of exp4 with the paper's controller alone calls no function of any
    extension module (only the registry, to find the list empty); the same run with the shipped
    preset does call into them (the check can fail).
    """
    paper = PaperOnly(LoadExperiment("exp4"))
    paper.duration_s = 0.2
    called = _FunctionsRun(paper)
    assert _ExtensionFunctions(called) == set()
    assert {name for f, name in called if f == _REGISTRY} <= {"ExpandExtensions", "<genexpr>",
                                                              "<listcomp>"}
    # The control: the shipped preset runs the sag and IMU latency compensations' code.
    shipped = LoadExperiment("exp4")
    shipped.duration_s = 0.2
    assert shipped.controller.ActiveExtensions() == ("imu_latency_compensation", "sag_compensation")
    # PaperOnly keeps the paper's own parameters (and the choices the paper leaves).
    assert paper.controller.kind == "paper" and paper.controller.extensions == []
    assert paper.controller.admittance == shipped.controller.admittance
    assert paper.controller.terrain == shipped.controller.terrain
    ran = _ExtensionFunctions(_FunctionsRun(shipped))
    assert {f for f, _ in ran} >= {"sag_compensation.py", "imu_latency.py"}
    assert ("sag_compensation.py", "_Calc") in ran  # the offset, evaluated tick by tick
