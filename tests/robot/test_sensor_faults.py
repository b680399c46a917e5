"""Tests of realistic sensing (robot/sensor_faults.py): each imperfection and fault kind
against its definition on a scripted raw signal, validation naming the field, the presets, and the
sensors deriving the controller's inputs from the corrupted raw vector.
"""

import math

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import BasicVector, DiagramBuilder, LeafSystem
from pydrake.systems.primitives import ConstantVectorSource, LogVectorOutput

import coman_drake
from coman_drake.diagram import MakeComanOnPlatform, SetInitialState
from coman_drake.robot.sensor_faults import (
    COMAN_SENSING,
    PRESETS,
    RAW_SIZE,
    RAW_SLICES,
    SensingParams,
    SensorFault,
    SensorFaults,
)
from coman_drake.robot.sensors import SENSOR_OUTPUTS, TRUTH_OUTPUTS
from coman_drake.scenario import LoadScenario, ScenarioError

PERIOD_S = 0.001


class _Ramp(LeafSystem):
    """raw_truth(t) = offset + t·ones (each entry distinct through ``offset``)."""

    def __init__(self, offset):
        LeafSystem.__init__(self)
        self._offset = np.asarray(offset, dtype=float)
        self.DeclareVectorOutputPort("y", RAW_SIZE, self._calc)

    def _calc(self, context, output: BasicVector):
        output.SetFromVector(self._offset + context.get_time())


def _run(faults, duration_s=0.02, noise=None, offset=None):
    """Simulates SensorFaults on the ramp; returns (t, truth, measured) sampled every tick (the
    values the controller reads at each tick, before that tick's updates).
    """
    builder = DiagramBuilder()
    offset = np.arange(RAW_SIZE, dtype=float) if offset is None else offset
    ramp = builder.AddSystem(_Ramp(offset))
    block = builder.AddSystem(SensorFaults(faults, PERIOD_S))
    source = builder.AddSystem(ConstantVectorSource(
        np.zeros(2 * RAW_SIZE) if noise is None else np.asarray(noise, dtype=float)))
    builder.Connect(ramp.get_output_port(), block.GetInputPort("raw_truth"))
    builder.Connect(source.get_output_port(), block.GetInputPort("unit_noise"))
    truth_log = LogVectorOutput(ramp.get_output_port(), builder, PERIOD_S)
    log = LogVectorOutput(block.GetOutputPort("raw_measured"), builder, PERIOD_S)
    diagram = builder.Build()
    simulator = Simulator(diagram)
    simulator.Initialize()
    simulator.AdvanceTo(duration_s)
    context = simulator.get_context()
    truth = truth_log.FindLog(context).data().T
    return log.FindLog(context).sample_times(), truth, log.FindLog(context).data().T


def test_no_fault_passes_the_truth_exactly():
    """With no fault the measured raw vector is the truth, bit for bit."""
    t, truth, measured = _run([])
    np.testing.assert_array_equal(measured, truth)


def test_bias_noise_and_spike_add_in_their_windows():
    """Y = truth + bias + σ·n + spike: each only where it acts (per axis values)."""
    noise = np.zeros(2 * RAW_SIZE)
    noise[RAW_SLICES["ft_l"]] = [1.0, -2.0, 0.5, 0.0, 0.0, 3.0]
    faults = [SensorFault("imu_rpy", "bias", [0.02, -0.01, 0.0], 0.0, 0.0),
              SensorFault("ft_l", "noise", [0.1], 0.005, 0.0),
              SensorFault("ft_r", "spike", [0, 0, 500, 0, 0, 0], 0.010, 0.002)]
    t, truth, y = _run(faults, noise=noise)
    d = y - truth
    np.testing.assert_allclose(d[:, RAW_SLICES["imu_rpy"]], np.tile([0.02, -0.01, 0.0],
                                                                    (len(t), 1)), atol=1e-12)
    expected_ft = np.where((t >= 0.005)[:, None], 0.1 * np.array([1.0, -2.0, 0.5, 0, 0, 3.0]),
                           0.0)
    np.testing.assert_allclose(d[:, RAW_SLICES["ft_l"]], expected_ft, atol=1e-12)
    spiking = (t >= 0.010 - 1e-12) & (t < 0.012 - 1e-12)
    assert spiking.sum() == 2  # 2 ms at 1 kHz: two ticks
    np.testing.assert_allclose(d[:, RAW_SLICES["ft_r"]][:, 2], np.where(spiking, 500.0, 0.0),
                               atol=1e-9)
    others = np.ones(RAW_SIZE, bool)
    for name in ("imu_rpy", "ft_l", "ft_r"):
        others[RAW_SLICES[name]] = False
    assert np.all(d[:, others] == 0.0)


