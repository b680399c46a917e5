"""Tests of coman_drake.stabilizer.admittance_controller (paper eqs. 4, 5, 7, 10-13, 24, 25; DESIGN.md §3)."""

import dataclasses
import math

import numpy as np
import pytest
from admittance_helpers import (
    I_PIVOT,
    L_COM,
    M_MODEL,
    PORTS_IN,
    PORTS_OUT,
    AutoDiffAndCentralJacobians,
    Eq24,
    Eq25Literal,
    FixInputs,
    G,
    Length,
    Mass,
    OperatingPoint,
    Outputs,
    RandomInputs,
    ReducedLoopSpectrum,
    ReducedPendulum,
    Tick,
    WrenchesWithResultant,
)
from pydrake.autodiffutils import AutoDiffXd, ExtractGradient, ExtractValue, InitializeAutoDiff
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from coman_drake.stabilizer.admittance_controller import (
    AdmittanceController,
    AdmittanceController_,
    AdmittanceParams,
)

#: The four variants of the law, as AdmittanceParams keyword arguments.
VARIANTS = {
    "consistent": dict(discretization="consistent"),
    "paper": dict(discretization="paper"),
    "rigid": dict(elastic=False),
    "disabled": dict(enabled=False),
}


def Make(variant="consistent", period_s=0.001, **kwargs):
    params = AdmittanceParams(**{**VARIANTS[variant], **kwargs})
    return AdmittanceController(params, period_s)


def TorqueWrench(tau_xy):
    """A left-foot wrench whose eq. 24 resultant (sensor at the origin) is ``tau_xy``."""
    return (tau_xy[0], tau_xy[1], 0.0, 0.0, 0.0, 0.0)


class ReferenceLaw:
    """The paper's equations, written independently of the block (vectorised over [x, y])."""

    def __init__(self, p: AdmittanceParams, T: float):
        self.Kd, self.Bd = np.array(p.desired_stiffness), np.array(p.desired_damping)
        self.Ks, self.B = np.array(p.physical_stiffness), np.array(p.physical_damping)
        self.mgl, self.T, self.p = Mass(p) * p.gravity_mps2 * Length(p), T, p
        self.memory = None  # (θ_d(i−1), τ(i−1), q0(i−1), q̂(i−1))

    def Step(self, q0, alpha, tau, theta_applied=None):
        """One tick; ``theta_applied`` (optional) is θ_d(i−1) as actually applied.

        Passing the block's own previous output keeps the comparison from amplifying rounding
        differences: the consistent law, fed torques that do not answer its own reference, has
        an open-loop mode of −(B_d − B)/(K_s T) ≈ −214 per tick.
        """
        q0, alpha, tau = (np.asarray(v, dtype=float) for v in (q0, alpha, tau))
        Kd, Bd, Ks, B, T = self.Kd, self.Bd, self.Ks, self.B, self.T
        if self.memory is None:  # DESIGN.md §3: memories = current inputs, θ_d = q0
            self.memory = (q0.copy(), tau.copy(), q0.copy(), q0 - tau / Ks)
        elif theta_applied is not None:
            self.memory = (np.asarray(theta_applied, dtype=float),) + self.memory[1:]
        theta_1, tau_1, q0_1, qhat_1 = self.memory
        q0_dot = (q0 - q0_1) / T
        p = self.p
        if not p.enabled:
            theta = q0.copy()
            qhat = qhat_1
        elif not p.elastic:
            A = Kd * q0 + (Bd - B) * q0_dot - tau - self.mgl * np.sin(theta_1 + alpha)  # (12)
            theta = T / (Kd * T + Bd - B) * A + (Bd - B) / (Kd * T + Bd - B) * theta_1  # (10)
            qhat = qhat_1
        elif p.discretization == "paper":
            tau_g = self.mgl * np.sin(theta_1 - tau / Ks + alpha)  # (13)
            A = (Kd * q0 + (Bd - B) * q0_dot + (Kd - Ks) / Ks * tau
                 + (Bd - B) / Ks * (tau - tau_1) / T - tau_g)  # (11)
            theta = T / (Kd * T + Bd - B) * A + (Bd - B) / (Kd * T + Bd - B) * theta_1  # (10)
            qhat = qhat_1
        else:
            qhat = theta_1 - tau / Ks  # (7)
            q_dot = (qhat - qhat_1) / T
            tau_g = self.mgl * np.sin(qhat + alpha)  # (13)
            theta = Kd / Ks * q0 + (Ks - Kd) / Ks * qhat + (Bd - B) / Ks * (q0_dot - q_dot) \
                - tau_g / Ks  # (5)
        self.memory = (theta, tau.copy(), q0.copy(), qhat)
        return theta


