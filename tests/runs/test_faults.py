"""Sensor faults in the closed loop: every fault class in a short run ends cleanly, the
estimator holds through an F/T dropout with no NaN downstream, the torques stay finite and within
their limits, a seed reproduces a run exactly, and the fault suite's table.
"""

import dataclasses

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.primitives import LogVectorOutput

import coman_drake
from coman_drake.cli import main
from coman_drake.diagram import MakeStabilizationDiagram, SetInitialState
from coman_drake.robot.sensor_faults import SensorFault
from coman_drake.runs.experiments import RunExperiment
from coman_drake.runs.faults import FAULT_CLASSES, FaultTable, SuiteConfig, SuiteRuns
from coman_drake.runs.sweep import WriteRow

SHORT_S = 1.0
START_S = 0.4


def _exp4(duration_s=SHORT_S, faults=(), preset="ideal", seed=0):
    scenario = coman_drake.LoadExperiment("exp4")
    scenario.duration_s = duration_s
    scenario.sensing = dataclasses.replace(scenario.sensing, preset=preset, seed=seed,
                                           faults=list(faults))
    return scenario.validate()


@pytest.mark.parametrize("name", list(FAULT_CLASSES))
def test_each_fault_class_at_its_most_severe_ends_cleanly(name):
    """The most severe level of every class, injected at 0.4 s into a 1 s exp4: the run returns
    its metrics (no traceback), no command to the plant is non-finite, and the estimate and the
    admittance output stay finite.
    """
    unit, severities, make = FAULT_CLASSES[name]
    faults = make(severities[-1])
    for fault in faults:
        fault.start_s = START_S
    metrics, log = RunExperiment(_exp4(faults=faults))
    assert metrics["nonfinite_command_ticks"] == 0
    assert not metrics["diverged"], metrics["divergence_reason"]
    for key in ("terrain_inclination", "equilibrium", "com_position"):
        assert np.all(np.isfinite(log[key])), key


def _torques_under(faults, duration_s=SHORT_S):
    scenario = _exp4(duration_s, faults)
    logged = {}

    def hook(builder, parts):
        systems = parts.systems()
        for system, port in (("actuators", "joint_torque"), ("terrain_estimator",
                                                            "terrain_inclination"),
                             ("terrain_estimator", "foot_valid"), ("admittance", "com_position"),
                             ("com_ik", "joint_position_reference")):
            logged[port] = LogVectorOutput(systems[system].GetOutputPort(port), builder,
                                           scenario.control_period_s)

    diagram = MakeStabilizationDiagram(scenario, prebuild=hook)
    context = diagram.CreateDefaultContext()
    SetInitialState(diagram, context, scenario)
    simulator = Simulator(diagram, context)
    simulator.AdvanceTo(duration_s)
    limit = scenario.robot.actuators.torque_limit_Nm
    return {k: (v.FindLog(context).sample_times(), v.FindLog(context).data()) for k, v in
            logged.items()}, limit


def test_torques_stay_finite_and_limited_and_the_estimator_holds_through_dropouts():
    """F/T dropout on both feet, then IMU and encoder NaN bursts: every torque finite and within
    ±torque_limit_Nm; no NaN downstream of the sensors; while no F/T reading exists the
    estimator holds its raw estimate (no foot valid) and resumes after.
    """
    faults = [SensorFault(s, "dropout", [0.0], 0.3, 0.15) for s in ("ft_l", "ft_r")]
    faults += [SensorFault("imu_rpy", "dropout", [0.0], 0.6, 0.05),
               SensorFault("encoders", "dropout", [0.0], 0.75, 0.05)]
    logs, limit = _torques_under(faults)
    t, tau = logs["joint_torque"]
    assert np.all(np.isfinite(tau))
    assert np.max(np.abs(tau)) <= limit + 1e-9
    for key in ("terrain_inclination", "com_position", "joint_position_reference"):
        assert np.all(np.isfinite(logs[key][1])), key
    t_v, valid = logs["foot_valid"]
    during = (t_v > 0.302) & (t_v < 0.449)
    assert np.all(valid[:, during] == 0.0)  # neither foot trusted during the dropout
    after = (t_v > 0.45) & (t_v < 0.6)  # both trusted again once the readings are back
    assert np.any(np.all(valid[:, after] == 1.0, axis=0))


def test_a_seed_reproduces_a_realistic_run_exactly_and_another_seed_differs():
    """The same sensing seed gives the same run bit for bit; another seed another run."""
    runs = [RunExperiment(_exp4(0.3, preset="coman", seed=s))[1] for s in (3, 3, 4)]
    for key in ("imu_rpy", "terrain_inclination", "com_position", "true_com_W"):
        np.testing.assert_array_equal(runs[0][key], runs[1][key], err_msg=key)
    assert not np.array_equal(runs[0]["imu_rpy"], runs[2]["imu_rpy"])