def test_saturation_clips_only_the_given_axes_and_quantization_rounds():
    """Saturation clips only the axes given a limit; quantization rounds to its step."""
    offset = np.zeros(RAW_SIZE)
    offset[RAW_SLICES["ft_l"]] = [10.0, -10.0, 300.0, 1.0, -1.0, 0.0]
    offset[RAW_SLICES["encoders"]] = 0.00123
    step = 2 * math.pi / 4096
    faults = [SensorFault("ft_l", "saturation", [0, 5.0, 250.0, 0, 0, 0], 0.0, 0.0),
              SensorFault("encoders", "quantization", [step] * 12 + [0.0] * 12, 0.0, 0.0)]
    t, truth, y = _run(faults, duration_s=0.003, offset=offset)
    ft = y[:, RAW_SLICES["ft_l"]]
    np.testing.assert_allclose(ft[:, 0], truth[:, RAW_SLICES["ft_l"]][:, 0])  # axis given 0
    assert np.all(ft[:, 1] == -5.0) and np.all(ft[:, 2] == 250.0)
    enc = y[:, RAW_SLICES["encoders"]]
    np.testing.assert_allclose(enc[:, :12], step * np.round(truth[:, RAW_SLICES["encoders"]][
        :, :12] / step), atol=1e-15)
    assert np.all(np.abs(np.round(enc[:, :12] / step) - enc[:, :12] / step) < 1e-9)
    np.testing.assert_array_equal(enc[:, 12:], truth[:, RAW_SLICES["encoders"]][:, 12:])


@pytest.mark.parametrize("ticks", [1, 3])
def test_delay_is_exactly_the_given_ticks(ticks):
    """A delay of n ticks gives the truth of n ticks ago on that channel only."""
    t, truth, y = _run([SensorFault("ft_l", "delay", [ticks], 0.0, 0.0)])
    s = RAW_SLICES["ft_l"]
    # After the line has filled: the reading at tick i is the truth of tick i − ticks.
    np.testing.assert_allclose(y[ticks:, s], truth[:-ticks, s], atol=1e-12)
    # Before: the initial measurement (the line starts full of it).
    np.testing.assert_allclose(y[:ticks, s], np.tile(truth[0, s], (ticks, 1)), atol=1e-12)
    other = RAW_SLICES["ft_r"]
    np.testing.assert_array_equal(y[:, other], truth[:, other])


def test_dropout_is_nan_and_stuck_holds_the_last_reading():
    """A dropout is NaN within its window; a stuck channel holds the reading before it."""
    faults = [SensorFault("ft_l", "dropout", [0.0], 0.005, 0.003),
              SensorFault("imu_rpy", "stuck", [0.0], 0.005, 0.004)]
    t, truth, y = _run(faults)
    window = (t >= 0.005 - 1e-12) & (t < 0.008 - 1e-12)
    assert window.sum() == 3
    assert np.all(np.isnan(y[window][:, RAW_SLICES["ft_l"]]))
    assert np.all(np.isfinite(y[~window][:, RAW_SLICES["ft_l"]]))
    stuck = (t >= 0.005 - 1e-12) & (t < 0.009 - 1e-12)
    s = RAW_SLICES["imu_rpy"]
    first = np.argmax(stuck)
    np.testing.assert_array_equal(y[stuck][:, s], np.tile(y[first - 1, s], (stuck.sum(), 1)))
    np.testing.assert_array_equal(y[~stuck][:, s], truth[~stuck][:, s])


