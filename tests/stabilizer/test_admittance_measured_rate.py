"""Tests of the ``measured_rate`` discretization of coman_drake.stabilizer.admittance_controller.

Eq. 5 with q̂ from eq. 7 (torque and the reference applied over the last tick) and q̇ measured by
the kinematics (input ``com_measured``), low-pass filtered at ``rate_filter_hz``. The helpers
shared with tests/stabilizer/test_admittance_controller.py are in tests/stabilizer/admittance_helpers.py.
"""

import math

import numpy as np
import pytest
from admittance_helpers import (
    B_Y,
    I_PIVOT,
    KS_Y,
    L_COM,
    MGL,
    PORTS_IN,
    PORTS_OUT,
    AutoDiffAndCentralJacobians,
    ComFromAngles,
    Eq24,
    Eq25Literal,
    FixInputs,
    Flatten,
    G,
    Length,
    Mass,
    OperatingPoint,
    Outputs,
    ReducedLoopSpectrum,
    ReducedPendulum,
    Tick,
    WrenchesWithResultant,
)
from pydrake.autodiffutils import AutoDiffXd, ExtractValue

from coman_drake.stabilizer.admittance_controller import AdmittanceController, AdmittanceParams

WALK_PERIOD_S = 0.001  # the control period of the walking-block tests, s

BASE_STATE = ("theta_d_x", "theta_d_y", "tau_prev_x", "tau_prev_y", "q0_prev_x", "q0_prev_y")

#: The other forms of the law, as AdmittanceParams keyword arguments.
OTHER_FORMS = {
    "consistent": dict(discretization="consistent"),
    "paper": dict(discretization="paper"),
    "rigid": dict(elastic=False),
    "disabled": dict(enabled=False),
    # elastic=False and enabled=False ignore ``discretization``: no com_measured port either.
    "rigid_measured_rate": dict(elastic=False, discretization="measured_rate"),
    "disabled_measured_rate": dict(enabled=False, discretization="measured_rate"),
}


def Make(rate_filter_hz=0.0, period_s=0.001, **kwargs):
    params = AdmittanceParams(discretization="measured_rate", rate_filter_hz=rate_filter_hz,
                              **kwargs)
    return AdmittanceController(params, period_s)


class MeasuredRateLaw:
    """The measured-rate law, written independently of the block (vectorised over [x, y])."""

    def __init__(self, p: AdmittanceParams, T: float):
        self.Kd, self.Bd = np.array(p.desired_stiffness), np.array(p.desired_damping)
        self.Ks, self.B = np.array(p.physical_stiffness), np.array(p.physical_damping)
        self.mgl, self.T = Mass(p) * p.gravity_mps2 * Length(p), T
        fc = p.rate_filter_hz
        self.a = 1.0 - math.exp(-2.0 * math.pi * fc * T) if fc > 0 else 1.0
        self.memory = None  # (θ_d(i−1), q0(i−1), q_kin(i−1), q̇_f(i−1))

    def Step(self, q0, alpha, tau, q_kin):
        """One tick with the measured pendulum angles ``q_kin``; returns (θ_d, new state)."""
        q0, alpha, tau, q_kin = (np.asarray(v, dtype=float) for v in (q0, alpha, tau, q_kin))
        Kd, Bd, Ks, B, T = self.Kd, self.Bd, self.Ks, self.B, self.T
        if self.memory is None:  # first tick: memories = current inputs, q̇_f(i−1) = 0
            self.memory = (q0.copy(), q0.copy(), q_kin.copy(), np.zeros(2))
        theta_1, q0_1, q_kin_1, q_dot_1 = self.memory
        q_hat = theta_1 - tau / Ks  # (7)
        q_dot = q_dot_1 + self.a * ((q_kin - q_kin_1) / T - q_dot_1)  # first-order low-pass
        q0_dot = (q0 - q0_1) / T
        tau_g = self.mgl * np.sin(q_hat + alpha)  # (13)
        theta = Kd / Ks * q0 + (Ks - Kd) / Ks * q_hat + (Bd - B) / Ks * (q0_dot - q_dot) \
            - tau_g / Ks  # (5)
        self.memory = (theta, q0.copy(), q_kin.copy(), q_dot)
        return theta, np.concatenate([theta, tau, q0, q_kin, q_dot, [1.0]])


# --- (1) ports -----------------------------------------------------------------------------------

