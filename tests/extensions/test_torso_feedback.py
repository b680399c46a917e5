"""Tests of coman_drake.extensions.torso_feedback: the waist command of the attitude compensation
turned against the IMU's filtered roll and pitch (the TorsoImuFeedback block between the
attitude compensation and the COM IK).
"""

import copy
import math
import types

import numpy as np
import pytest
from pydrake.autodiffutils import AutoDiffXd, ExtractGradient, ExtractValue, InitializeAutoDiff
from pydrake.common.eigen_geometry import Quaternion
from pydrake.math import RotationMatrix
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from coman_drake.analysis.torso_feedback import StandingLoopScenario
from coman_drake.controllers.loop import StabilizerLoop
from coman_drake.diagram import MakeStabilizationDiagram
from coman_drake.extensions.torso_feedback import (
    FEEDBACK_GAIN_MAX,
    TorsoFeedbackExtension,
    TorsoFeedbackParams,
    TorsoImuFeedback,
    TorsoImuFeedback_,
)
from coman_drake.runs.experiments import LoadExperiment
from coman_drake.scenario import Scenario
from coman_drake.stabilizer.attitude_compensation import AttitudeCompensation

PERIOD_S = 0.001


def Feedback(gain_xy, filter_hz=5.0):
    """The feedback block with gains [k_x, k_y] and the roll/pitch filter's cut-off, Hz."""
    return TorsoImuFeedback(TorsoFeedbackParams(gain_xy=list(gain_xy), filter_hz=filter_hz),
                            PERIOD_S)


def FeedForward(q0):
    """The attitude compensation's waist orientation (eqs. 21-23) for the equilibrium q0."""
    paper = AttitudeCompensation(PERIOD_S)
    context = paper.CreateDefaultContext()
    paper.GetInputPort("equilibrium").FixValue(context, np.asarray(q0, dtype=float))
    return paper.GetOutputPort("torso_orientation").Eval(context).copy()


def FeedbackTick(system, context, q0, rpy):
    """One tick of the feedback block on the feed-forward of q0: (output quaternion, state)."""
    system.GetInputPort("torso_orientation").FixValue(context, FeedForward(q0))
    system.GetInputPort("imu_rpy").FixValue(context, np.asarray(rpy, dtype=float))
    out = system.GetOutputPort("torso_orientation").Eval(context).copy()
    state = system.EvalUniquePeriodicDiscreteUpdate(context).get_vector().CopyToVector()
    return out, state


def test_feedback_off_by_default_and_ports_with_it_on():
    """The paper's block has no IMU input and refuses feedback arguments; the feedback block
    reads the waist command (4) and ``imu_rpy`` (3), outputs the waist command (4), and keeps
    the filtered roll and pitch (2 states, rad, initially 0); the extension adds it only where a
    gain is above 0.
    """
    paper = AttitudeCompensation(PERIOD_S)
    assert paper.num_input_ports() == 1 and not paper.HasInputPort("imu_rpy")
    assert len(paper.state_names()) == 4
    with pytest.raises(TypeError, match="TorsoImuFeedback"):
        AttitudeCompensation(PERIOD_S, [0.0, 1.2], 5.0)
    on = Feedback([0.0, 1.2])
    assert on.IsDifferenceEquationSystem() == (True, PERIOD_S)
    assert [(on.get_input_port(i).get_name(), on.get_input_port(i).size())
            for i in range(on.num_input_ports())] == [("torso_orientation", 4), ("imu_rpy", 3)]
    assert [(on.get_output_port(i).get_name(), on.get_output_port(i).size())
            for i in range(on.num_output_ports())] == [("torso_orientation", 4)]
    assert on.state_names() == ("roll_filtered_rad", "pitch_filtered_rad")
    np.testing.assert_array_equal(on.CreateDefaultContext().get_discrete_state_vector()
                                  .CopyToVector(), [0, 0])
    for gains, added in (([0.0, 0.0], False), ([0.0, 1.28], True), ([0.5, 0.0], True)):
        builder = DiagramBuilder()
        attitude = builder.AddSystem(AttitudeCompensation(PERIOD_S))
        imu = builder.AddSystem(ConstantVectorSource(np.zeros(3)))  # the sensors' imu_rpy
        coman = types.SimpleNamespace(sensor={"imu_rpy": imu.get_output_port()}.__getitem__)
        loop = StabilizerLoop(builder, Scenario(), coman, None, ("torso_feedback",), None, ())
        loop.signals["torso_orientation"] = attitude.GetOutputPort("torso_orientation")
        TorsoFeedbackExtension(TorsoFeedbackParams(gain_xy=gains)).CommandTorso(loop)
        assert ("torso_feedback" in loop.systems) is added
        if added:
            feedback = loop.systems["torso_feedback"]
            assert loop.signals["torso_orientation"] is feedback.GetOutputPort("torso_orientation")
        else:
            assert loop.signals["torso_orientation"] is attitude.GetOutputPort("torso_orientation")


