"""Tests of coman_drake.extensions.imu_latency: the late IMU attitude brought up to date by leg
odometry over the latency (eq. L1), given to the sensors as their ``imu_latency`` strategy.
"""

import numpy as np
import pytest
from pydrake.math import RollPitchYaw, RotationMatrix
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, LogVectorOutput

import coman_drake
from coman_drake.diagram import AddComanOnPlatform, SetInitialState
from coman_drake.extensions.imu_latency import (
    CompensatedTicks,
    ImuLatencyCompensation,
    ImuLatencyExtension,
    ImuLatencyParams,
    LatencyTurn,
    TurnAboutWaist,
)
from coman_drake.robot.sensor_faults import COMAN_SENSING, SensingParams, SensorFault
from coman_drake.robot.sensors import ComanSensors
from coman_drake.scenario import LoadScenario, ScenarioError

PERIOD_S = 0.001


def _rotation(rpy):
    return RotationMatrix(RollPitchYaw(rpy)).matrix()


def test_latency_turn_recovers_the_current_waist_attitude_when_the_loaded_foot_is_at_rest():
    """R_WWaist(t) = R_WWaist(t − n) R_WaistFt(t − n) R_WaistFt(t)ᵀ for a foot fixed in W; an
    unloaded (swinging) foot that moves does not count.
    """
    R_late, R_now = _rotation([0.02, -0.05, 0.3]), _rotation([0.035, -0.02, 0.31])
    R_left = _rotation([0.01, 0.03, 0.29])  # the loaded foot, at rest in W
    R_swing_old, R_swing_now = _rotation([0.0, 0.2, 0.3]), _rotation([0.1, -0.1, 0.2])
    p_w = np.array([0.1, -0.2, 0.5])
    # What the sensors compute from the late IMU and the current encoders:
    # R_WFt = R_late · R_WaistFt(t), with R_WaistFt(t) = R_nowᵀ R_WFt(t).
    feet_now = [R_now.T @ R_left, R_now.T @ R_swing_now]
    feet_old = [R_late.T @ R_left, R_late.T @ R_swing_old]
    M_WWaist = np.hstack([R_late, p_w[:, None]]).tolist()
    M_WFt = [np.hstack([R_late @ F, (p_w + R_late @ [0.0, 0.05 * s, -0.45])[:, None]]).tolist()
             for F, s in zip(feet_now, (1, -1))]
    history = np.concatenate([F.reshape(-1) for F in feet_old])
    turn = LatencyTurn(M_WWaist, M_WFt, history, 150.0, 0.0)
    M_WWaist_2, M_WFt_2, com = TurnAboutWaist(turn, M_WWaist, M_WFt, p_w + [0.0, 0.0, 0.1])
    np.testing.assert_allclose(np.array(M_WWaist_2)[:, :3], R_now, atol=1e-12)
    np.testing.assert_allclose(np.array(M_WFt_2[0])[:, :3], R_left, atol=1e-12)
    np.testing.assert_allclose(np.array(M_WWaist_2)[:, 3], p_w, atol=1e-12)  # about the waist
    np.testing.assert_allclose(com, p_w + R_now @ R_late.T @ [0.0, 0.0, 0.1], atol=1e-12)
    # The strategy object the sensors call does the same.
    again = ImuLatencyCompensation(3).Turn(M_WWaist, M_WFt, p_w + [0.0, 0.0, 0.1], history,
                                           150.0, 0.0)
    np.testing.assert_allclose(np.array(again[0])[:, :3], R_now, atol=1e-12)
    np.testing.assert_allclose(again[2], com, atol=1e-15)
    # Both feet loaded, the second one moved: the blend is no longer exact (the foot-at-rest
    # assumption is broken), yet it stays a rotation.
    blended = LatencyTurn(M_WWaist, M_WFt, history, 80.0, 80.0)
    np.testing.assert_allclose(blended @ blended.T, np.eye(3), atol=1e-12)
    assert not np.allclose(blended @ R_late, R_now, atol=1e-3)


def _imu_and_truth(faults, compensation_ticks, duration_s=0.025):
    """imu_rpy (the sensors') and the plant's waist attitude, per tick, on the robot whose
    joints are driven from the standing pose to 0 (the waist turns over the feet).
    """
    scenario = coman_drake.LoadExperiment("exp4")
    scenario.sensing.faults = faults
    builder = DiagramBuilder()
    latency = ImuLatencyCompensation(compensation_ticks) if compensation_ticks else None
    parts = AddComanOnPlatform(builder, scenario, imu_latency=latency)
    refs = builder.AddSystem(ConstantVectorSource(np.zeros(12)))
    builder.Connect(refs.get_output_port(), parts.actuators.GetInputPort("position_reference"))
    imu = LogVectorOutput(parts.sensor("imu_rpy"), builder, PERIOD_S)
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    SetInitialState(diagram, context, scenario)
    simulator = Simulator(diagram, context)
    simulator.AdvanceTo(duration_s)
    return imu.FindLog(simulator.get_context()).data().T


