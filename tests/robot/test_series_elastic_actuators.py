"""Tests of the series-elastic actuator block: exact motor discretisation, torques, limits, the
hold of a non-finite reference, AD.
"""

import dataclasses

import numpy as np
import pytest
from pydrake.autodiffutils import AutoDiffXd, ExtractGradient, ExtractValue, InitializeAutoDiff
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from coman_drake.robot.model import LEG_JOINT_NAMES
from coman_drake.robot.series_elastic_actuators import (
    COMPLIANT_INDICES,
    STIFF_INDICES,
    JointStiffness,
    MotorDiscretization,
    SeaParams,
    SeriesElasticActuators,
    SeriesElasticActuators_,
)

PERIOD_S = 0.001
N = 12
CI = list(COMPLIANT_INDICES)
SI = list(STIFF_INDICES)
#: The block's discrete state: motors [θ_m (6), θ̇_m (6)], held reference (12), counter (1).
NUM_STATES = 25
HELD = slice(12, 24)
COUNT = 24


# ---------------------------------------------------------------------------------------------
# Helpers: the continuous motor ODE integrated independently, and block evaluation.

def motor_gains(params, joint):
    """(k_p, k_d) of compliant joint ``joint`` (actuator order): the ankle fields for an ankle
    pitch joint, the hip/knee (``compliant_*``) fields otherwise (written out here, not taken
    from the module).
    """
    if LEG_JOINT_NAMES[joint].endswith("AnkSag"):
        return params.ankle_kp_Nm_per_rad, params.ankle_kd_Nms_per_rad
    return params.compliant_kp_Nm_per_rad, params.compliant_kd_Nms_per_rad


def motor_rk4(params, x0, theta_r, q, duration_s, h=1e-6, joint=0):
    """Integrates J θ̈ = k_p(θ_r − θ) − (k_d + b + b_s) θ̇ − k_s(θ − q) with θ_r, q held, with
    the motor gains of compliant joint ``joint``.

    Returns the final [θ, θ̇] and ∫θ dt over the interval (classic RK4 on [θ, θ̇, ∫θ]).
    """
    J = params.motor_inertia_kgm2
    kp, kd = motor_gains(params, joint)
    ks = params.spring_stiffness_Nm_per_rad
    d = kd + params.motor_damping_Nms_per_rad + params.spring_damping_Nms_per_rad

    def f(th, om):
        return om, (kp * (theta_r - th) - d * om - ks * (th - q)) / J

    th, om, integral = float(x0[0]), float(x0[1]), 0.0
    steps = int(round(duration_s / h))
    for _ in range(steps):
        k1t, k1o = f(th, om)
        k2t, k2o = f(th + 0.5 * h * k1t, om + 0.5 * h * k1o)
        k3t, k3o = f(th + 0.5 * h * k2t, om + 0.5 * h * k2o)
        k4t, k4o = f(th + h * k3t, om + h * k3o)
        # ∫θ: its derivative is θ, whose RK4 stages are th, th + h/2 k1t, th + h/2 k2t, th + h k3t.
        integral += h / 6.0 * (th + 2 * (th + 0.5 * h * k1t) + 2 * (th + 0.5 * h * k2t)
                               + (th + h * k3t))
        th += h / 6.0 * (k1t + 2 * k2t + 2 * k3t + k4t)
        om += h / 6.0 * (k1o + 2 * k2o + 2 * k3o + k4o)
    return np.array([th, om]), integral


def make(params=None, period_s=PERIOD_S):
    system = SeriesElasticActuators(params or SeaParams(), period_s)
    return system, system.CreateDefaultContext()


def full_state(motor_x, held=None, count=0.0):
    """The block's whole state from the motors' [θ_m (6), θ̇_m (6)], the held reference (12,
    default zero) and the non-finite tick count.
    """
    held = np.zeros(N) if held is None else np.asarray(held, dtype=float)
    return np.concatenate([motor_x, held, [count]])


def motor_vector(theta):
    """A 12-vector (actuator order) with the compliant joints' motor angles ``theta`` (6, rad)."""
    q_motor = np.zeros(N)
    q_motor[CI] = theta
    return q_motor


def evaluate(system, context, reference, joint_state):
    """Fixes the inputs; returns (joint_torque, motor_position, next discrete state)."""
    system.GetInputPort("position_reference").FixValue(context, reference)
    system.GetInputPort("joint_state").FixValue(context, joint_state)
    tau = np.array(system.GetOutputPort("joint_torque").Eval(context))
    motor = np.array(system.GetOutputPort("motor_position").Eval(context))
    update = system.EvalUniquePeriodicDiscreteUpdate(context).get_vector().CopyToVector()
    return tau, motor, update