def test_feedback_filter_is_first_order_at_the_cut_off():
    """The filtered roll and pitch follow e_k = e_{k-1} + a (rpy_k − e_{k-1}),
    a = 1 − exp(−2π f_c T); the yaw is not read.
    """
    cut_off_hz = 5.0
    system = Feedback([0.5, 1.0], cut_off_hz)
    context = system.CreateDefaultContext()
    a = 1.0 - math.exp(-2.0 * math.pi * cut_off_hz * PERIOD_S)
    e = np.zeros(2)
    for k in range(50):
        rpy = [0.02 * math.sin(0.1 * k), -0.03, 0.7 * k]
        _, state = FeedbackTick(system, context, [0.0, 0.0], rpy)
        e = e + a * (np.array(rpy[:2]) - e)
        np.testing.assert_allclose(state, e, atol=1e-15)
        context.SetDiscreteState(state)


def test_feedback_turns_the_waist_against_the_measured_pitch_and_roll():
    """In the steady state (filter settled on a constant rpy) the output is the feed-forward
    quaternion turned by −k_y pitch about y after −k_x roll about x, on the Σ_B side.
    """
    kx, ky = 0.7, 1.3
    system = Feedback([kx, ky])
    context = system.CreateDefaultContext()
    roll, pitch = 0.03, -0.05
    q0 = [0.1, -0.2]
    context.SetDiscreteState([roll, pitch])  # the filter already at rpy
    out, state = FeedbackTick(system, context, q0, [roll, pitch, 0.4])
    np.testing.assert_allclose(state, [roll, pitch], atol=1e-15)
    R_ff = RotationMatrix(Quaternion(FeedForward(q0)))
    expected = (RotationMatrix.MakeYRotation(-ky * pitch) @ RotationMatrix.MakeXRotation(-kx * roll)
                @ R_ff).matrix()
    np.testing.assert_allclose(RotationMatrix(Quaternion(out)).matrix(), expected, atol=1e-14)
    assert np.linalg.norm(out) == pytest.approx(1.0, abs=1e-15)


def test_feedback_sign_reduces_a_pitched_waist():
    """A waist pitched forward (+y) is commanded back (−y): the loop opposes the error."""
    system = Feedback([0.0, 1.0])
    context = system.CreateDefaultContext()
    context.SetDiscreteState([0.0, 0.1])
    out, _ = FeedbackTick(system, context, [0.0, 0.0], [0.0, 0.1, 0.0])
    np.testing.assert_allclose(out, [math.cos(0.05), 0.0, -math.sin(0.05), 0.0], atol=1e-15)


@pytest.mark.parametrize("gain_xy, cut_off_hz, match", [
    ([-0.1, 0.0], 5.0, r"gain_xy\[0\] = -0\.1"), ([0.0, 5.5], 5.0, r"gain_xy\[1\].*\[0, 5\]"),
    ([0.0], 5.0, r"gain_xy.*a list \[x, y\] of two numbers"),
    ([0.0, 1.0], 0.0, "filter_hz = 0"), ([0.0, 1.0], 150.0, r"filter_hz.*\(0, 100\] Hz")])
def test_feedback_bad_parameters_raise(gain_xy, cut_off_hz, match):
    """A negative or too large gain, a wrong length or a cut-off out of (0, 100] Hz is refused."""
    assert FEEDBACK_GAIN_MAX == 5.0
    with pytest.raises(ValueError, match=match):
        TorsoFeedbackParams(gain_xy=gain_xy, filter_hz=cut_off_hz)
    params = TorsoFeedbackParams()
    params.gain_xy, params.filter_hz = gain_xy, cut_off_hz  # changed after construction
    with pytest.raises(ValueError, match=match):
        TorsoImuFeedback(params, PERIOD_S)


