"""Tests of coman_drake.analysis.reduced_model (the compliant pendulum of paper Fig. 2, eqs. 1, 2, 6, 9)."""

import math

import numpy as np
import pytest
from pydrake.autodiffutils import AutoDiffXd, ExtractGradient, ExtractValue, InitializeAutoDiff
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from coman_drake.analysis.reduced_model import (
    STATE_NAMES,
    ReducedPendulum,
    ReducedPendulum_,
    ReducedPendulumParams,
)
from coman_drake.stabilizer.admittance_controller import AdmittanceController, AdmittanceParams

T = 0.001
MGL = 15.95 * 9.81 * 0.35


def Fix(system, context, theta=(0.0, 0.0), tau_ext=(0.0, 0.0)):
    system.GetInputPort("pendulum_angle_reference").FixValue(context, np.asarray(theta, dtype=float))
    system.GetInputPort("external_torque").FixValue(context, np.asarray(tau_ext, dtype=float))


def Simulate(system, context, ticks):
    """The angles q after each of ``ticks`` updates (inputs as fixed)."""
    q = np.empty((ticks, 2))
    for i in range(ticks):
        context.SetDiscreteState(system.EvalUniquePeriodicDiscreteUpdate(context).get_vector()
                                 .CopyToVector())
        q[i] = context.get_discrete_state_vector().CopyToVector()[:2]
    return q


def test_is_difference_equation_with_named_ports():
    """One periodic update at the period; the ports and state have the documented names and sizes."""
    system = ReducedPendulum(ReducedPendulumParams(), 0.002)
    assert system.IsDifferenceEquationSystem() == (True, 0.002)
    assert [(system.get_input_port(i).get_name(), system.get_input_port(i).size())
            for i in range(system.num_input_ports())] == [
        ("pendulum_angle_reference", 2), ("external_torque", 2)]
    assert [(system.get_output_port(i).get_name(), system.get_output_port(i).size())
            for i in range(system.num_output_ports())] == [
        ("wrench_l", 6), ("wrench_r", 6), ("sensor_position", 3), ("com_measured", 3), ("angle", 2)]
    assert system.state_names() == STATE_NAMES
    assert system.CreateDefaultContext().get_discrete_state_vector().size() == len(STATE_NAMES)


def test_outputs_have_no_direct_feedthrough():
    """Outputs depend on the state only, so the loop with the controller has no algebraic loop."""
    system = ReducedPendulum()
    for i in range(system.num_input_ports()):
        for j in range(system.num_output_ports()):
            assert not system.HasDirectFeedthrough(i, j)


@pytest.mark.parametrize("damper", ["across_spring", "on_link"])
def test_free_response_matches_small_angle_solution(damper):
    """θ_d = 0: q follows the damped oscillation of eq. 1 linearised (ω² = (K_s − mgl)/I, σ = B/2I)."""
    params = ReducedPendulumParams(damper=damper)
    system = ReducedPendulum(params, T)
    context = system.CreateDefaultContext()
    Fix(system, context)
    q_init = np.array([0.004, 0.01])
    context.SetDiscreteState(np.concatenate([q_init, np.zeros(6)]))
    duration_s = [0.6, 3.0]
    q = Simulate(system, context, int(round(max(duration_s) / T)))
    t = T * np.arange(1, q.shape[0] + 1)
    for k in range(2):
        Ks, B, I_kgm2 = params.physical_stiffness[k], params.physical_damping[k], params.inertia_kgm2
        sigma = B / (2 * I_kgm2)
        omega = math.sqrt((Ks - MGL) / I_kgm2 - sigma ** 2)
        q_exact = q_init[k] * np.exp(-sigma * t) * (np.cos(omega * t) + sigma / omega * np.sin(omega * t))
        window = t <= duration_s[k]
        assert np.max(np.abs(q[window, k] - q_exact[window])) < 0.02 * q_init[k]
        # Frequency from the mean spacing of the upward zero crossings, decay from successive peaks.
        crossings = t[window][1:][(q[window, k][:-1] < 0) & (q[window, k][1:] >= 0)]
        assert 2 * math.pi / np.mean(np.diff(crossings)) == pytest.approx(omega, rel=0.01)
        peaks = [i for i in range(1, window.sum() - 1)
                 if q[i, k] > q[i - 1, k] and q[i, k] >= q[i + 1, k]]
        decay = np.log(q[peaks[0], k] / q[peaks[-1], k]) / (t[peaks[-1]] - t[peaks[0]])
        assert decay == pytest.approx(sigma, rel=0.03)