def operating_point(seed=0):
    """A fixed-seed state and inputs with every torque well inside the default limits."""
    rng = np.random.default_rng(seed)
    q = rng.uniform(-0.3, 0.3, N)
    v = rng.uniform(-1.0, 1.0, N)
    ref = q + rng.uniform(-0.03, 0.03, N)
    theta = q[CI] + rng.uniform(-0.04, 0.04, 6)
    omega = rng.uniform(-1.0, 1.0, 6)
    return ref, np.concatenate([q, v]), np.concatenate([theta, omega])


# ---------------------------------------------------------------------------------------------
# MotorDiscretization.

@pytest.mark.parametrize("kp, kd", [(None, None), (1.0e4, 1.0e2), (1.0e6, 1.0e4)])
def test_discretization_matches_continuous_solution(kp, kd):
    """Ad, Bd, Cm, Dm reproduce the continuous motor ODE (fine RK4) period after period."""
    params = SeaParams() if kp is None else SeaParams(compliant_kp_Nm_per_rad=kp,
                                                      compliant_kd_Nms_per_rad=kd)
    Ad, Bd, Cm, Dm = MotorDiscretization(params, PERIOD_S)
    u = np.array([0.2, -0.1])  # θ_r, q held
    x_disc = np.array([0.05, -0.3])
    x_cont = x_disc.copy()
    for _ in range(5):
        mean_disc = Cm @ x_disc + Dm @ u
        x_cont, integral = motor_rk4(params, x_cont, u[0], u[1], PERIOD_S)
        x_disc = Ad @ x_disc + Bd @ u
        np.testing.assert_allclose(x_disc, x_cont, rtol=1e-6, atol=1e-10)
        assert mean_disc == pytest.approx(integral / PERIOD_S, rel=1e-6, abs=1e-10)


def test_discretization_equilibrium_is_the_static_balance():
    """The motor's static balance (k_p θ_r + k_s q)/(k_p + k_s) is a fixed point of Ad, Bd."""
    params = SeaParams()
    Ad, Bd, Cm, Dm = MotorDiscretization(params, PERIOD_S)
    kp, ks = params.compliant_kp_Nm_per_rad, params.spring_stiffness_Nm_per_rad
    u = np.array([0.3, -0.2])
    theta = (kp * u[0] + ks * u[1]) / (kp + ks)
    x = np.array([theta, 0.0])
    np.testing.assert_allclose(Ad @ x + Bd @ u, x, atol=1e-12)
    assert Cm @ x + Dm @ u == pytest.approx(theta, abs=1e-12)


def test_discretization_stable_at_the_stiffest_gains():
    """With kp = 1e6, kd = 1e4 the 1 ms discrete motor has spectral radius < 1 and finite entries."""
    params = SeaParams(compliant_kp_Nm_per_rad=1.0e6, compliant_kd_Nms_per_rad=1.0e4)
    Ad, Bd, Cm, Dm = MotorDiscretization(params, PERIOD_S)
    for matrix in (Ad, Bd, Cm, Dm):
        assert np.all(np.isfinite(matrix))
    assert np.max(np.abs(np.linalg.eigvals(Ad))) < 1.0


@pytest.mark.parametrize("period_s", [1e-4, 1e-3, 1e-2])
def test_discretization_stable_for_a_range_of_gains(period_s):
    """Ad has spectral radius < 1 and unit DC gain for every gain pair on a wide grid and T."""
    for kp in (0.0, 1.0, 91.0, 1e3, 1e4, 1e5, 1e6):
        for kd in (0.0, 1.1, 1e2, 1e4):
            params = SeaParams(compliant_kp_Nm_per_rad=kp, compliant_kd_Nms_per_rad=kd)
            Ad, Bd, Cm, Dm = MotorDiscretization(params, period_s)
            rho = np.max(np.abs(np.linalg.eigvals(Ad)))
            assert rho < 1.0, (kp, kd, period_s, rho)
            # Unit DC gain: a constant input drives θ to the static balance, so Bd = (I − Ad) x*.
            x_star = np.array([[kp, params.spring_stiffness_Nm_per_rad], [0.0, 0.0]]) / (
                kp + params.spring_stiffness_Nm_per_rad)
            np.testing.assert_allclose(Bd, (np.eye(2) - Ad) @ x_star, atol=1e-8)


# ---------------------------------------------------------------------------------------------
# The block: ports, timing, torques.