def test_ports_and_state_layout():
    """measured_rate has the 6 contract inputs then com_measured (3) and the qkin/qdot state."""
    system = Make()
    assert [(system.get_input_port(i).get_name(), system.get_input_port(i).size())
            for i in range(system.num_input_ports())] == list(PORTS_IN) + [("com_measured", 3)]
    assert [(system.get_output_port(i).get_name(), system.get_output_port(i).size())
            for i in range(system.num_output_ports())] == list(PORTS_OUT)
    assert system.state_names() == BASE_STATE + (
        "qkin_prev_x", "qkin_prev_y", "qdot_filt_x", "qdot_filt_y", "initialised")
    assert system.CreateDefaultContext().get_discrete_state_vector().size() == 11
    assert system.IsDifferenceEquationSystem() == (True, 0.001)


@pytest.mark.parametrize("form", list(OTHER_FORMS))
def test_other_forms_have_no_com_measured(form):
    """Every other form keeps exactly the 6 contract inputs (no com_measured, no qkin state)."""
    system = AdmittanceController(AdmittanceParams(**OTHER_FORMS[form]), 0.001)
    assert not system.HasInputPort("com_measured")
    assert [(system.get_input_port(i).get_name(), system.get_input_port(i).size())
            for i in range(system.num_input_ports())] == list(PORTS_IN)
    assert not any(name.startswith(("qkin", "qdot")) for name in system.state_names())


# --- (2) the law tick by tick --------------------------------------------------------------------