def test_drift_is_a_random_walk_of_sigma_root_t_per_tick():
    """A drift grows by σ·√T per tick for a unit noise sample: a random walk."""
    noise = np.zeros(2 * RAW_SIZE)
    noise[RAW_SIZE + RAW_SLICES["imu_rpy"].start] = 1.0  # the drift stream of roll
    t, truth, y = _run([SensorFault("imu_rpy", "drift", [0.01], 0.0, 0.0)], noise=noise)
    d = (y - truth)[:, 0]
    # A constant unit sample each tick: the drift grows by σ·√T per tick.
    np.testing.assert_allclose(np.diff(d), 0.01 * math.sqrt(PERIOD_S), rtol=1e-9)


@pytest.mark.parametrize("fault, pattern", [
    (SensorFault("gps", "noise", [1.0]), r"channel = 'gps'.*accepted values"),
    (SensorFault("ft_l", "jitter", [1.0]), r"kind = 'jitter'.*accepted values"),
    (SensorFault("ft_l", "noise", [1.0, 2.0]), r"value = \[1.0, 2.0\].*need 1 or 6"),
    (SensorFault("ft_l", "noise", [-1.0]), r"value = -1.0.*accepted range"),
    (SensorFault("ft_l", "delay", [2.5]), r"value = \[2.5\]: a delay is a whole number"),
    (SensorFault("ft_l", "delay", [500]), r"value = 500.*accepted range"),
    (SensorFault("ft_l", "saturation", [-5.0]), r"value = -5.0.*accepted range"),
    (SensorFault("ft_l", "bias", [1.0], start_s=-1.0), r"start_s = -1.0.*accepted range"),
])
def test_bad_faults_are_refused_naming_the_field(fault, pattern):
    """A fault with a bad channel, kind, value or window is refused, naming its field."""
    with pytest.raises(ValueError, match=r"sensing\.faults\[0\]\." + pattern):
        SensingParams(faults=[fault]).validate()


def test_bad_preset_seed_or_total_delay_are_refused():
    """An unknown preset, a negative seed, and delays on one channel adding up past the line's
    length are refused, naming the field and the range.
    """
    with pytest.raises(ValueError, match=r"sensing\.preset = 'perfect'.*accepted values"):
        SensingParams(preset="perfect").validate()
    with pytest.raises(ValueError, match=r"sensing\.seed = -1"):
        SensingParams(seed=-1).validate()
    with pytest.raises(ValueError, match=r"channel 'imu_rpy' add up to 103 ticks: accepted "
                                         r"range \[0, 100\]"):
        SensingParams(preset="coman", faults=[SensorFault("imu_rpy", "delay", [100])]).validate()


def test_overlapping_delays_add_up():
    """Two delays acting on one channel delay it by their sum while both act, each alone
    outside the other's window.
    """
    faults = [SensorFault("ft_l", "delay", [2], 0.0, 0.0),
              SensorFault("ft_l", "delay", [3], 0.010, 0.005)]
    t, truth, y = _run(faults, duration_s=0.03)
    s = RAW_SLICES["ft_l"]
    for i in range(8, len(t)):
        both = 0.010 - 1e-12 <= t[i] < 0.015 - 1e-12
        np.testing.assert_allclose(y[i, s], truth[i - (5 if both else 2), s], atol=1e-12)