def test_ports_and_sizes():
    """The block has inputs position_reference (12), joint_state (24) and output joint_torque (12)."""
    system, _ = make()
    assert system.GetInputPort("position_reference").size() == 12
    assert system.GetInputPort("joint_state").size() == 24
    assert system.GetOutputPort("joint_torque").size() == 12
    assert system.GetOutputPort("motor_position").size() == 12
    assert system.num_discrete_state_groups() == 1
    assert system.CreateDefaultContext().get_discrete_state_vector().size() == NUM_STATES


@pytest.mark.parametrize("period_s", [0.001, 0.002])
def test_is_difference_equation_with_the_control_period(period_s):
    """IsDifferenceEquationSystem() == (True, period): the block ticks at the control period."""
    system, _ = make(period_s=period_s)
    assert system.IsDifferenceEquationSystem() == (True, period_s)


def test_compliant_and_stiff_torques_by_hand():
    """Compliant τ = k_s(θ̄ − q) − b_s q̇, stiff τ = k_p(θ_r − q) − k_d q̇; update = ODE end."""
    params = SeaParams()
    system, context = make(params)
    ref, js, x = operating_point(1)
    context.SetDiscreteState(full_state(x))
    tau, motor, update = evaluate(system, context, ref, js)
    q, v = js[:N], js[N:]
    ks, bs = params.spring_stiffness_Nm_per_rad, params.spring_damping_Nms_per_rad
    for k, j in enumerate(CI):
        x_end, integral = motor_rk4(params, [x[k], x[6 + k]], ref[j], q[j], PERIOD_S, joint=j)
        mean = integral / PERIOD_S
        assert tau[j] == pytest.approx(ks * (mean - q[j]) - bs * v[j], rel=1e-6, abs=1e-7), \
            LEG_JOINT_NAMES[j]
        assert update[k] == pytest.approx(x_end[0], rel=1e-8, abs=1e-10)
        assert update[6 + k] == pytest.approx(x_end[1], rel=1e-6, abs=1e-9)
        assert motor[j] == x[k]  # the motor angle at the start of the tick
    for j in SI:
        expected = params.stiff_kp_Nm_per_rad * (ref[j] - q[j]) - params.stiff_kd_Nms_per_rad * v[j]
        assert tau[j] == pytest.approx(expected, rel=1e-12), LEG_JOINT_NAMES[j]
        assert motor[j] == ref[j]
    assert np.all(np.abs(tau) < params.torque_limit_Nm)


def test_compliant_and_stiff_index_sets():
    """COMPLIANT_INDICES are the pitch (Sag) joints, STIFF_INDICES the roll and yaw joints."""
    assert [LEG_JOINT_NAMES[i] for i in CI] == ["LHipSag", "LKneeSag", "LAnkSag",
                                                "RHipSag", "RKneeSag", "RAnkSag"]
    assert [LEG_JOINT_NAMES[i] for i in SI] == ["LHipLat", "LHipYaw", "LAnkLat",
                                                "RHipLat", "RHipYaw", "RAnkLat"]


def test_ankles_have_their_own_motor_gains():
    """The ankle pitch motors use ankle_kp/kd, the hip and knee motors compliant_kp/kd: with
    different values, each joint's update and torque match the RK4 of its own gains.
    """
    params = SeaParams(compliant_kp_Nm_per_rad=200.0, compliant_kd_Nms_per_rad=3.0,
                       ankle_kp_Nm_per_rad=60.0, ankle_kd_Nms_per_rad=0.2)
    system, context = make(params)
    ref, js, x = operating_point(2)
    context.SetDiscreteState(full_state(x))
    tau, _, update = evaluate(system, context, ref, js)
    q = js[:N]
    ankles = [j for j in CI if LEG_JOINT_NAMES[j].endswith("AnkSag")]
    assert len(ankles) == 2
    for k, j in enumerate(CI):
        x_end, integral = motor_rk4(params, [x[k], x[6 + k]], ref[j], q[j], PERIOD_S, joint=j)
        assert update[k] == pytest.approx(x_end[0], rel=1e-8, abs=1e-10), LEG_JOINT_NAMES[j]
        assert update[6 + k] == pytest.approx(x_end[1], rel=1e-6, abs=1e-9), LEG_JOINT_NAMES[j]
    # The gains matter: the ankle's step differs from the one the hip/knee gains would give.
    hip_knee = SeaParams(compliant_kp_Nm_per_rad=200.0, compliant_kd_Nms_per_rad=3.0,
                         ankle_kp_Nm_per_rad=200.0, ankle_kd_Nms_per_rad=3.0)
    other, other_context = make(hip_knee)
    other_context.SetDiscreteState(full_state(x))
    _, _, other_update = evaluate(other, other_context, ref, js)
    k_ankle = list(CI).index(ankles[0])
    assert abs(other_update[6 + k_ankle] - update[6 + k_ankle]) > 1e-3
    # The effective static stiffness k_p k_s/(k_p + k_s) the statics use, per joint.
    assert JointStiffness(params)[ankles[0]] == pytest.approx(60.0 * 415.0 / 475.0)
    assert JointStiffness(params)[CI[0]] == pytest.approx(200.0 * 415.0 / 615.0)