# --- structure ---------------------------------------------------------------------------------

@pytest.mark.parametrize("variant", list(VARIANTS))
@pytest.mark.parametrize("period_s", [0.001, 0.002])
def test_is_difference_equation(variant, period_s):
    """Every variant is a difference equation at the control period."""
    system = Make(variant, period_s)
    assert system.IsDifferenceEquationSystem() == (True, period_s)


@pytest.mark.parametrize("variant", list(VARIANTS))
def test_ports_and_state_layout(variant):
    """Port names, sizes and order, and the state layout, follow DESIGN.md §3."""
    system = Make(variant)
    assert [(system.get_input_port(i).get_name(), system.get_input_port(i).size())
            for i in range(system.num_input_ports())] == list(PORTS_IN)
    assert [(system.get_output_port(i).get_name(), system.get_output_port(i).size())
            for i in range(system.num_output_ports())] == list(PORTS_OUT)
    names = system.state_names()
    assert names[:6] == ("theta_d_x", "theta_d_y", "tau_prev_x", "tau_prev_y", "q0_prev_x",
                         "q0_prev_y")
    assert names[-1] == "initialised"
    assert ("qhat_prev_x" in names) == (variant == "consistent")
    assert system.num_discrete_state_groups() == 1
    assert system.CreateDefaultContext().get_discrete_state_vector().size() == len(names)


def test_wrong_input_size_fails_at_connection():
    """Connecting a 3-vector to the 2-vector equilibrium port fails in DiagramBuilder.Connect."""
    builder = DiagramBuilder()
    system = builder.AddSystem(Make())
    source = builder.AddSystem(ConstantVectorSource(np.zeros(3)))
    with pytest.raises(RuntimeError, match="size"):
        builder.Connect(source.get_output_port(), system.GetInputPort("equilibrium"))


# --- parameters --------------------------------------------------------------------------------

@pytest.mark.parametrize("field, value", [
    ("desired_stiffness", [0.0, 110.0]),
    ("desired_stiffness", [225.0, -1.0]),
    ("desired_stiffness", [225.0, 110.0, 1.0]),
    ("desired_damping", [-1.0, 50.0]),
    ("desired_damping", [135.0]),
    ("physical_stiffness", [2822.0, 0.0]),
    ("physical_stiffness", [float("nan"), 217.0]),
    ("physical_damping", [47.0, -0.1]),
    ("mass_kg", 0.0),
    ("mass_kg", -15.0),
    ("length_m", 0.0),
    ("length_m", float("inf")),
    ("gravity_mps2", -9.81),
    ("elastic", "yes"),
    ("enabled", 1),
    ("discretization", "euler"),
])
def test_bad_params_raise_naming_the_field(field, value):
    """Out-of-range or malformed parameters raise ValueError naming the field."""
    with pytest.raises(ValueError, match=field):
        AdmittanceParams(**{field: value})


def test_params_are_validated_again_by_the_controller():
    """A field changed after construction (as yaml_load_typed does) is caught by the block."""
    params = AdmittanceParams()
    params.length_m = -0.35
    with pytest.raises(ValueError, match="length_m"):
        AdmittanceController(params, 0.001)


@pytest.mark.parametrize("variant", ["paper", "rigid"])
def test_eq10_singular_denominator_raises(variant):
    """Eq. 10 needs K_d T + B_d − B > 0; otherwise the block refuses, naming desired_damping."""
    with pytest.raises(ValueError, match="desired_damping"):
        Make(variant, desired_damping=[135.0, 3.5 - 0.11])
    Make("consistent", desired_damping=[135.0, 3.5 - 0.11])  # eq. 5 has no such division