def test_preset_latency_and_delay_faults_add_up_in_a_running_scenario():
    """``sensing: {preset: coman}`` plus delay faults on the IMU and both F/T channels runs, and
    each channel is delayed by the preset's latency plus the fault's: the block the diagram
    builds applies 3 + 5 ticks to imu_rpy and 1 + 2 ticks to ft_l and ft_r.
    """
    scenario = LoadScenario("""
duration_s: 0.3
sensing:
  preset: coman
  faults:
  - {channel: imu_rpy, kind: delay, value: 5}
  - {channel: ft_l, kind: delay, value: 2}
  - {channel: ft_r, kind: delay, value: 2}
""")
    metrics, log = coman_drake.RunExperiment(scenario)
    assert not metrics["fell"] and not metrics["diverged"]
    diagram = MakeComanOnPlatform(scenario)
    block = diagram.GetSubsystemByName("sensor_faults")
    effective = {}
    for f in block.faults():
        if f.kind == "delay":
            effective[f.channel] = effective.get(f.channel, 0) + int(f.value[0])
    assert effective["imu_rpy"] == COMAN_SENSING["imu_delay_ticks"] + 5 == 8
    assert effective["ft_l"] == effective["ft_r"] == COMAN_SENSING["ft_delay_ticks"] + 2 == 3
    # The block delays by that sum: a ramp through it comes out 8 and 3 ticks late.
    noise_free = [f for f in block.faults() if f.kind == "delay"]
    t, truth, y = _run(noise_free, duration_s=0.03)
    for channel, ticks in (("imu_rpy", 8), ("ft_l", 3), ("ft_r", 3)):
        s = RAW_SLICES[channel]
        np.testing.assert_allclose(y[ticks:, s], truth[:-ticks, s], atol=1e-12)


def test_the_documented_yaml_form_loads_with_scalar_and_vector_values():
    """The documented YAML form of faults loads, a scalar value standing for every axis."""
    scenario = LoadScenario("""
sensing:
  preset: coman
  seed: 7
  faults:
  - {channel: ft_l, kind: dropout, start_s: 5.0, duration_s: 0.1}
  - {channel: ft_r, kind: spike, value: [0, 0, 500, 0, 0, 0], start_s: 8.0, duration_s: 0.002}
  - {channel: imu_rate, kind: bias, value: [0.02, -0.01, 0.0], start_s: 0.0, duration_s: 0.0}
  - {channel: ft_l, kind: saturation, value: 3, start_s: 0.0, duration_s: 0.0}
""")
    faults = scenario.sensing.faults
    assert scenario.sensing.preset == "coman" and scenario.sensing.seed == 7
    assert [f.kind for f in faults] == ["dropout", "spike", "bias", "saturation"]
    assert list(faults[1].value) == [0, 0, 500, 0, 0, 0]
    assert list(faults[3].value) == [3.0]
    np.testing.assert_array_equal(faults[3].axis_values(), np.full(6, 3.0))


def test_fault_starting_after_the_run_is_refused():
    """A fault starting after the run ends is refused, naming its start_s."""
    with pytest.raises(ScenarioError, match=r"sensing\.faults\[0\]\.start_s = 12.0"):
        LoadScenario("duration_s: 10.0\nsensing:\n  faults:\n"
                     "  - {channel: ft_l, kind: dropout, start_s: 12.0, duration_s: 0.1}\n")


def test_coman_preset_is_cited_seeded_and_in_range():
    """The preset's numbers are the table's; the IMU bias is a per-seed draw within ±0.5°."""
    a, b = PRESETS["coman"](1), PRESETS["coman"](2)
    assert PRESETS["ideal"](1) == []
    bias_a = next(f for f in a if f.channel == "imu_rpy" and f.kind == "bias").axis_values()
    bias_b = next(f for f in b if f.channel == "imu_rpy" and f.kind == "bias").axis_values()
    assert np.all(np.abs(bias_a[:2]) <= COMAN_SENSING["imu_bias_max_rad"]) and bias_a[2] == 0.0
    assert not np.array_equal(bias_a, bias_b)
    assert PRESETS["coman"](1) == a  # the same seed, the same draw
    ft_noise = next(f for f in a if f.channel == "ft_l" and f.kind == "noise").axis_values()
    np.testing.assert_array_equal(ft_noise, COMAN_SENSING["ft_noise"])
    for fault in a:
        fault.validate("coman")


# --- the sensors deriving the controller's inputs from the raw vector ---------------------------