def test_static_balance_gives_the_series_stiffness_torque():
    """A motor at its static balance stays and gives τ = k_s k_p/(k_p + k_s)(θ_r − q)."""
    params = SeaParams(ankle_kp_Nm_per_rad=150.0)
    system, context = make(params)
    kp = np.array([motor_gains(params, j)[0] for j in CI])
    ks = params.spring_stiffness_Nm_per_rad
    ref = np.full(N, 0.1)
    q = np.zeros(N)
    theta = (kp * ref[CI] + ks * q[CI]) / (kp + ks)
    x = np.concatenate([theta, np.zeros(6)])
    context.SetDiscreteState(full_state(x, held=ref))
    tau, _, update = evaluate(system, context, ref, np.concatenate([q, np.zeros(N)]))
    np.testing.assert_allclose(tau[CI], ks * kp / (kp + ks) * 0.1, rtol=1e-9)
    np.testing.assert_allclose(update, full_state(x, held=ref), atol=1e-12)


@pytest.mark.parametrize("limit", [50.0, 20.0])
def test_torque_limits_hold_exactly(limit):
    """Large errors saturate |τ| at exactly ±torque_limit_Nm; no torque exceeds it."""
    params = SeaParams(torque_limit_Nm=limit)
    system, context = make(params)
    q = np.zeros(N)
    sign = np.array([1.0, -1.0] * 6)
    ref = 10.0 * sign
    theta = 5.0 * sign[CI]
    context.SetDiscreteState(full_state(np.concatenate([theta, np.zeros(6)])))
    tau, _, _ = evaluate(system, context, ref, np.concatenate([q, np.zeros(N)]))
    assert np.max(np.abs(tau)) <= limit
    np.testing.assert_array_equal(tau[SI], limit * sign[SI])
    np.testing.assert_array_equal(tau[CI], limit * sign[CI])
    # Large link velocities saturate too (stiff: −k_d q̇).
    tau, _, _ = evaluate(system, context, q, np.concatenate([q, np.full(N, 1e4)]))
    np.testing.assert_array_equal(tau[SI], -limit)


def test_set_motor_state():
    """SetMotorState stores the compliant joints' angles and rates (default 0) of 12-vectors,
    leaving the held reference and the counter as they are.
    """
    system, context = make()
    held = np.linspace(-0.2, 0.2, N)
    system.SetHeldReference(context, held)
    q_motor = np.arange(N) * 0.01
    v_motor = np.arange(N) * -0.1
    system.SetMotorState(context, q_motor, v_motor)
    x = context.get_discrete_state_vector().CopyToVector()
    np.testing.assert_array_equal(x, full_state(np.concatenate([q_motor[CI], v_motor[CI]]), held))
    system.SetMotorState(context, q_motor)
    x = context.get_discrete_state_vector().CopyToVector()
    np.testing.assert_array_equal(x, full_state(np.concatenate([q_motor[CI], np.zeros(6)]), held))
    ref = np.full(N, 0.5)
    _, motor, _ = evaluate(system, context, ref, np.zeros(2 * N))
    np.testing.assert_array_equal(motor[CI], q_motor[CI])
    np.testing.assert_array_equal(motor[SI], ref[SI])


def test_default_motor_state_is_zero():
    """A default context starts with the motors at rest at zero, the held reference zero and no
    non-finite tick counted.
    """
    system, context = make()
    np.testing.assert_array_equal(context.get_discrete_state_vector().CopyToVector(),
                                  np.zeros(NUM_STATES))
    assert system.NonfiniteCommandTicks(context) == 0


def test_state_names_match_the_state():
    """state_names(): one per state entry — motors, held reference per joint, the counter."""
    system, context = make()
    names = system.state_names()
    assert len(names) == context.get_discrete_state_vector().size() == NUM_STATES
    assert len(set(names)) == len(names)
    assert names[:12] == tuple([f"motor_q_{LEG_JOINT_NAMES[j]}" for j in CI]
                               + [f"motor_w_{LEG_JOINT_NAMES[j]}" for j in CI])
    assert names[HELD] == tuple(f"held_reference_{j}" for j in LEG_JOINT_NAMES)
    assert names[COUNT] == "nonfinite_command_ticks"