def test_the_ideal_section_changes_nothing():
    """``sensing: {preset: ideal, seed: 9}`` builds no faults block and logs exactly the run of a
    scenario without the section.
    """
    plain = RunExperiment(_exp4(0.3))[1]
    section = RunExperiment(_exp4(0.3, preset="ideal", seed=9))[1]
    for key in plain:
        np.testing.assert_array_equal(plain[key], section[key], err_msg=key)


def test_suite_runs_are_valid_distinct_and_graded():
    """The fault suite's runs are distinct, with their baselines, faults at 6 s; unknown classes refused."""
    runs = SuiteRuns(SuiteConfig(experiments=["exp4", "exp5"]))
    ids = [r.run_id for r in runs]
    assert len(set(ids)) == len(ids)
    exp4 = [r for r in runs if r.values["experiment"] == "exp4"]
    assert {r.baseline for r in exp4} == {None, "no_contact_logic"}
    assert len(exp4) == 2 * sum(len(v[1]) for v in FAULT_CLASSES.values())
    walk = [r for r in runs if r.values["experiment"] == "exp5"]
    assert walk and all(r.baseline is None and r.scenario.walking.enabled for r in walk)
    for r in runs:
        assert all(f.start_s == 6.0 for f in r.scenario.sensing.faults)
    with pytest.raises(ValueError, match="unknown fault classes"):
        SuiteRuns(SuiteConfig(classes=["gremlins"]))
    with pytest.raises(ValueError, match="fault_start_s = 20.0"):
        SuiteRuns(SuiteConfig(experiments=["exp4"], fault_start_s=20.0))


def test_fault_table_gives_the_most_severe_level_survived(tmp_path):
    """Rows written as the suite writes them: the table's most severe level survived is the last
    survived in the class's order (for saturation a lower range is more severe).
    """
    def row(run_id, fault, severity, baseline, fell):
        return {"run_id": run_id, "experiment": "exp4", "fault": fault, "severity": severity,
                "severity_unit": FAULT_CLASSES[fault][0], "seed": 0, "baseline": baseline,
                "fell": fell, "diverged": False, "fall_reason": "x" if fell else "",
                "torso_tilt_max_deg": 40.0 if fell else 1.0, "estimate_error_max_deg": 0.5,
                "nonfinite_command_ticks": 0, "status": "ok", "error": None}
    rows = [row("a", "fz_saturation", 150, None, False), row("b", "fz_saturation", 60, None,
                                                              False),
            row("c", "fz_saturation", 20, None, True), row("d", "fz_saturation", 150,
                                                          "no_contact_logic", True),
            row("e", "ft_delay", 1, None, False), row("f", "ft_delay", 10, None, False)]
    for r in rows:
        WriteRow(tmp_path / "runs", r)
    table = FaultTable(tmp_path)
    got = {(e["fault"], e["configuration"]): e for e in table["largest_survived"]}
    assert got[("fz_saturation", "stabilised")]["largest_survived"] == 60
    assert got[("fz_saturation", "stabilised")]["all_survived"] is False
    assert got[("fz_saturation", "no_contact_logic")]["largest_survived"] is None
    assert got[("ft_delay", "stabilised")]["largest_survived"] == 10
    assert got[("ft_delay", "stabilised")]["all_survived"] is True
    assert [r["severity"] for r in table["rows"] if r["fault"] == "fz_saturation"
            and r["baseline"] is None] == [150, 60, 20]


def test_cli_faults_dry_run_lists_and_bad_start_is_refused(capsys, tmp_path):
    """`faults --dry-run` lists the runs; a fault start after the runs' end is refused."""
    assert main(["faults", "--out", str(tmp_path / "f"), "--experiments", "exp4", "--classes",
                 "imu_bias", "--dry-run"]) == 0
    out = capsys.readouterr().out
    assert "8 runs" in out and "imu_bias" in out
    assert main(["faults", "--out", str(tmp_path / "g"), "--experiments", "exp4",
                 "--fault-start", "99", "--dry-run"]) == 2
    assert "fault_start_s = 99.0" in capsys.readouterr().err


def test_cli_run_with_the_coman_preset(tmp_path, capsys):
    """`run --sensing coman --sensing-seed 2` runs with that preset and seed, recorded in scenario.yaml."""
    assert main(["run", "exp4", "--out", str(tmp_path / "r"), "--duration", "1.5",
                 "--no-baseline", "--sensing", "coman", "--sensing-seed", "2", "--quiet"]) == 0
    text = (tmp_path / "r" / "scenario.yaml").read_text()
    assert "preset: coman" in text and "seed: 2" in text