def test_the_sensors_compensate_a_known_imu_latency_by_leg_odometry():
    """With the IMU 3 ticks late, the sensors' attitude (compensated over 3 ticks) follows the
    waist's true attitude far closer than the late reading itself, while the waist turns at
    ~100°/s over feet that stay on the plate (the first 25 ms after the joint references jump
    to 0; later the feet start to move and the foot-at-rest assumption fails).
    """
    truth = _imu_and_truth([SensorFault("imu_rpy", "bias", [0.0])], 0)  # exact, on time
    late = _imu_and_truth([SensorFault("imu_rpy", "delay", [3])], 0)
    fixed = _imu_and_truth([SensorFault("imu_rpy", "delay", [3])], 3)
    moved = np.degrees(np.abs(truth[-1, :2] - truth[5, :2])).max()
    assert moved > 0.5, moved  # the test's premise: the waist turns
    err_late = np.degrees(np.abs(late[5:, :2] - truth[5:, :2])).max()
    err_fixed = np.degrees(np.abs(fixed[5:, :2] - truth[5:, :2])).max()
    assert err_late > 0.05, err_late
    assert err_fixed < 0.1 * err_late, (err_fixed, err_late)


def test_latency_compensation_defaults_to_the_presets_documented_latency_and_is_validated():
    """The compensated latency is the preset's documented one unless set, 0 with ideal sensing
    or for a delay added as a fault; out-of-range latencies are refused naming the field, and
    the sensors take the strategy only with the measured raw path.
    """
    default = ImuLatencyParams()
    assert CompensatedTicks(default, SensingParams(preset="coman")) == \
        COMAN_SENSING["imu_delay_ticks"]
    # A delay added as a fault is unknown to the robot's software: not compensated by default.
    assert CompensatedTicks(default, SensingParams(
        faults=[SensorFault("imu_rpy", "delay", [3])])) == 0
    assert CompensatedTicks(ImuLatencyParams(ticks=0), SensingParams(preset="coman")) == 0
    assert CompensatedTicks(ImuLatencyParams(ticks=5), SensingParams(preset="coman")) == 5
    assert CompensatedTicks(ImuLatencyParams(ticks=5), SensingParams()) == 0  # ideal: the plant
    with pytest.raises(ScenarioError, match=r"controller\.imu_latency_compensation\.ticks = -1"):
        LoadScenario("sensing: {preset: coman}\n"
                     "controller: {imu_latency_compensation: {ticks: -1}}\n")
    with pytest.raises(ValueError, match=r"ImuLatencyParams\.ticks = 2\.5: must be an integer; "
                                         r"accepted range \[0, 100\] ticks"):
        ImuLatencyParams(ticks=2.5)
    parts = AddComanOnPlatform(DiagramBuilder(), coman_drake.LoadExperiment("exp4"))
    instances = (parts.plant, parts.plant.GetModelInstanceByName("coman"),
                 parts.plant.GetModelInstanceByName("platform"))
    with pytest.raises(ValueError, match=r"imu_latency=\.\.\.\) needs measured_raw"):
        ComanSensors(*instances, PERIOD_S, imu_latency=ImuLatencyCompensation(3))
    for bad in (101, 0, 2.5, True):
        with pytest.raises(ValueError, match=rf"ImuLatencyCompensation\.ticks = {bad!r}: "
                                             r"accepted an integer in \[1, 100\]"):
            ImuLatencyCompensation(bad)


def test_the_extension_gives_the_sensors_the_compensation_only_with_a_latency():
    """The extension hands the sensors ImuLatencyCompensation(n) with the coman preset (n = 3 or
    the set ticks) and nothing with ideal sensing or ticks = 0.
    """
    coman = LoadScenario("sensing: {preset: coman}")
    options = ImuLatencyExtension(ImuLatencyParams()).SensorStrategies(coman)
    assert options["imu_latency"].ticks == COMAN_SENSING["imu_delay_ticks"]
    assert ImuLatencyExtension(ImuLatencyParams(ticks=2)).SensorStrategies(coman)[
        "imu_latency"].ticks == 2
    assert ImuLatencyExtension(ImuLatencyParams(ticks=0)).SensorStrategies(coman) == {}
    assert ImuLatencyExtension(ImuLatencyParams()).SensorStrategies(LoadScenario("name: x")) == {}