def test_closed_loop_with_rigid_links_converges_to_the_reference():
    """Each joint driving a 0.01 kg·m² rigid link settles on the reference (hand-iterated loop)."""
    system, context = make()
    inertia = 0.01
    ref = np.linspace(-0.3, 0.3, N)
    q, v = np.zeros(N), np.zeros(N)
    errors = []
    for _ in range(15000):  # 15 s: the lightly damped link-spring mode decays at ~0.4 /s
        tau, motor, update = evaluate(system, context, ref, np.concatenate([q, v]))
        context.SetDiscreteState(update)
        v = v + PERIOD_S * tau / inertia
        q = q + PERIOD_S * v
        errors.append(np.max(np.abs(q - ref)))
    assert np.all(np.isfinite(q))
    assert np.max(np.abs(q - ref)) < 1e-3
    assert np.max(np.abs(v)) < 0.05
    np.testing.assert_allclose(motor[CI], ref[CI], atol=2e-3)
    np.testing.assert_array_equal(update[HELD], ref)
    assert update[COUNT] == 0.0
    # Stiff joints are fast: within 1e-6 rad after 1 s.
    assert np.max(np.abs(q[SI] - ref[SI])) < 1e-6
    assert max(errors[-1000:]) < 0.02 * max(errors[:1000])


# ---------------------------------------------------------------------------------------------
# Parameter validation.

@pytest.mark.parametrize("field, value", [
    ("spring_stiffness_Nm_per_rad", -1.0),
    ("spring_stiffness_Nm_per_rad", 0.0),
    ("motor_inertia_kgm2", 0.0),
    ("motor_inertia_kgm2", -0.1),
    ("torque_limit_Nm", 0.0),
    ("compliant_kp_Nm_per_rad", -1.0),
    ("compliant_kd_Nms_per_rad", -0.1),
    ("ankle_kp_Nm_per_rad", -1.0),
    ("ankle_kd_Nms_per_rad", -0.1),
    ("stiff_kp_Nm_per_rad", -5.0),
    ("stiff_kd_Nms_per_rad", -1.0),
    ("motor_damping_Nms_per_rad", -1.0),
    ("spring_damping_Nms_per_rad", -1e-3),
])
def test_params_reject_out_of_range(field, value):
    """SeaParams out of range raises ValueError naming the field and the accepted range."""
    with pytest.raises(ValueError, match=rf"{field} = .*accepted range"):
        SeaParams(**{field: value})


@pytest.mark.parametrize("field", ["spring_stiffness_Nm_per_rad", "compliant_kp_Nm_per_rad",
                                   "torque_limit_Nm"])
@pytest.mark.parametrize("value", [float("nan"), float("inf"), "415", None, True])
def test_params_reject_non_numbers(field, value):
    """SeaParams with NaN, inf, a string, None or a bool raises ValueError naming the field."""
    with pytest.raises(ValueError, match=field):
        SeaParams(**{field: value})


def test_params_accept_zero_gains():
    """Zero gains and damping are accepted (the lower end of the range is closed)."""
    params = SeaParams(compliant_kp_Nm_per_rad=0, compliant_kd_Nms_per_rad=0.0,
                       stiff_kp_Nm_per_rad=0.0, stiff_kd_Nms_per_rad=0, spring_damping_Nms_per_rad=0,
                       motor_damping_Nms_per_rad=0.0)
    assert params.compliant_kp_Nm_per_rad == 0


def test_block_revalidates_params_and_period():
    """The block re-validates changed params and the period, and refuses a non-SeaParams."""
    params = SeaParams()
    params.spring_stiffness_Nm_per_rad = -3.0
    with pytest.raises(ValueError, match="spring_stiffness_Nm_per_rad"):
        SeriesElasticActuators(params, PERIOD_S)
    with pytest.raises(ValueError, match="period_s"):
        SeriesElasticActuators(SeaParams(), 0.0)
    with pytest.raises(ValueError, match="period_s"):
        SeriesElasticActuators(SeaParams(), float("nan"))
    with pytest.raises(ValueError, match="SeaParams"):
        SeriesElasticActuators(dataclasses.asdict(SeaParams()), PERIOD_S)


# ---------------------------------------------------------------------------------------------
# AutoDiffXd.