@pytest.mark.parametrize("period_s", [0.0, -0.001, float("nan"), "1ms"])
def test_bad_period_raises(period_s):
    """A non-positive or non-numeric period raises ValueError naming period_s."""
    with pytest.raises(ValueError, match="period_s"):
        AdmittanceController(AdmittanceParams(), period_s)


def test_defaults():
    """Defaults are the paper's standing gains, Fig. 3 and the lower-body model; the pendulum
    length is the model's standing COM height (0.3497 m) unless set.
    """
    p = AdmittanceParams()
    assert (p.desired_stiffness, p.desired_damping) == ([225.0, 110.0], [135.0, 50.0])
    assert (p.physical_stiffness, p.physical_damping) == ([2822.0, 217.0], [47.0, 3.5])
    assert (p.mass_kg, p.length_m, p.gravity_mps2) == (None, None, 9.81)
    assert Mass(p) == pytest.approx(15.9477648, abs=1e-7)  # the lower body's own mass
    assert AdmittanceController(p, 0.001).length_m() == pytest.approx(0.34970164, abs=1e-8)
    assert AdmittanceController(AdmittanceParams(length_m=0.3), 0.001).length_m() == 0.3
    assert (p.elastic, p.enabled, p.discretization) == (True, True, "consistent")


# --- eqs. 24 and 25, signs ---------------------------------------------------------------------

def test_resultant_torque_hand_cross_product():
    """Eq. 24 on hand-worked numbers: τ = τ_l + τ_r + r_l × f_l + r_r × f_r, x and y only."""
    system = Make()
    context = system.CreateDefaultContext()
    FixInputs(system, context, w_l=(1.0, 2.0, 3.0, 4.0, 5.0, 80.0),
              w_r=(-0.5, 0.3, 0.0, -2.0, 1.0, 60.0),
              r_l=(0.01, 0.07, -0.065), r_r=(0.02, -0.07, -0.065))
    # left: (0.07·80 + 0.065·5, −0.065·4 − 0.01·80) + (1, 2) = (6.925, 0.94)
    # right: (−0.07·60 + 0.065·1, 0.065·2 − 0.02·60) + (−0.5, 0.3) = (−4.635, −0.77)
    tau = system.GetOutputPort("resultant_torque").Eval(context)
    np.testing.assert_allclose(tau, [2.29, 0.17], atol=1e-12)
    np.testing.assert_allclose(tau, Eq24((1.0, 2.0, 3.0, 4.0, 5.0, 80.0),
                                         (-0.5, 0.3, 0.0, -2.0, 1.0, 60.0),
                                         (0.01, 0.07, -0.065), (0.02, -0.07, -0.065)),
                               atol=1e-12)


def test_sign_forward_lean_gives_negative_torque_and_forward_q():
    """COP 5 cm ahead (COM leaning forward, q_y > 0) gives τ_y = −0.05 m g < 0 and q̂_y > θ_d."""
    p = AdmittanceParams()
    system = Make()
    context = system.CreateDefaultContext()
    F = 0.5 * Mass(p) * G  # each foot carries half the weight, at a COP 5 cm ahead
    r_l, r_r = np.array([0.0, 0.0725, -0.065]), np.array([0.0, -0.0725, -0.065])
    wrenches = []
    for r in (r_l, r_r):
        p_cop = np.array([0.05, r[1], 0.0])
        f = np.array([0.0, 0.0, F])
        wrenches.append(np.concatenate([np.cross(p_cop - r, f), f]))  # moment about the sensor
    FixInputs(system, context, w_l=wrenches[0], w_r=wrenches[1], r_l=r_l, r_r=r_r)
    out, x = Tick(system, context)
    np.testing.assert_allclose(out["resultant_torque"], [0.0, -0.05 * Mass(p) * G],
                               atol=1e-12)
    qhat_y = x[system.state_names().index("qhat_prev_y")]
    assert qhat_y > 0.0  # q = θ_d − τ/K_s with θ_d(i−1) = q0 = 0: the link leans forward
    # and forward lean maps to +x, lateral +θ_x to −y (eq. 25)
    disabled = Make("disabled")
    disabled_context = disabled.CreateDefaultContext()
    FixInputs(disabled, disabled_context, q0=(0.1, 0.2))
    p_com = disabled.GetOutputPort("com_position").Eval(disabled_context)
    assert p_com[0] > 0 and p_com[1] < 0 and p_com[2] > 0