def test_feedback_autodiff_matches_finite_differences():
    """AutoDiffXd gives the float values and a Jacobian equal to central finite differences
    over [waist command, imu_rpy, state].
    """
    rng = np.random.default_rng(24)
    system = Feedback([0.6, 1.28])
    ad = system.ToAutoDiffXd()
    assert isinstance(ad, TorsoImuFeedback_[AutoDiffXd])
    context = system.CreateDefaultContext()

    def Float(z):
        context.SetDiscreteState(z[7:])
        system.GetInputPort("torso_orientation").FixValue(context, z[:4])
        system.GetInputPort("imu_rpy").FixValue(context, z[4:7])
        state = system.EvalUniquePeriodicDiscreteUpdate(context).get_vector().CopyToVector()
        return np.concatenate([state, system.GetOutputPort("torso_orientation").Eval(context)])

    for _ in range(4):
        z = np.concatenate([FeedForward(rng.uniform(-0.3, 0.3, 2)), rng.uniform(-0.3, 0.3, 3),
                            rng.uniform(-0.1, 0.1, 2)])
        seeded = InitializeAutoDiff(z).ravel()
        ad_context = ad.CreateDefaultContext()
        ad_context.SetDiscreteState(seeded[7:])
        ad.GetInputPort("torso_orientation").FixValue(ad_context, seeded[:4])
        ad.GetInputPort("imu_rpy").FixValue(ad_context, seeded[4:7])
        out = np.concatenate([
            ad.EvalUniquePeriodicDiscreteUpdate(ad_context).get_vector().CopyToVector(),
            ad.GetOutputPort("torso_orientation").Eval(ad_context)])
        np.testing.assert_allclose(ExtractValue(out).ravel(), Float(z), atol=1e-15)
        h = 1e-6
        J_fd = np.column_stack([(Float(z + h * e) - Float(z - h * e)) / (2 * h)
                                for e in np.eye(len(z))])
        np.testing.assert_allclose(ExtractGradient(out), J_fd, atol=1e-8)


def test_feedback_holds_a_non_finite_reading():
    """A NaN or inf roll or pitch (an IMU dropout) leaves that channel's filtered value as it
    was; the other channel still updates and the output stays finite.
    """
    system = Feedback([1.0, 1.0])
    context = system.CreateDefaultContext()
    context.SetDiscreteState([0.01, -0.02])
    out, state = FeedbackTick(system, context, [0.0, 0.1], [float("nan"), 0.05, float("nan")])
    assert state[0] == 0.01 and state[1] != -0.02
    assert np.all(np.isfinite(out))
    out, state = FeedbackTick(system, context, [0.0, 0.1], [0.0, float("inf"), 0.0])
    assert state[1] == -0.02 and np.all(np.isfinite(out))


def test_the_feedback_block_reads_the_imu_in_the_diagram():
    """With a gain the feedback block sits between the attitude compensation and the COM IK, its
    imu_rpy input wired to the sensors (the diagram builds; an unconnected input would fail in
    the simulation's first tick).
    """
    scenario = copy.deepcopy(StandingLoopScenario(LoadExperiment("exp5")))
    scenario.controller.torso_feedback.gain_xy = [0.0, 1.0]
    assert "torso_feedback" in scenario.controller.ActiveExtensions()
    diagram = MakeStabilizationDiagram(scenario)
    feedback = diagram.GetSubsystemByName("torso_feedback")
    assert feedback.HasInputPort("imu_rpy")
    context = diagram.CreateDefaultContext()
    feedback_context = feedback.GetMyContextFromRoot(context)
    feedback.GetInputPort("imu_rpy").Eval(feedback_context)
    attitude = diagram.GetSubsystemByName("attitude")
    np.testing.assert_array_equal(
        feedback.GetInputPort("torso_orientation").Eval(feedback_context),
        attitude.GetOutputPort("torso_orientation").Eval(attitude.GetMyContextFromRoot(context)))
    ik = diagram.GetSubsystemByName("com_ik")
    np.testing.assert_array_equal(
        ik.GetInputPort("torso_orientation").Eval(ik.GetMyContextFromRoot(context)),
        feedback.GetOutputPort("torso_orientation").Eval(feedback_context))