def ad_evaluate(ad_system, ref, js, x):
    """Evaluates the AutoDiffXd block with derivatives seeded on [ref (12), joint_state (24),
    state (25)]; ``x`` is the whole state (``full_state``).
    """
    z = InitializeAutoDiff(np.concatenate([ref, js, x])).reshape(-1)
    context = ad_system.CreateDefaultContext()
    context.SetDiscreteState(z[36:])
    ad_system.GetInputPort("position_reference").FixValue(context, z[:12])
    ad_system.GetInputPort("joint_state").FixValue(context, z[12:36])
    tau = np.array(ad_system.GetOutputPort("joint_torque").Eval(context))
    update = ad_system.EvalUniquePeriodicDiscreteUpdate(context).get_vector().CopyToVector()
    return tau, update


def test_autodiff_conversion_gives_the_same_values():
    """SeriesElasticActuators_[AutoDiffXd] gives the float block's values, saturated or not."""
    system, context = make()
    ad_system = system.ToScalarType[AutoDiffXd]()
    assert isinstance(ad_system, SeriesElasticActuators_[AutoDiffXd])
    assert ad_system.IsDifferenceEquationSystem() == (True, PERIOD_S)
    for seed, scale in ((2, 1.0), (3, 40.0)):
        ref, js, x = operating_point(seed)
        ref = js[:N] + scale * (ref - js[:N])  # scale 40 drives several joints into the limit
        x = full_state(x, held=js[:N])
        context.SetDiscreteState(x)
        tau, _, update = evaluate(system, context, ref, js)
        tau_ad, update_ad = ad_evaluate(ad_system, ref, js, x)
        np.testing.assert_allclose(ExtractValue(tau_ad).reshape(-1), tau, rtol=1e-14, atol=1e-12)
        np.testing.assert_allclose(ExtractValue(update_ad).reshape(-1), update, rtol=1e-14,
                                   atol=1e-14)
    assert np.any(np.abs(tau) == SeaParams().torque_limit_Nm)
    # Saturated torques have a zero gradient.
    saturated = np.abs(tau) == SeaParams().torque_limit_Nm
    np.testing.assert_array_equal(ExtractGradient(tau_ad[saturated]), 0.0)


def test_autodiff_jacobian_matches_central_differences():
    """AutoDiff Jacobians of torque and update w.r.t. inputs and state match central FDs."""
    system, context = make()
    ad_system = system.ToScalarType[AutoDiffXd]()
    ref, js, x = operating_point(4)
    x = full_state(x, held=js[:N] + 0.01, count=2.0)
    tau_ad, update_ad = ad_evaluate(ad_system, ref, js, x)
    nz = 36 + NUM_STATES
    J_tau = ExtractGradient(tau_ad)
    J_update = np.array([np.zeros(nz) if u.derivatives().size == 0 else u.derivatives()
                         for u in update_ad])
    assert J_tau.shape == (12, nz) and J_update.shape == (NUM_STATES, nz)

    z0 = np.concatenate([ref, js, x])

    def f(z):
        context.SetDiscreteState(z[36:])
        tau, _, update = evaluate(system, context, z[:12], z[12:36])
        return tau, update

    h = 1e-6
    fd_tau = np.zeros((12, nz))
    fd_update = np.zeros((NUM_STATES, nz))
    for i in range(nz):
        dz = np.zeros(nz)
        dz[i] = h
        tp, up = f(z0 + dz)
        tm, um = f(z0 - dz)
        fd_tau[:, i] = (tp - tm) / (2 * h)
        fd_update[:, i] = (up - um) / (2 * h)
    assert np.all(np.abs(f(z0)[0]) < 0.8 * SeaParams().torque_limit_Nm)  # away from the limits
    np.testing.assert_allclose(J_tau, fd_tau, rtol=1e-6, atol=1e-6)
    np.testing.assert_allclose(J_update, fd_update, rtol=1e-6, atol=1e-6)
    # With finite references the held reference and the counter enter nothing (zero columns),
    # the held reference takes the incoming one and the counter has no derivatives (zero row).
    np.testing.assert_array_equal(J_tau[:, 36 + 12:], 0.0)
    np.testing.assert_array_equal(J_update[:, 36 + 12:], 0.0)
    np.testing.assert_array_equal(J_update[HELD, :12], np.eye(N))
    np.testing.assert_array_equal(J_update[HELD, 12:], 0.0)
    np.testing.assert_array_equal(J_update[COUNT], 0.0)
    # Structure: a stiff torque depends only on its own reference and link state.
    j = SI[0]
    expected = np.zeros(nz)
    expected[j] = SeaParams().stiff_kp_Nm_per_rad
    expected[12 + j] = -SeaParams().stiff_kp_Nm_per_rad
    expected[24 + j] = -SeaParams().stiff_kd_Nms_per_rad
    np.testing.assert_allclose(J_tau[j], expected, rtol=1e-12)