def _sensor_outputs(faults):
    scenario = coman_drake.LoadExperiment("exp4")
    scenario.sensing.faults = faults
    diagram = MakeComanOnPlatform(scenario)
    context = diagram.CreateDefaultContext()
    SetInitialState(diagram, context, scenario)
    diagram.get_input_port(0).FixValue(context, np.zeros(12))
    simulator = Simulator(diagram, context)
    simulator.AdvanceTo(0.003)  # the F/T state has been sampled
    return diagram, {name: diagram.GetOutputPort(f"coman.{name}").Eval(context).copy()
                     for name, _ in SENSOR_OUTPUTS}


@pytest.fixture(scope="module")
def ideal_outputs():
    return _sensor_outputs([])


def test_ideal_sensing_leaves_the_faults_block_out(ideal_outputs):
    """Ideal sensing builds no sensor-faults block and no noise source."""
    diagram, _ = ideal_outputs
    assert not diagram.HasSubsystemNamed("sensor_faults")
    assert not diagram.HasSubsystemNamed("sensing_noise")


def test_the_raw_path_with_exact_readings_reproduces_the_ideal_outputs(ideal_outputs):
    """A zero bias switches the derived outputs to the raw path: they equal the ideal path's to
    round-off (the raw path recomputes the kinematics from IMU and encoders).
    """
    diagram, raw = _sensor_outputs([SensorFault("imu_rpy", "bias", [0.0])])
    assert diagram.HasSubsystemNamed("sensor_faults")
    for name, _ in SENSOR_OUTPUTS:
        np.testing.assert_allclose(raw[name], ideal_outputs[1][name], atol=1e-9, err_msg=name)


def test_an_ft_fault_reaches_cop_force_and_wrench_of_that_foot_only(ideal_outputs):
    """An F/T bias changes that foot's force, COP and wrench, and nothing else."""
    _, ideal = ideal_outputs
    _, raw = _sensor_outputs([SensorFault("ft_l", "bias", [0.0, 0.0, 20.0, 0.0, 0.0, 0.0])])
    assert raw["force_z_l"][0] == pytest.approx(ideal["force_z_l"][0] + 20.0, abs=1e-6)
    assert not np.allclose(raw["cop_l"], ideal["cop_l"])
    assert not np.allclose(raw["wrench_l"], ideal["wrench_l"])
    for name in ("force_z_r", "cop_r", "wrench_r", "com_B", "imu_rpy", *TRUTH_OUTPUTS):
        np.testing.assert_allclose(raw[name], ideal[name], atol=1e-9, err_msg=name)


def test_an_imu_bias_shifts_imu_rpy_and_leaves_relative_kinematics(ideal_outputs):
    """The IMU bias reaches imu_rpy (so α_f, eq. 14); the foot orientations in the waist frame,
    the COM and the sensor positions in Σ_B are relative to the robot and do not change.
    """
    _, ideal = ideal_outputs
    _, raw = _sensor_outputs([SensorFault("imu_rpy", "bias", [0.0, 0.02, 0.0])])
    np.testing.assert_allclose(raw["imu_rpy"] - ideal["imu_rpy"], [0.0, 0.02, 0.0], atol=1e-9)
    for name in ("foot_orientation_l", "com_B", "sensor_position_l", "true_torso_tilt"):
        np.testing.assert_allclose(raw[name], ideal[name], atol=1e-9, err_msg=name)


def test_nan_encoders_make_the_kinematic_outputs_nan_and_keep_the_truth(ideal_outputs):
    """NaN encoders make the kinematic outputs NaN; the truth outputs are unchanged."""
    _, ideal = ideal_outputs
    _, raw = _sensor_outputs([SensorFault("encoders", "dropout", [0.0])])
    for name in ("foot_orientation_l", "foot_orientation_r", "com_B", "sensor_position_l",
                 "wrench_l"):
        assert np.all(np.isnan(raw[name])), name
    for name in TRUTH_OUTPUTS:
        np.testing.assert_allclose(raw[name], ideal[name], atol=1e-9, err_msg=name)