@pytest.mark.parametrize("rate_filter_hz", [0.0, 8.0])
def test_ticks_match_measured_rate_law(rate_filter_hz):
    """Seeded random sequence (first tick included): outputs and state equal the law by hand."""
    rng = np.random.default_rng(2016)
    system = Make(rate_filter_hz)
    p = system.params()
    Ks = np.array(p.physical_stiffness)
    reference = MeasuredRateLaw(p, system.period_s())
    context = system.CreateDefaultContext()
    # Garbage memories with the flag at 0: the first tick must ignore them.
    context.SetDiscreteState(np.concatenate([rng.uniform(-1, 1, 10), [0.0]]))
    q0, alpha = rng.uniform(-0.1, 0.1, 2), rng.uniform(-0.15, 0.15, 2)
    q, theta_applied = q0 + rng.uniform(-0.02, 0.02, 2), q0.copy()
    for _ in range(100):
        # Random walks for the equilibrium, slope and link angle; the torque is that of the
        # spring loaded by the reference applied over the last period (eq. 6) plus noise; the
        # kinematic angle is q plus noise, seen as a COM at a random height.
        q0 = q0 + 1e-4 * rng.standard_normal(2)
        alpha = alpha + 1e-4 * rng.standard_normal(2)
        q = q + 1e-4 * rng.standard_normal(2)
        tau_target = Ks * (theta_applied - q) + rng.uniform(-0.05, 0.05, 2)
        q_kin = q + 1e-5 * rng.standard_normal(2)
        com = ComFromAngles(q_kin, rng.uniform(0.3, 0.4))
        inputs = dict(q0=q0, alpha=alpha, com=com, **WrenchesWithResultant(rng, tau_target))
        FixInputs(system, context, **inputs)
        out, x = Tick(system, context)
        tau = Eq24(inputs["w_l"], inputs["w_r"], inputs["r_l"], inputs["r_r"])
        theta, state = reference.Step(q0, alpha, tau, q_kin)
        np.testing.assert_allclose(tau, tau_target, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(out["resultant_torque"], tau, rtol=1e-13, atol=1e-13)
        np.testing.assert_allclose(out["pendulum_angle"], theta, rtol=1e-11, atol=1e-12)
        np.testing.assert_allclose(out["com_position"], Eq25Literal(theta), atol=1e-12)
        np.testing.assert_allclose(x, state, rtol=1e-11, atol=1e-11)
        theta_applied = out["pendulum_angle"]
    assert np.all(np.abs(theta_applied) < 0.5)


# --- (3) the rate filter -------------------------------------------------------------------------

@pytest.mark.parametrize("rate_filter_hz", [0.0, 2.0, 8.0])
def test_filtered_rate_follows_ramp(rate_filter_hz):
    """On a COM angle ramp of rate ω the filtered rate after n ticks is ω·(1 − (1 − a)^n)."""
    T = 0.001
    system = Make(rate_filter_hz, T)
    names = system.state_names()
    idx = [names.index("qdot_filt_x"), names.index("qdot_filt_y")]
    a = 1.0 - math.exp(-2.0 * math.pi * rate_filter_hz * T) if rate_filter_hz > 0 else 1.0
    omega, start = np.array([-0.3, 0.2]), np.array([0.02, -0.01])
    context = system.CreateDefaultContext()
    n_ticks = 1000
    rates = np.empty((n_ticks, 2))
    for i in range(n_ticks):
        FixInputs(system, context, r_l=(0, 0, 0), r_r=(0, 0, 0),
                  com=ComFromAngles(start + omega * T * i, L_COM))
        _, x = Tick(system, context)
        rates[i] = x[idx]
    n = np.arange(n_ticks)  # tick 0 is the first one: no difference yet, q̇ = 0
    expected = omega * (1.0 - (1.0 - a) ** n)[:, None]
    np.testing.assert_allclose(rates, expected, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(rates[-1], omega, rtol=1e-5)  # (1 − a)^999 < 4e-6 at 2 Hz


# --- (4) steady state: eq. 4 ---------------------------------------------------------------------

def test_steady_state_satisfies_eq4():
    """Constant inputs: the law settles where τ_g + K_s(θ_d − q) = K_d(q0 − q), q = θ_d − τ/K_s."""
    p = AdmittanceParams(discretization="measured_rate", rate_filter_hz=8.0)
    system = AdmittanceController(p, 0.001)
    context = system.CreateDefaultContext()
    q0, alpha, tau = np.array([0.02, -0.04]), np.array([-0.01, 0.05]), np.array([-8.0, 3.0])
    Kd, Ks = np.array(p.desired_stiffness), np.array(p.physical_stiffness)
    mgl = Mass(p) * G * Length(p)
    # Fixed point of eq. 5 with q̇ = q̇0 = 0: K_d θ = K_d q0 + (K_d − K_s)/K_s τ − τ_g (Newton).
    theta = q0.copy()
    for _ in range(50):
        r = Kd * theta - Kd * q0 - (Kd - Ks) / Ks * tau + mgl * np.sin(theta - tau / Ks + alpha)
        theta = theta - r / (Kd + mgl * np.cos(theta - tau / Ks + alpha))
    q = theta - tau / Ks
    com = ComFromAngles(q, L_COM)  # the kinematics sees the link where eq. 7 puts it
    FixInputs(system, context, q0=q0, alpha=alpha, w_l=(*tau, 0, 0, 0, 0), r_l=(0, 0, 0),
              r_r=(0, 0, 0), com=com)
    # Without a q̂̇ term the open-loop map is a contraction (≈ 0.92 per tick about x, 0.25 about
    # y): iterating from the first tick converges to the fixed point.
    for _ in range(1000):
        out, x = Tick(system, context)
    np.testing.assert_allclose(out["pendulum_angle"], theta, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(x, np.concatenate([theta, tau, q0, q, [0.0, 0.0], [1.0]]),
                               rtol=1e-12, atol=1e-12)
    tau_g = mgl * np.sin(q + alpha)
    np.testing.assert_allclose(tau_g + Ks * (theta - q), Kd * (q0 - q), rtol=1e-10)


# --- (5) AutoDiff --------------------------------------------------------------------------------

@pytest.mark.parametrize("initialised", [True, False])
@pytest.mark.parametrize("rate_filter_hz", [0.0, 8.0])
def test_autodiff_same_values(rate_filter_hz, initialised):
    """ToScalarType[AutoDiffXd]() gives the same update and outputs as the float block."""
    system = Make(rate_filter_hz)
    context = OperatingPoint(system, 7, initialised)
    ad = system.ToScalarType[AutoDiffXd]()
    assert ad.HasInputPort("com_measured") and ad.params() == system.params()
    ad_context = ad.CreateDefaultContext()
    ad_context.SetTimeStateAndParametersFrom(context)
    ad.FixInputPortsFrom(system, context, ad_context)
    np.testing.assert_allclose(ExtractValue(Outputs(ad, ad_context)).ravel(),
                               Outputs(system, context), rtol=1e-14, atol=1e-15)


@pytest.mark.parametrize("initialised", [True, False])
@pytest.mark.parametrize("rate_filter_hz", [0.0, 8.0])
def test_jacobian_matches_finite_differences(rate_filter_hz, initialised):
    """AutoDiff Jacobian of the update and outputs w.r.t. state and all inputs = central FD."""
    system = Make(rate_filter_hz)
    context = OperatingPoint(system, 11, initialised)
    J, J_fd = AutoDiffAndCentralJacobians(system, context)
    np.testing.assert_allclose(J, J_fd, rtol=1e-6, atol=1e-6 * np.max(np.abs(J)))
    # com_measured (the last 3 inputs) reaches θ_d: ∂θ_d,y/∂c_x = −(B_d − B)/K_s · a/(T c_z)
    a = 1.0 - math.exp(-2.0 * math.pi * rate_filter_hz * 0.001) if rate_filter_hz > 0 else 1.0
    if initialised:
        c = Flatten(system, context)[-3:]
        dqkin_dcx = c[2] / (c[0] ** 2 + c[2] ** 2)
        assert J[1, -3] == pytest.approx(-(50.0 - 3.5) / 217.0 * a / 0.001 * dqkin_dcx,
                                         rel=1e-12)
    else:
        np.testing.assert_array_equal(J[:2, -3:], 0.0)  # first tick: no difference, no rate


# --- (6) the reduced 1-DOF model of Fig. 2 with a servo lag ----------------------------------------

def MakeReducedModelBlock(rate_filter_hz, T):
    """The measured-rate block with the Fig. 2 parameters about y (the defaults) checked."""
    system = Make(rate_filter_hz, T)
    p = system.params()
    assert (p.desired_stiffness[1], p.desired_damping[1]) == (110.0, 50.0)
    assert (p.physical_stiffness[1], p.physical_damping[1]) == (KS_Y, B_Y)
    assert Mass(p) * p.gravity_mps2 * Length(p) == pytest.approx(MGL, rel=1e-15)
    return system


def SimulateReduced(rate_filter_hz, servo_lag_s, duration_s, q_init, T=0.001):
    """Closes the block around the reduced pendulum (y axis; x axis unloaded); returns q(t)."""
    system = MakeReducedModelBlock(rate_filter_hz, T)
    context = system.CreateDefaultContext()
    FixInputs(system, context, r_l=(0, 0, 0), r_r=(0, 0, 0))
    wrench_l, com_measured = system.GetInputPort("wrench_l"), system.GetInputPort("com_measured")
    plant = ReducedPendulum(q=q_init, servo_lag_s=servo_lag_s)
    q = np.empty(int(round(duration_s / T)))
    for i in range(q.size):
        wrench_l.FixValue(context, np.array([0.0, plant.Torque(), 0, 0, 0, 0]))
        com_measured.FixValue(context, plant.Com())
        x = system.EvalUniquePeriodicDiscreteUpdate(context).get_vector().CopyToVector()
        context.SetDiscreteState(x)
        plant.Advance(x[1], 0.0, T)
        q[i] = plant.q
        if not abs(plant.q) < 1.0:
            q[i:] = np.nan
            break
    return q


def ClosedLoopSpectrum(rate_filter_hz, servo_lag_s, T=0.001, h=1e-7):
    """Eigenvalues of the linearised one-tick map (pendulum + block, y axis), by central FD."""
    return ReducedLoopSpectrum(MakeReducedModelBlock(rate_filter_hz, T),
                               ("theta_d_y", "qkin_prev_y", "qdot_filt_y"), servo_lag_s, T, h)


# Measured spectral radii (T = 1 ms): 0.99746 / 0.99747 / 0.99751 for lags 0 / 1 / 5 ms without the
# filter, 0.99761 / 0.99762 / 0.99765 at 8 Hz; the consistent form gives 0.9975 / 80.4 / 176.4.
@pytest.mark.parametrize("rate_filter_hz", [0.0, 8.0])
@pytest.mark.parametrize("servo_lag_s", [0.0, 0.001, 0.005])
def test_reduced_model_with_servo_lag_is_stable(servo_lag_s, rate_filter_hz):
    """Fig. 2 model with 0-5 ms servo lag: ρ < 1, slow mode ≈ eq. 3's, release settles in 3 s."""
    T = 0.001
    eigenvalues = ClosedLoopSpectrum(rate_filter_hz, servo_lag_s, T)
    lead = eigenvalues[np.argmax(np.abs(eigenvalues))]
    assert np.abs(lead) < 1.0
    # The leading mode is the designed spring-damper's slow pole, I s² + B_d s + K_d = 0
    # (−2.55 rad/s), not a servo or filter mode.
    slow = np.log(lead) / T
    assert abs(slow.imag) < 1e-9
    assert slow.real == pytest.approx(np.roots([I_PIVOT, 50.0, 110.0]).real.max(), rel=0.1)
    q_release = 0.1
    q = SimulateReduced(rate_filter_hz, servo_lag_s, 3.0, q_release)
    assert np.all(np.isfinite(q))
    assert np.all(np.abs(q) <= q_release + 1e-9)
    assert np.all(np.abs(q[-500:]) < 0.02 * q_release)  # inside the 2 % band from 2.5 s on


# --- (7) parameters ------------------------------------------------------------------------------

@pytest.mark.parametrize("value", [-1.0, -1e-9, float("nan"), float("inf"), "8Hz", True])
def test_bad_rate_filter_hz_raises(value):
    """A negative, non-finite or non-numeric rate_filter_hz raises ValueError naming it."""
    with pytest.raises(ValueError, match="rate_filter_hz"):
        AdmittanceParams(discretization="measured_rate", rate_filter_hz=value)


def test_rate_filter_hz_validated_again_by_the_controller():
    """rate_filter_hz changed after construction (as yaml_load_typed does) is caught by the block."""
    params = AdmittanceParams(discretization="measured_rate")
    params.rate_filter_hz = float("nan")
    with pytest.raises(ValueError, match="rate_filter_hz"):
        AdmittanceController(params, 0.001)


# --- the walking law (the measured form with the walking gains); every expected value is
# recomputed here from the stated equations, not read from the blocks.

def _Measured(**kwargs):
    params = AdmittanceParams(discretization="measured", rate_filter_hz=5.0,
                              desired_stiffness=[800.0, 110.0], desired_damping=[400.0, 80.0],
                              **kwargs)
    return AdmittanceController(params, WALK_PERIOD_S)


def test_equilibrium_rate_goes_through_the_rate_filter():
    """A step Δ of q0: the raw law kicks θ_d by (B_d − B)/K_s·Δ/T; filtered, by a·Δ/T."""
    delta = math.radians(1.0)
    results = {}
    for flag in (False, True):
        block = _Measured(filter_equilibrium_rate=flag)
        context = block.CreateDefaultContext()
        com = ComFromAngles([0.0, 0.0], L_COM)
        FixInputs(block, context, q0=(0.0, 0.0), com=com)
        Tick(block, context)
        FixInputs(block, context, q0=(0.0, delta), com=com)
        out, _ = Tick(block, context)
        results[flag] = out["pendulum_angle"][1]
        if flag:
            assert block.state_names()[-3:] == ("q0dot_filt_x", "q0dot_filt_y", "initialised")
    p = AdmittanceParams()
    Kd, Bd, Ks, B = 110.0, 80.0, p.physical_stiffness[1], p.physical_damping[1]
    a = 1.0 - math.exp(-2.0 * math.pi * 5.0 * WALK_PERIOD_S)
    static = Kd / Ks * delta  # q = 0, α = 0: τ_g = 0
    assert results[False] == pytest.approx(static + (Bd - B) / Ks * delta / WALK_PERIOD_S, rel=1e-9)
    assert results[True] == pytest.approx(static + (Bd - B) / Ks * a * delta / WALK_PERIOD_S,
                                          rel=1e-9)


@pytest.mark.parametrize("discretization", ["measured", "measured_rate", "consistent", "paper"])
def test_a_nan_measurement_is_held_not_propagated(discretization):
    """An F/T dropout (NaN wrench) or NaN COM (encoder dropout) is data (DESIGN.md §7): the law
    uses the last tick's torque and COM angle, so θ_d and the state stay finite and, with the
    measurement back, the block goes on as if the NaN ticks had repeated the last reading.
    """
    params = AdmittanceParams(discretization=discretization, rate_filter_hz=5.0)
    system = AdmittanceController(params, 0.001)
    held, reference = system.CreateDefaultContext(), system.CreateDefaultContext()
    measured = system.HasInputPort("com_measured")
    w_l = (1.5, -2.0, 0.0, 0.0, 0.0, 80.0)
    com = ComFromAngles((0.01, -0.02), L_COM) if measured else None
    for context in (held, reference):
        FixInputs(system, context, q0=(0.01, -0.02), w_l=w_l, com=com)
        Tick(system, context)
    nan6 = (math.nan,) * 6
    FixInputs(system, held, q0=(0.01, -0.02), w_l=nan6, w_r=nan6,
              com=(math.nan,) * 3 if measured else None)
    for _ in range(3):  # held: NaN inputs; reference: the last reading repeated
        out, x = Tick(system, held)
        out_ref, x_ref = Tick(system, reference)
        assert np.all(np.isfinite(x)) and np.all(np.isfinite(out["com_position"]))
        np.testing.assert_allclose(out["pendulum_angle"], out_ref["pendulum_angle"], atol=1e-15)
        np.testing.assert_allclose(x, x_ref, atol=1e-12)