# ---------------------------------------------------------------------------------------------
# The hold of a non-finite reference.

def test_nonfinite_reference_holds_the_last_finite_one():
    """NaN / ±inf references: each joint holds its last finite reference, so the torques stay
    finite and within ±torque_limit_Nm and equal a twin block's driven with the held values;
    ``nonfinite_command_ticks`` counts the ticks with a non-finite entry (3 of 5, one per tick
    however many entries); a later finite reference is used again.
    """
    params = SeaParams()
    limit = params.torque_limit_Nm
    system, context = make(params)
    twin, twin_context = make(params)  # driven with the references the hold must use
    ref_a, js, x = operating_point(5)
    ref_a[SI[0]] += 1.0  # one stiff joint saturates (470 N·m/rad × 1 rad)
    for block, block_context in ((system, context), (twin, twin_context)):
        block.SetMotorState(block_context, motor_vector(x[:6]))
    bad = [0, 4, 9]
    ref_b = ref_a + 0.02
    ref_b[bad] = [np.nan, np.inf, -np.inf]
    used_b = ref_a + 0.02
    used_b[bad] = ref_a[bad]
    ref_c = ref_a - 0.03
    # (commanded, reference the hold must use, ticks counted after this one)
    sequence = [(ref_a, ref_a, 0), (np.full(N, np.nan), ref_a, 1), (ref_b, used_b, 2),
                (np.full(N, np.inf), used_b, 3), (ref_c, ref_c, 3)]
    updates = []
    for k, (commanded, used, _) in enumerate(sequence):
        tau, motor, update = evaluate(system, context, commanded, js)
        assert np.all(np.isfinite(tau)), (k, tau)
        assert np.all(np.abs(tau) <= limit), (k, tau)
        assert np.all(np.isfinite(motor)) and np.all(np.isfinite(update)), k
        tau_twin, motor_twin, update_twin = evaluate(twin, twin_context, used, js)
        np.testing.assert_array_equal(tau, tau_twin, err_msg=f"tick {k}")
        np.testing.assert_array_equal(motor, motor_twin, err_msg=f"tick {k}")
        np.testing.assert_array_equal(update[:12], update_twin[:12], err_msg=f"tick {k}")
        context.SetDiscreteState(update)
        twin_context.SetDiscreteState(update_twin)
        updates.append(update)
    assert np.abs(tau[SI[0]]) == limit  # the saturated joint, after the hold
    # The state: the held reference after each tick is the one used; the counter per tick.
    for k, (update, (_, used, count)) in enumerate(zip(updates, sequence)):
        np.testing.assert_array_equal(update[HELD], used, err_msg=f"tick {k}")
        assert update[COUNT] == count, k
    assert system.NonfiniteCommandTicks(context) == 3
    assert twin.NonfiniteCommandTicks(twin_context) == 0


def test_nonfinite_reference_from_the_start_holds_the_set_reference():
    """With NaN references from t = 0 (no finite one ever), a simulated block holds what
    SetHeldReference set: its torques are a twin's driven with that reference, and every tick is
    counted.
    """
    ref_held, js, x = operating_point(6)

    def simulate(reference):
        builder = DiagramBuilder()
        block = builder.AddSystem(SeriesElasticActuators(SeaParams(), PERIOD_S))
        for port, value in (("position_reference", reference), ("joint_state", js)):
            source = builder.AddSystem(ConstantVectorSource(value))
            builder.Connect(source.get_output_port(), block.GetInputPort(port))
        diagram = builder.Build()
        simulator = Simulator(diagram)
        block_context = block.GetMyMutableContextFromRoot(simulator.get_mutable_context())
        block.SetMotorState(block_context, motor_vector(x[:6]))
        block.SetHeldReference(block_context, ref_held)
        simulator.Initialize()
        simulator.AdvanceTo(10.5 * PERIOD_S)  # the updates at t = 0, 1, ..., 10 ms
        tau = block.GetOutputPort("joint_torque").Eval(block_context)
        return np.array(tau), block.NonfiniteCommandTicks(block_context), block_context

    tau, ticks, block_context = simulate(np.full(N, np.nan))
    tau_twin, ticks_twin, _ = simulate(ref_held)
    assert np.all(np.isfinite(tau)) and np.all(np.abs(tau) <= SeaParams().torque_limit_Nm)
    np.testing.assert_array_equal(tau, tau_twin)
    assert ticks == 11 and ticks_twin == 0
    np.testing.assert_array_equal(
        block_context.get_discrete_state_vector().CopyToVector()[HELD], ref_held)