def test_outputs_match_eq6_and_the_com_map():
    """wrench_l is eq. 6's spring torque (plus the damper if asked); com_measured inverts to q."""
    q, v, theta, rate = np.array([0.03, -0.05]), np.array([0.2, -0.1]), np.array([0.01, 0.02]), \
        np.array([0.5, -0.4])
    for measured, damper, expected in [
            ("spring", "across_spring", [2822.0 * (0.01 - 0.03), 217.0 * (0.02 + 0.05)]),
            ("spring_damper", "across_spring", [2822.0 * (0.01 - 0.03) + 47.0 * (0.5 - 0.2),
                                                217.0 * (0.02 + 0.05) + 3.5 * (-0.4 + 0.1)]),
            ("spring_damper", "on_link", [2822.0 * (0.01 - 0.03) - 47.0 * 0.2,
                                          217.0 * (0.02 + 0.05) + 3.5 * 0.1])]:
        system = ReducedPendulum(ReducedPendulumParams(measured_torque=measured, damper=damper), T)
        context = system.CreateDefaultContext()
        context.SetDiscreteState(np.concatenate([q, v, theta, rate]))
        wrench = system.GetOutputPort("wrench_l").Eval(context)
        np.testing.assert_allclose(wrench, expected + [0.0] * 4, rtol=1e-14)
        np.testing.assert_array_equal(system.GetOutputPort("wrench_r").Eval(context), np.zeros(6))
        np.testing.assert_array_equal(system.GetOutputPort("sensor_position").Eval(context),
                                      np.zeros(3))
        np.testing.assert_array_equal(system.GetOutputPort("angle").Eval(context), q)
        c = system.GetOutputPort("com_measured").Eval(context)
        assert np.linalg.norm(c) == pytest.approx(0.35, rel=1e-14)
        # The controller's inversion (admittance_controller: q_kin = [atan2(−c_y, c_z), atan2(c_x, c_z)]).
        np.testing.assert_allclose([math.atan2(-c[1], c[2]), math.atan2(c[0], c[2])], q, rtol=1e-14)


def test_forward_lean_held_by_the_spring_reads_negative_torque():
    """Sign check (DESIGN §2): leaning forward held still, τ_y = −m g l sin q < 0."""
    q_y = 0.05
    theta_y = q_y - MGL * math.sin(q_y) / 217.0  # K_s(θ_d − q) + m g l sin q = 0 (eq. 1 at rest)
    system = ReducedPendulum()
    context = system.CreateDefaultContext()
    context.SetDiscreteState([0.0, q_y, 0.0, 0.0, 0.0, theta_y, 0.0, 0.0])
    Fix(system, context, theta=(0.0, theta_y))
    tau_y = system.GetOutputPort("wrench_l").Eval(context)[1]
    assert tau_y == pytest.approx(-MGL * math.sin(q_y), rel=1e-12) and tau_y < 0
    x = system.EvalUniquePeriodicDiscreteUpdate(context).get_vector().CopyToVector()
    assert abs(x[1] - q_y) < 1e-12 and abs(x[3]) < 1e-9  # it stays there


def test_controller_recovers_q_from_the_outputs():
    """Wired to the AdmittanceController, eq. 24 + eq. 7 give q̂ = q exactly; eq. 25 inverted gives q."""
    for discretization, key in (("consistent", "qhat_prev"), ("measured", "qkin_prev")):
        builder = DiagramBuilder()
        pendulum = builder.AddNamedSystem("pendulum", ReducedPendulum())
        controller = builder.AddNamedSystem(
            "admittance", AdmittanceController(AdmittanceParams(discretization=discretization), T))
        for name in ("equilibrium", "terrain_inclination"):
            source = builder.AddSystem(ConstantVectorSource(np.zeros(2)))
            builder.Connect(source.get_output_port(), controller.GetInputPort(name))
        builder.Connect(pendulum.GetOutputPort("wrench_l"), controller.GetInputPort("wrench_l"))
        builder.Connect(pendulum.GetOutputPort("wrench_r"), controller.GetInputPort("wrench_r"))
        for side in "lr":
            builder.Connect(pendulum.GetOutputPort("sensor_position"),
                            controller.GetInputPort(f"sensor_position_{side}"))
        if controller.HasInputPort("com_measured"):
            builder.Connect(pendulum.GetOutputPort("com_measured"),
                            controller.GetInputPort("com_measured"))
        builder.Connect(controller.GetOutputPort("pendulum_angle"),
                        pendulum.GetInputPort("pendulum_angle_reference"))
        builder.ExportInput(pendulum.GetInputPort("external_torque"))
        diagram = builder.Build()
        context = diagram.CreateDefaultContext()
        diagram.get_input_port(0).FixValue(context, np.zeros(2))
        q = np.array([0.02, -0.03])
        theta = np.array([0.01, 0.015])
        pendulum_context = pendulum.GetMyMutableContextFromRoot(context)
        pendulum_context.SetDiscreteState(np.concatenate([q, np.zeros(2), theta, np.zeros(2)]))
        controller_context = controller.GetMyMutableContextFromRoot(context)
        x = controller_context.get_discrete_state_vector().CopyToVector()
        names = controller.state_names()
        x[names.index("theta_d_x"):names.index("theta_d_y") + 1] = theta
        x[-1] = 1.0
        controller_context.SetDiscreteState(x)
        update = diagram.EvalUniquePeriodicDiscreteUpdate(context)
        new = update.get_vector(1).CopyToVector()
        np.testing.assert_allclose(new[[names.index(f"{key}_x"), names.index(f"{key}_y")]], q,
                                   rtol=1e-13)