def test_com_position_matches_literal_eq25():
    """The COM reference equals eq. 25 in its literal atan2/cos form, for random θ_d."""
    rng = np.random.default_rng(25)
    system = Make("disabled")  # θ_d = q0: drive θ_d directly
    context = system.CreateDefaultContext()
    for theta in [np.zeros(2), *rng.uniform(-0.6, 0.6, (20, 2))]:
        FixInputs(system, context, q0=theta)
        np.testing.assert_allclose(system.GetOutputPort("com_position").Eval(context),
                                   Eq25Literal(theta, L_COM), rtol=0, atol=1e-15)


@pytest.mark.parametrize("variant", ["consistent", "paper", "rigid"])
def test_com_position_follows_pendulum_angle(variant):
    """In every variant the com_position output is eq. 25 of the pendulum_angle output."""
    rng = np.random.default_rng(5)
    system = Make(variant)
    context = system.CreateDefaultContext()
    for _ in range(5):
        FixInputs(system, context, **RandomInputs(rng))
        out, _ = Tick(system, context)
        np.testing.assert_allclose(out["com_position"], Eq25Literal(out["pendulum_angle"], L_COM),
                                   atol=1e-14)


# --- the law tick by tick ----------------------------------------------------------------------

@pytest.mark.parametrize("variant", list(VARIANTS) + ["rigid_paper"])
def test_ticks_match_paper_equations(variant):
    """Seeded random sequences: each tick's outputs equal eqs. 5, 7, 10-13, 24, 25 by hand."""
    rng = np.random.default_rng(2016)
    kwargs = dict(elastic=False, discretization="paper") if variant == "rigid_paper" else {}
    system = Make("rigid" if variant == "rigid_paper" else variant, **kwargs)
    p = system.params()
    Ks = np.array(p.physical_stiffness)
    reference = ReferenceLaw(p, system.period_s())
    context = system.CreateDefaultContext()
    q0, alpha = rng.uniform(-0.1, 0.1, 2), rng.uniform(-0.15, 0.15, 2)
    q, theta_applied, first = q0 + rng.uniform(-0.02, 0.02, 2), q0.copy(), True
    for _ in range(40):
        # Smoothly varying equilibrium, slope and link angle; the torque is that of a spring
        # loaded by the reference applied over the last period (eq. 6) plus a little noise, so
        # the law stays bounded (the consistent form maps torque noise to θ_d at ~1 rad/(N·m)).
        q0 = q0 + 1e-4 * rng.standard_normal(2)
        alpha = alpha + 1e-4 * rng.standard_normal(2)
        q = q + 1e-4 * rng.standard_normal(2)
        tau_target = Ks * (theta_applied - q) + rng.uniform(-0.01, 0.01, 2)
        inputs = dict(q0=q0, alpha=alpha, **WrenchesWithResultant(rng, tau_target))
        FixInputs(system, context, **inputs)
        out, _ = Tick(system, context)
        tau = Eq24(inputs["w_l"], inputs["w_r"], inputs["r_l"], inputs["r_r"])
        theta = reference.Step(q0, alpha, tau, None if first else theta_applied)
        first = False
        np.testing.assert_allclose(tau, tau_target, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(out["resultant_torque"], tau, rtol=1e-13, atol=1e-13)
        np.testing.assert_allclose(out["pendulum_angle"], theta, rtol=1e-11, atol=1e-13)
        np.testing.assert_allclose(out["com_position"], Eq25Literal(theta, L_COM), atol=1e-13)
        if variant == "disabled":
            np.testing.assert_array_equal(out["pendulum_angle"], q0)
        theta_applied = out["pendulum_angle"]
    assert np.all(np.abs(theta_applied) < 0.5)


def test_consistent_hand_worked_ticks():
    """Consistent form, sagittal axis, two hand-worked ticks (eq. 7, 13, 5)."""
    system = Make("consistent")
    context = system.CreateDefaultContext()
    mgl = M_MODEL * 9.81 * L_COM  # m: the lower body's own mass
    FixInputs(system, context, w_l=TorqueWrench((0.0, 0.0)), r_l=(0, 0, 0), r_r=(0, 0, 0))
    out, _ = Tick(system, context)
    assert out["pendulum_angle"][1] == 0.0  # τ = 0, q0 = α = 0: θ_d = q0
    FixInputs(system, context, w_l=TorqueWrench((0.0, -2.17)), r_l=(0, 0, 0), r_r=(0, 0, 0))
    out, _ = Tick(system, context)
    # q̂ = 0 − (−2.17)/217 = 0.01; q̂̇ = (0.01 − 0)/0.001 = 10; τ_g = mgl sin(0.01)
    expected = 107.0 / 217.0 * 0.01 + 46.5 / 217.0 * (0.0 - 10.0) - mgl * math.sin(0.01) / 217.0
    assert out["pendulum_angle"][1] == pytest.approx(expected, rel=1e-12)
    assert out["pendulum_angle"][1] == pytest.approx(-2.14045, abs=1e-5)


def test_paper_hand_worked_tick():
    """Paper form, sagittal axis: one hand-worked tick after a zero-torque first tick."""
    system = Make("paper")
    context = system.CreateDefaultContext()
    mgl = M_MODEL * 9.81 * L_COM  # m: the lower body's own mass
    FixInputs(system, context, r_l=(0, 0, 0), r_r=(0, 0, 0))
    Tick(system, context)
    FixInputs(system, context, q0=(0.0, 0.02), w_l=TorqueWrench((0.0, -2.17)), r_l=(0, 0, 0),
              r_r=(0, 0, 0))
    out, _ = Tick(system, context)
    # q̇0 = 20, τ̇ = −2170, τ_g = mgl sin(0 + 0.01 + 0); den = 0.11 + 46.5 = 46.61; θ_d(i−1) = 0
    A = 110 * 0.02 + 46.5 * 20 + (110 - 217) / 217 * (-2.17) + 46.5 / 217 * (-2170) \
        - mgl * math.sin(0.01)
    assert out["pendulum_angle"][1] == pytest.approx(0.001 / 46.61 * A, rel=1e-12)


# --- initialisation ----------------------------------------------------------------------------

@pytest.mark.parametrize("variant", list(VARIANTS))
def test_first_tick_has_no_startup_kick(variant):
    """First tick: memories = current inputs (all differences zero); the stated θ_d results."""
    p = AdmittanceParams(**VARIANTS[variant])
    system = AdmittanceController(p, 0.001)
    context = system.CreateDefaultContext()
    assert context.get_discrete_state_vector().CopyToVector()[-1] == 0.0
    q0, alpha, tau = np.array([0.03, -0.05]), np.array([0.01, 0.04]), np.array([-4.0, 6.0])
    FixInputs(system, context, q0=q0, alpha=alpha, w_l=TorqueWrench(tau), r_l=(0, 0, 0),
              r_r=(0, 0, 0))
    out, x = Tick(system, context)
    Kd, Bd = np.array(p.desired_stiffness), np.array(p.desired_damping)
    Ks, B = np.array(p.physical_stiffness), np.array(p.physical_damping)
    mgl, T = Mass(p) * G * Length(p), 0.001
    if variant == "consistent":  # θ_d = q0 − (K_s − K_d)τ/K_s² − τ_g/K_s
        expected = q0 - (Ks - Kd) * tau / Ks ** 2 - mgl * np.sin(q0 - tau / Ks + alpha) / Ks
    elif variant == "paper":  # eq. 10 with θ_d(i−1) = q0 and τ̇ = q̇0 = 0
        A = Kd * q0 + (Kd - Ks) / Ks * tau - mgl * np.sin(q0 - tau / Ks + alpha)
        expected = (T * A + (Bd - B) * q0) / (Kd * T + Bd - B)
    elif variant == "rigid":
        A = Kd * q0 - tau - mgl * np.sin(q0 + alpha)
        expected = (T * A + (Bd - B) * q0) / (Kd * T + Bd - B)
    else:
        expected = q0
    np.testing.assert_allclose(out["pendulum_angle"], expected, rtol=1e-12)
    # no derivative kick: θ_d stays within the static correction (a zero τ(i−1) memory would
    # give τ̇ = τ/T = 6000 N·m/s and move θ_d by radians)
    assert np.all(np.abs(out["pendulum_angle"] - q0) < 0.1)
    names = system.state_names()
    np.testing.assert_array_equal(x[[names.index("tau_prev_x"), names.index("tau_prev_y")]], tau)
    np.testing.assert_array_equal(x[[names.index("q0_prev_x"), names.index("q0_prev_y")]], q0)
    assert x[names.index("initialised")] == 1.0


@pytest.mark.parametrize("variant", list(VARIANTS))
def test_first_tick_at_rest_gives_equilibrium(variant):
    """With τ = 0 and q0 + α = 0 (unloaded, upright on the slope) the first tick is θ_d = q0."""
    system = Make(variant)
    context = system.CreateDefaultContext()
    FixInputs(system, context, q0=(0.05, -0.08), alpha=(-0.05, 0.08))
    out, _ = Tick(system, context)
    np.testing.assert_allclose(out["pendulum_angle"], [0.05, -0.08], rtol=1e-14, atol=1e-16)


# --- steady state: eq. 4 -----------------------------------------------------------------------

def FixedPoint(p, variant, q0, alpha, tau):
    """Solves the per-axis fixed point θ* of the law with constant inputs (Newton)."""
    Kd, Ks = np.array(p.desired_stiffness), np.array(p.physical_stiffness)
    mgl = Mass(p) * p.gravity_mps2 * Length(p)
    shift = np.zeros(2) if variant == "rigid" else tau / Ks  # q = θ − shift

    def residual(th):  # K_d θ = K_d q0 + (K_d − K_s)/K_s τ − τ_g  (eq. 5 and eq. 10 alike)
        extra = -tau if variant == "rigid" else (Kd - Ks) / Ks * tau
        return Kd * th - Kd * q0 - extra + mgl * np.sin(th - shift + alpha), \
            Kd + mgl * np.cos(th - shift + alpha)

    th = q0.copy()
    for _ in range(50):
        r, dr = residual(th)
        th = th - r / dr
    return th, th - shift


@pytest.mark.parametrize("variant", ["consistent", "paper", "rigid"])
def test_steady_state_satisfies_eq4(variant):
    """With constant inputs the law's fixed point satisfies τ_g + K_s(θ_d − q) = K_d(q0 − q)."""
    p = AdmittanceParams(**VARIANTS[variant])
    system = AdmittanceController(p, 0.001)
    context = system.CreateDefaultContext()
    q0, alpha, tau = np.array([0.02, -0.04]), np.array([-0.01, 0.05]), np.array([-8.0, 3.0])
    theta, q = FixedPoint(p, variant, q0, alpha, tau)
    state = list(theta) + list(tau) + list(q0)
    if variant == "consistent":
        state += list(q)
    context.SetDiscreteState(np.array(state + [1.0]))
    FixInputs(system, context, q0=q0, alpha=alpha, w_l=TorqueWrench(tau), r_l=(0, 0, 0),
              r_r=(0, 0, 0))
    # One tick maps the fixed point to itself (iterating further would only show the open-loop
    # instability of the law with a torque that does not answer the reference).
    out, x = Tick(system, context)
    np.testing.assert_allclose(out["pendulum_angle"], theta, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(x, state + [1.0], rtol=1e-12, atol=1e-15)
    Kd, Ks = np.array(p.desired_stiffness), np.array(p.physical_stiffness)
    tau_g = Mass(p) * G * Length(p) * np.sin(q + alpha)
    spring = tau if variant == "rigid" else Ks * (theta - q)  # = τ (eq. 6)
    np.testing.assert_allclose(tau_g + spring, Kd * (q0 - q), rtol=1e-10)


# --- the reduced 1-DOF model of Fig. 2 -----------------------------------------------------------

def SimulateReduced(discretization, duration_s, q_init=0.0, tau_ext=0.0, T=0.001):
    """Closes the block around the reduced pendulum (y axis; x axis unloaded); returns q(t)."""
    system = Make(discretization, T)
    context = system.CreateDefaultContext()
    FixInputs(system, context, r_l=(0, 0, 0), r_r=(0, 0, 0))
    wrench_l = system.GetInputPort("wrench_l")
    plant = ReducedPendulum(q=q_init)
    q = np.empty(int(round(duration_s / T)))
    for i in range(q.size):
        wrench_l.FixValue(context, np.array([0.0, plant.Torque(), 0, 0, 0, 0]))
        x = system.EvalUniquePeriodicDiscreteUpdate(context).get_vector().CopyToVector()
        context.SetDiscreteState(x)
        plant.Advance(x[1], tau_ext, T)
        q[i] = plant.q
        if not abs(plant.q) < 1.0:
            q[i:] = np.nan
            break
    return q


def test_reduced_model_step_follows_desired_spring_damper():
    """Consistent form on Fig. 2's pendulum: a torque step follows eq. 3 (within 2 % / 1 %)."""
    tau_ext, Kd, Bd, T = 2.0, 110.0, 50.0, 0.001
    q = SimulateReduced("consistent", 3.0, tau_ext=tau_ext)
    # Eq. 3 with q0 = 0: I q̈ + B_d q̇ + K_d q = τ_ext, from rest (exact solution).
    t = T * np.arange(1, q.size + 1)
    s1, s2 = np.roots([I_PIVOT, Bd, Kd])
    q_desired = tau_ext / Kd * (1 + (s2 * np.exp(s1 * t) - s1 * np.exp(s2 * t)) / (s1 - s2))
    # Steady state: the plant's 0 = τ_ext + τ_g + K_s(θ_d − q) and eq. 4 at rest give
    # K_d(q − q0) = τ_ext: gravity is compensated, so not τ_ext/(K_d − m g l).
    assert q[-1] == pytest.approx(tau_ext / Kd, rel=0.02)
    assert np.max(np.abs(q - q_desired)) < 0.01 * tau_ext / Kd


def ClosedLoopSpectrum(discretization, measure_damper=False, servo_lag_s=0.0, T=0.001,
                       h=1e-7):
    """Eigenvalues of the linearised one-tick map (pendulum + block, y axis), by central FD."""
    system = Make(discretization, T)
    keys = ["theta_d_y", "tau_prev_y"] + (["qhat_prev_y"] if "qhat_prev_y" in
                                          system.state_names() else [])
    return ReducedLoopSpectrum(system, keys, servo_lag_s, T, h, measure_damper)


@pytest.mark.parametrize("measure_damper, rho_paper, hz_paper, rho_consistent", [
    (False, 1.0070, 11.1, 0.9975),  # F/T torque = K_s(θ_d − q), the ideal spring
    (True, 1.0051, 12.4, 0.9972),   # F/T torque includes the physical damper −B q̇
])
def test_reduced_model_spectral_radius(measure_damper, rho_paper, hz_paper, rho_consistent):
    """Fig. 2 model: paper form has a growing 11-12 Hz mode; consistent form is stable."""
    T = 0.001
    paper = ClosedLoopSpectrum("paper", measure_damper)
    lead = paper[np.argmax(np.abs(paper))]
    assert np.abs(lead) == pytest.approx(rho_paper, abs=3e-4)
    assert abs(np.angle(lead)) / (2 * np.pi * T) == pytest.approx(hz_paper, abs=0.3)
    consistent = ClosedLoopSpectrum("consistent", measure_damper)
    assert np.max(np.abs(consistent)) == pytest.approx(rho_consistent, abs=3e-4)
    slow = np.log(consistent[np.argmax(np.abs(consistent))]) / T
    designed = np.roots([I_PIVOT, 50.0, 110.0]).real.max()  # −2.55 rad/s
    assert abs(slow.imag) < 1e-9
    assert slow.real == pytest.approx(designed, rel=0.1)


@pytest.mark.parametrize("servo_lag_s", [0.0005, 0.005])
def test_reduced_model_servo_lag_breaks_consistent_form(servo_lag_s):
    """Known limitation: with any servo lag the consistent form's q̂̇ gain makes it unstable."""
    # q̂ = θ_d(i−1) − τ/K_s assumes the reference is realised within the tick; otherwise the lag
    # enters q̂̇ with the gain (B_d − B)/(K_s T) ≈ 214 per tick (y axis). The paper form stays at
    # its slow ~1.005 growth.
    assert np.max(np.abs(ClosedLoopSpectrum("consistent", servo_lag_s=servo_lag_s))) > 10.0
    assert np.max(np.abs(ClosedLoopSpectrum("paper", servo_lag_s=servo_lag_s))) < 1.01


def test_reduced_model_release_paper_diverges_consistent_settles():
    """Release from 0.2 rad: the paper form diverges within 1.5 s, the consistent one settles."""
    paper = SimulateReduced("paper", 1.5, q_init=0.2)
    assert not np.all(np.abs(paper) < 0.4)  # grew past twice the release angle (or NaN)
    consistent = SimulateReduced("consistent", 1.5, q_init=0.2)
    assert np.all(np.abs(consistent) <= 0.2 + 1e-9)
    assert abs(consistent[-1]) < 0.01


# --- AutoDiff ----------------------------------------------------------------------------------

@pytest.mark.parametrize("initialised", [True, False])
@pytest.mark.parametrize("variant", list(VARIANTS))
def test_autodiff_same_values(variant, initialised):
    """ToScalarType[AutoDiffXd]() gives the same update and outputs as the float block."""
    system = Make(variant)
    context = OperatingPoint(system, 7, initialised)
    ad = system.ToScalarType[AutoDiffXd]()
    ad_context = ad.CreateDefaultContext()
    ad_context.SetTimeStateAndParametersFrom(context)
    ad.FixInputPortsFrom(system, context, ad_context)
    np.testing.assert_allclose(ExtractValue(Outputs(ad, ad_context)).ravel(),
                               Outputs(system, context), rtol=1e-14, atol=1e-15)
    assert isinstance(AdmittanceController_[AutoDiffXd](system.params(), 0.001), ad.__class__)


@pytest.mark.parametrize("initialised", [True, False])
@pytest.mark.parametrize("variant", list(VARIANTS))
def test_jacobian_matches_finite_differences(variant, initialised):
    """AutoDiff Jacobian of the update and outputs w.r.t. state and inputs = central FD."""
    system = Make(variant)
    context = OperatingPoint(system, 11, initialised)
    J, J_fd = AutoDiffAndCentralJacobians(system, context)
    np.testing.assert_allclose(J, J_fd, rtol=1e-6, atol=1e-6 * np.max(np.abs(J)))


def test_com_jacobian_smooth_at_zero():
    """Eq. 25's COM has the finite Jacobian l·[[0, 1], [−1, 0], [0, 0]] at θ_d = 0."""
    # Written as l/sqrt(1 + tan²θx + tan²θy); the literal sqrt(tan² + tan²) has an infinite
    # derivative at 0 under AutoDiff.
    ad = Make("disabled").ToScalarType[AutoDiffXd]()
    context = ad.CreateDefaultContext()
    for name, size in PORTS_IN:
        value = InitializeAutoDiff(np.zeros(size)).ravel() if name == "equilibrium" else \
            np.array([AutoDiffXd(0.0)] * size)
        ad.GetInputPort(name).FixValue(context, value)
    J = ExtractGradient(ad.GetOutputPort("com_position").Eval(context))
    np.testing.assert_allclose(J, L_COM * np.array([[0, 1], [-1, 0], [0, 0]]), atol=1e-15)


def test_params_survive_scalar_conversion():
    """The converted block keeps its parameters and period."""
    p = dataclasses.replace(AdmittanceParams(), desired_stiffness=[300.0, 120.0])
    system = AdmittanceController(p, 0.002)
    ad = system.ToAutoDiffXd()
    assert ad.params() == p and ad.period_s() == 0.002
    assert ad.IsDifferenceEquationSystem() == (True, 0.002)