def test_set_held_reference():
    """SetHeldReference stores 12 finite angles (motors and counter untouched) and refuses a
    wrong size or a non-finite entry.
    """
    system, context = make()
    system.SetMotorState(context, np.full(N, 0.1))
    held = np.linspace(-0.3, 0.3, N)
    system.SetHeldReference(context, held)
    x = context.get_discrete_state_vector().CopyToVector()
    np.testing.assert_array_equal(x[HELD], held)
    np.testing.assert_array_equal(x[:6], 0.1)
    assert x[COUNT] == 0.0
    with pytest.raises(ValueError, match="reference_rad"):
        system.SetHeldReference(context, np.zeros(11))
    with pytest.raises(ValueError, match="reference_rad"):
        system.SetHeldReference(context, np.where(np.arange(N) == 3, np.nan, 0.0))


def test_counter_is_flat_in_its_own_value():
    """The counter's next value does not move with a small perturbation of the count (1e-6 to
    1e-2): its finite-difference derivative is 0, so it adds no eigenvalue 1 to the loop.
    """
    system, context = make()
    ref, js, x = operating_point(7)
    for h in (1e-6, 1e-2):
        updates = []
        for count in (3.0 - h, 3.0 + h):
            context.SetDiscreteState(full_state(x, held=ref, count=count))
            updates.append(evaluate(system, context, ref, js)[2][COUNT])
        assert updates == [3.0, 3.0]
        for count in (3.0 - h, 3.0 + h):
            context.SetDiscreteState(full_state(x, held=ref, count=count))
            ref_nan = ref.copy()
            ref_nan[2] = np.nan
            assert evaluate(system, context, ref_nan, js)[2][COUNT] == 4.0


def test_autodiff_hold_and_counter_derivatives():
    """The AutoDiffXd block (ToAutoDiffXd) holds a non-finite reference as the float one does
    (same values), its torque follows the held entry instead, and the counter's next value
    carries no derivatives.
    """
    system, context = make()
    ad_system = system.ToAutoDiffXd()
    assert isinstance(ad_system, SeriesElasticActuators_[AutoDiffXd])
    ref, js, x = operating_point(8)
    held = js[:N] + 0.01
    x = full_state(x, held=held, count=5.0)
    j_stiff, j_compliant = SI[1], CI[2]
    ref[[j_stiff, j_compliant]] = [np.nan, -np.inf]
    context.SetDiscreteState(x)
    tau, motor, update = evaluate(system, context, ref, js)
    tau_ad, update_ad = ad_evaluate(ad_system, ref, js, x)
    np.testing.assert_allclose(ExtractValue(tau_ad).reshape(-1), tau, rtol=1e-14, atol=1e-12)
    np.testing.assert_allclose(ExtractValue(update_ad).reshape(-1), update, rtol=1e-14,
                               atol=1e-14)
    assert np.all(np.isfinite(tau)) and update[COUNT] == 6.0
    used = np.where(np.isfinite(ref), ref, held)
    np.testing.assert_array_equal(update[HELD], used)
    # The counter: a constant (no derivatives) though the count itself was seeded.
    assert not np.any(update_ad[COUNT].derivatives())
    # The held joints follow their held entry (column 36 + 12 + j), not the NaN input (column j).
    J_tau = ExtractGradient(tau_ad)
    assert np.all(np.isfinite(J_tau))
    p = SeaParams()
    assert J_tau[j_stiff, j_stiff] == 0.0
    assert J_tau[j_stiff, 48 + j_stiff] == pytest.approx(p.stiff_kp_Nm_per_rad, rel=1e-12)
    assert J_tau[j_compliant, j_compliant] == 0.0 and J_tau[j_compliant, 48 + j_compliant] > 0.0
    held_rows = np.array([u.derivatives() for u in update_ad[HELD]])
    for j in (j_stiff, j_compliant):
        expected = np.zeros(36 + NUM_STATES)
        expected[48 + j] = 1.0
        np.testing.assert_array_equal(held_rows[j], expected)


# ---------------------------------------------------------------------------------------------
# Wiring.

@pytest.mark.parametrize("port, size", [("position_reference", 11), ("joint_state", 12)])
def test_wrong_input_size_fails_at_connection(port, size):
    """Connecting a source of the wrong size to an input raises in DiagramBuilder.Connect."""
    builder = DiagramBuilder()
    system = builder.AddSystem(SeriesElasticActuators(SeaParams(), PERIOD_S))
    source = builder.AddSystem(ConstantVectorSource(np.zeros(size)))
    with pytest.raises(RuntimeError, match="[Mm]ismatched"):
        builder.Connect(source.get_output_port(), system.GetInputPort(port))