def test_step_of_the_reference_kicks_through_the_damper_only_across_the_spring():
    """A θ_d step: with the damper across the spring (eq. 1) the link gets about B Δθ / I more speed."""
    step = 0.01
    speeds = {}
    for damper in ("across_spring", "on_link"):
        system = ReducedPendulum(ReducedPendulumParams(damper=damper), T)
        context = system.CreateDefaultContext()
        Fix(system, context, theta=(step, step))
        speeds[damper] = system.EvalUniquePeriodicDiscreteUpdate(context).get_vector().CopyToVector()[2:4]
        np.testing.assert_allclose(
            system.EvalUniquePeriodicDiscreteUpdate(context).get_vector().CopyToVector()[4:8],
            [step, step, step / T, step / T], rtol=1e-14)  # θ_d(i) and its backward difference (eq. 9)
    # Over one period the damper force B·(Δθ/T) gives Δq̇ ≈ B Δθ / I (less what the motion takes back).
    np.testing.assert_allclose(speeds["across_spring"] - speeds["on_link"],
                               np.array([47.0, 3.5]) * step / 2.7, rtol=0.02)


@pytest.mark.parametrize("seed", [0, 1])
def test_autodiff_update_matches_float_and_finite_differences(seed):
    """Under AutoDiffXd the update and outputs equal float's; the gradient equals central differences."""
    rng = np.random.default_rng(seed)
    params = ReducedPendulumParams(slope_rad=list(rng.uniform(-0.1, 0.1, 2)),
                                   measured_torque="spring_damper")
    system = ReducedPendulum(params, T)
    ad_system = system.ToScalarType[AutoDiffXd]()
    assert isinstance(ad_system, ReducedPendulum_[AutoDiffXd])
    x = np.concatenate([rng.uniform(-0.1, 0.1, 2), rng.uniform(-1, 1, 2), rng.uniform(-0.1, 0.1, 2),
                        rng.uniform(-1, 1, 2)])
    u = (rng.uniform(-0.1, 0.1, 2), rng.uniform(-5, 5, 2))
    context = system.CreateDefaultContext()
    context.SetDiscreteState(x)
    Fix(system, context, *u)
    ad_context = ad_system.CreateDefaultContext()
    ad_context.SetTimeStateAndParametersFrom(context)
    ad_system.FixInputPortsFrom(system, context, ad_context)
    ad_context.SetDiscreteState(InitializeAutoDiff(x).reshape(-1))
    f = system.EvalUniquePeriodicDiscreteUpdate(context).get_vector().CopyToVector()
    f_ad = ad_system.EvalUniquePeriodicDiscreteUpdate(ad_context).get_vector().CopyToVector()
    np.testing.assert_allclose(ExtractValue(f_ad).reshape(-1), f, rtol=1e-14, atol=1e-15)
    for i in range(system.num_output_ports()):
        np.testing.assert_allclose(ExtractValue(ad_system.get_output_port(i).Eval(ad_context)).reshape(-1),
                                   system.get_output_port(i).Eval(context), rtol=1e-14, atol=1e-15)
    h = 1e-6

    def Step(z):
        context.SetDiscreteState(z)
        return system.EvalUniquePeriodicDiscreteUpdate(context).get_vector().CopyToVector()

    fd = np.column_stack([(Step(x + h * e) - Step(x - h * e)) / (2 * h) for e in np.eye(x.size)])
    np.testing.assert_allclose(ExtractGradient(f_ad), fd, rtol=1e-6, atol=1e-6)


def test_params_survive_scalar_conversion():
    """The AutoDiff copy keeps the parameters and the period."""
    params = ReducedPendulumParams(inertia_kgm2=3.1, slope_rad=[0.01, -0.02], substeps=4,
                                   damper="on_link")
    converted = ReducedPendulum(params, 0.005).ToAutoDiffXd()
    assert converted.params() == params
    assert converted.period_s() == 0.005


@pytest.mark.parametrize("field, value", [
    ("inertia_kgm2", 0.0), ("inertia_kgm2", float("nan")), ("mass_kg", -1.0), ("length_m", 0.0),
    ("gravity_mps2", -9.81), ("physical_stiffness", [0.0, 217.0]), ("physical_stiffness", [1.0]),
    ("physical_damping", [-1.0, 3.5]), ("slope_rad", [0.0, float("inf")]), ("substeps", 0),
    ("substeps", 2.5), ("substeps", True), ("damper", "parallel"), ("measured_torque", "total"),
])
def test_bad_params_raise_naming_the_field(field, value):
    """Each out-of-range field raises ValueError with the field's name."""
    with pytest.raises(ValueError, match=field):
        ReducedPendulumParams(**{field: value})


def test_params_are_validated_again_by_the_block():
    """A field broken after construction (as yaml loaders do) is caught by the block."""
    params = ReducedPendulumParams()
    params.mass_kg = 0.0
    with pytest.raises(ValueError, match="mass_kg"):
        ReducedPendulum(params, T)
    with pytest.raises(ValueError, match="period_s"):
        ReducedPendulum(ReducedPendulumParams(), 0.0)