def test_walking_survives_imu_and_encoder_nan_bursts_without_diverging():
    """exp5 (walking, Σ_B from the estimate, the stance anchor): a NaN burst of the IMU and then
    of the encoders is held by every block; no state turns non-finite.
    """
    scenario = coman_drake.LoadExperiment("exp5")
    scenario.duration_s = 3.0
    scenario.sensing.faults = [SensorFault("imu_rpy", "dropout", [0.0], 2.0, 0.02),
                               SensorFault("encoders", "dropout", [0.0], 2.5, 0.02)]
    metrics, log = RunExperiment(scenario.validate())
    assert not metrics["diverged"], metrics["divergence_reason"]
    assert metrics["nonfinite_command_ticks"] == 0
    assert np.all(np.isfinite(log["com_position"]))


def test_cli_faults_runs_a_small_suite_and_writes_its_table_and_figure(tmp_path, capsys):
    """`coman-drake faults` end to end on one worker: three 1.2 s exp4 runs (F_z spikes from
    0.5 s), the table (every level survived) and the figure.
    """
    out = tmp_path / "suite"
    assert main(["faults", "--out", str(out), "--experiments", "exp4", "--classes",
                 "fz_spike_up", "--duration", "1.2", "--fault-start", "0.5", "--no-baseline",
                 "--workers", "1", "--quiet"]) == 0
    assert "3 runs" in capsys.readouterr().out
    table = FaultTable(out)
    assert [r["severity"] for r in table["rows"]] == [250, 500, 1000]
    assert all(r["status"] == "ok" and r["nonfinite_command_ticks"] == 0 for r in table["rows"])
    (entry,) = table["largest_survived"]
    assert entry["largest_survived"] == 1000 and entry["all_survived"]
    assert (out / "faults.md").read_text().count("fz_spike_up") == 4  # summary + 3 rows
    assert (out / "faults.png").stat().st_size > 10_000


def test_the_compensated_imu_latency_keeps_exp4_as_with_an_on_time_imu():
    """exp4 for 3 s with the IMU (attitude and rate) 3 ticks late: compensated by leg odometry
    (``controller.imu_latency_compensation.ticks: 3``) the torso stays within 0.1° of the on-time run's
    tilt; uncompensated it rocks several times as far (the README's mechanism: the late attitude
    turns the kinematic COM and eq. 5 feeds it into the leg modes).
    """
    late = [SensorFault("imu_rpy", "delay", [3]), SensorFault("imu_rate", "delay", [3])]
    tilt = {}
    for name, faults, ticks in (("on_time", [SensorFault("imu_rpy", "bias", [0.0])], 0),
                                ("late", late, 0), ("compensated", late, 3)):
        scenario = _exp4(3.0, faults)
        assert "imu_latency_compensation" in scenario.controller.ActiveExtensions()
        scenario.controller.imu_latency_compensation.ticks = ticks
        metrics, _ = RunExperiment(scenario)
        assert not metrics["fell"] and metrics["nonfinite_command_ticks"] == 0, name
        tilt[name] = metrics["torso_tilt_max_deg"]
    assert abs(tilt["compensated"] - tilt["on_time"]) < 0.1, tilt
    assert tilt["late"] > 2.0 * tilt["on_time"], tilt


def test_exp2_settles_with_the_robots_sensing_and_the_default_rate_filter():
    """Exp. II with the ``coman`` preset (seed 1, not the seed the filter was chosen on), 2 s
    after the release: with the default (both of eq. 5's rates through 2 Hz) the COP settles
    within 1 s (measured 0.63 s); with the former default (q̇ through 5 Hz, q̇0 unfiltered) the
    quantised encoders keep it vibrating outside the settle band (README, "Realistic sensing").
    """
    settled = {}
    for name, rate_hz, filter_q0 in (("default", None, None), ("former", 5.0, False)):
        scenario = coman_drake.LoadExperiment("exp2")
        scenario.duration_s = scenario.analysis.event_time_s + 2.0
        scenario.sensing = dataclasses.replace(scenario.sensing, preset="coman", seed=1)
        if rate_hz is not None:
            scenario.controller.admittance.rate_filter_hz = rate_hz
            scenario.controller.admittance.filter_equilibrium_rate = filter_q0
        metrics, _ = RunExperiment(scenario.validate())
        assert not metrics["fell"] and not metrics["diverged"], name
        settled[name] = metrics["settle_time_s"] if metrics["settled"] else None
    assert settled["default"] is not None and settled["default"] < 1.0, settled
    assert settled["former"] is None or settled["former"] > 1.5, settled
