"""Fig. 5's argument: steering the equilibrium q0 by the foot inclination during under-actuation
(the wrong action) against the held estimate, as the spectral radius of a small linear model.
"""

import math

import numpy as np
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, Demultiplexer, LinearSystem

from coman_drake._internal.systems import CheckPeriod
from coman_drake.analysis.common import ANKLE_HEIGHT_M, AXES, EDGE_DISTANCE_M, AxisIndex
from coman_drake.analysis.linearization import Equilibrium, LinearizeDiscrete
from coman_drake.analysis.reduced_loop import AxisBlocks, _ConnectMeasurements, _Params
from coman_drake.analysis.reduced_model import ReducedPendulum, ReducedPendulumParams
from coman_drake.analysis.state import StateAxes
from coman_drake.stabilizer.admittance_controller import AdmittanceController, AdmittanceParams


def FootTiltParams(axis="y", edge_distance_m: float = None, ankle_height_m: float = ANKLE_HEIGHT_M,
                   foot_inertia_kgm2: float = 0.0,
                   pendulum_params: ReducedPendulumParams = None) -> ReducedPendulumParams:
    """The foot lever of ``WrongActionSpectralRadius`` as ``ReducedPendulumParams``.

    Inertia J = J_f + m (d² + h²), "mass·length" m·h (the destabilising m g h of the lever), the
    compliance (K_s, B) and m of ``pendulum_params``, no slope.

    Args:
        axis: ``"x"`` or ``"y"``; selects the default edge distance.
        edge_distance_m: d, horizontal distance from the ankle to the edge the foot rotates about,
            m; default ``EDGE_DISTANCE_M[axis]`` (heel: 0.06 m; side of the foot: 0.05 m).
        ankle_height_m: h, ankle axis above the sole, m.
        foot_inertia_kgm2: J_f, the foot's own inertia about the edge, kg·m² (>= 0).
        pendulum_params: the body (m, g, K_s, B); default ``ReducedPendulumParams()``.

    Returns:
        ReducedPendulumParams of the lever.
    """
    body = ReducedPendulumParams() if pendulum_params is None else pendulum_params
    d = EDGE_DISTANCE_M[AXES[AxisIndex(axis)]] if edge_distance_m is None else float(edge_distance_m)
    h = float(ankle_height_m)
    if not (d >= 0.0 and h > 0.0 and foot_inertia_kgm2 >= 0.0):
        raise ValueError(f"edge_distance_m = {d}, ankle_height_m = {h}, foot_inertia_kgm2 = "
                         f"{foot_inertia_kgm2}: accepted d >= 0 m, h > 0 m, J_f >= 0 kg·m²")
    return ReducedPendulumParams(
        inertia_kgm2=foot_inertia_kgm2 + body.mass_kg * (d * d + h * h), mass_kg=body.mass_kg,
        length_m=h, gravity_mps2=body.gravity_mps2, physical_stiffness=body.physical_stiffness,
        physical_damping=body.physical_damping, slope_rad=[0.0, 0.0], substeps=body.substeps,
        damper=body.damper, measured_torque=body.measured_torque)


def MakeFootTiltLoop(action: str, lever_params: ReducedPendulumParams,
                     admittance_params: AdmittanceParams = None, period_s: float = 0.001,
                     filter_hz: float = 5.0):
    """The foot-tilt loop of ``WrongActionSpectralRadius`` as a Diagram.

    The lever (a ``ReducedPendulum`` "pendulum" whose angle is the body-to-foot angle q = −φ) is
    closed with the ``AdmittanceController`` "admittance" as in ``MakeReducedLoop``; the estimate of
    the terrain feeding q0 and α is either held (constants 0: ``action="held"``) or the foot
    inclination α_f = −q through the estimator's first-order filter (``action="wrong"``):
    y(i) = y(i−1) + a (α_f(i) − y(i−1)), a = 1 − exp(−2π f_c T), q0 = −y (eq. 20), α = y — a
    discrete ``LinearSystem`` "estimate_filter" with state y(i−1).

    Args:
        action: ``"wrong"`` or ``"held"``.
        lever_params: ``FootTiltParams(...)``.
        admittance_params: the controller (default ``AdmittanceParams()``).
        period_s: control period T, s.
        filter_hz: f_c, Hz (0: no filter, α̂ = α_f).

    Returns:
        The Diagram (named "foot_tilt_loop"), with input ``external_torque`` (N·m on the lever) and
        output ``angle`` (q, rad).
    """
    if action not in ("wrong", "held"):
        raise ValueError(f"action = {action!r}: accepted values 'wrong', 'held'")
    if not (np.isfinite(filter_hz) and filter_hz >= 0.0):
        raise ValueError(f"filter_hz = {filter_hz!r}: accepted range [0, inf) Hz")
    admittance_params = AdmittanceParams() if admittance_params is None else admittance_params
    period_s = CheckPeriod(period_s)
    builder = DiagramBuilder()
    pendulum = builder.AddNamedSystem("pendulum", ReducedPendulum(lever_params, period_s))
    controller = builder.AddNamedSystem("admittance",
                                        AdmittanceController(admittance_params, period_s))
    if action == "held":  # eqs. 17-18: the foot on its edge is no probe; α̂ keeps its last value
        for name in ("equilibrium", "terrain_inclination"):
            source = builder.AddNamedSystem(name, ConstantVectorSource(np.zeros(2)))
            builder.Connect(source.get_output_port(), controller.GetInputPort(name))
    else:  # naive α_t = α_f: α_f = φ = −q (body frozen), filtered, q0 = −α̂ (eq. 20)
        a = 1.0 - math.exp(-2.0 * math.pi * filter_hz * period_s) if filter_hz > 0 else 1.0
        eye = np.eye(2)
        estimate = builder.AddNamedSystem("estimate_filter", LinearSystem(
            A=(1.0 - a) * eye, B=-a * eye, C=np.vstack([-(1.0 - a) * eye, (1.0 - a) * eye]),
            D=np.vstack([a * eye, -a * eye]), time_period=period_s))
        split = builder.AddNamedSystem("estimate_split", Demultiplexer([2, 2]))
        builder.Connect(pendulum.GetOutputPort("angle"), estimate.get_input_port())
        builder.Connect(estimate.get_output_port(), split.get_input_port())
        builder.Connect(split.get_output_port(0), controller.GetInputPort("equilibrium"))
        builder.Connect(split.get_output_port(1), controller.GetInputPort("terrain_inclination"))
    _ConnectMeasurements(builder, pendulum, controller, period_s, 0)
    builder.ExportInput(pendulum.GetInputPort("external_torque"), "external_torque")
    builder.ExportOutput(pendulum.GetOutputPort("angle"), "angle")
    diagram = builder.Build()
    diagram.set_name("foot_tilt_loop")
    return diagram


def WrongActionSpectralRadius(axis="y", discretization: str = "consistent", period_s: float = 0.001,
                              filter_hz: float = 5.0, edge_distance_m: float = None,
                              ankle_height_m: float = ANKLE_HEIGHT_M, foot_inertia_kgm2: float = 0.0,
                              pendulum_params: ReducedPendulumParams = None,
                              admittance_params: AdmittanceParams = None) -> dict:
    """Fig. 5 made quantitative: the foot-tilt loop's spectral radius, wrong vs correct action.

    Section 2.3: once the feet rotate about an edge, the ground exerts no torque about it; steering
    q0 by the foot inclination then feeds the tilt back into the ankle torque (Fig. 5a), while
    holding the terrain estimate keeps the robot a passive spring-damper (Fig. 5b). Minimal linear
    model, linearised where the foot starts to rotate (one axis; y: falling back on the heels):

    1. The feet are one lever about the edge E. The ankle A — where the body's weight m g and the
       compliance torque act on the foot — is h above the sole and d from E horizontally. The line
       contact at E carries no torque.
    2. The body's world angle ψ is frozen. The lever's inertia (below) is ~1/15 of the body's
       I = 2.7 kg·m², so over the foot-tilt loop's time scale the compliance mostly turns the foot;
       freezing ψ also leaves out the tipping of the whole robot about E, which no ankle torque can
       change and which, with the COM still inside the support, ends with the foot landing (a
       one-sided contact, outside a linear model).
    3. With the foot rotated by φ about E, the body's angle in Σ_B (which moves with the soles) is
       q = ψ − φ = −φ, and the foot inclination is α_f = φ = −q (eq. 16 on flat ground).
    4. The lever: J φ̈ = −τ + m g h φ, J = J_f + m (d² + h²) (the body translates with A), τ the
       compliance torque on the body (−τ on the foot). m g h φ: turning about E carries A, h above
       the sole, over E and shortens the lever of the weight — the only gravity term left at first
       order (the constant m g d, the weight holding the foot down, is balanced at the onset by the
       torque that lifted it).
    5. In q: J q̈ = τ + m g h q with τ = K_s(θ_d − q) + B(θ̇_d − q̇) (or − B q̇ with the damper on
       the link): eq. 1 with I → J and m g l → m g h, i.e. a ``ReducedPendulum``
       (``FootTiltParams``). The controller is the real block with the body's parameters (it still
       compensates τ_g = m g l sin(q̂ + α), eq. 13).
    6. Held estimate (contact logic, eqs. 17-18, on flat ground): q0 = α = 0. Wrong action (naive
       α_t = α_f): α̂ = −q through the estimator's low-pass filter, q0 = −α̂ (eq. 20), α = α̂.

    Continuous-time reading: the law makes the spring torque K_s(θ_d − q) = K_d(q0 − q) +
    (B_d − B)(q̇0 − q̇) − m g l sin(q + α) (eq. 5). Held: that is −(K_d + m g l) q − (B_d − B) q̇, a
    spring-damper between body and foot, and J q̈ ≈ −(K_d + m g l − m g h) q − B_d q̇: stable.
    Wrong (unfiltered): q0 − q = 0 and q + α = 0, so the spring torque is zero: the law regulates
    the body's world angle, which the foot cannot hold, and puts no stiffness between body and
    foot; the tilt grows as J q̈ = m g h q (damper across the spring, θ_d = q) or
    J q̈ = m g h q − B q̇ (``damper="on_link"``): at sqrt(m g h / J) = 8.7 rad/s, or 3.4 rad/s with
    the link damper, about y. That is the positive feedback of Fig. 5a. The estimator's filter
    delays the estimate but leaves the static stiffness at zero, so the growth remains, slower.

    Two numbers per case: the spectral radius of the foot-tilt loop (one axis), and its tilt mode,
    the largest real eigenvalue (the slow, non-oscillating tilt). They differ when a fast mode
    dominates: with the damper across the spring (eq. 1, the default) the reference's
    steps kick the light lever through B every tick, and the consistent and measured forms get a
    tick-alternating mode (|z| ≈ 3.8 about x, 1.37 about y at 1 ms, for either estimate), which
    ``damper="on_link"`` does not have (tests/test_analysis.py).

    Args:
        axis: ``"x"`` or ``"y"``.
        discretization: the law's form (``AdmittanceParams.discretization``).
        period_s: control period T, s.
        filter_hz: the estimator's cut-off f_c, Hz (Section 3: 5 Hz; 0 = none).
        edge_distance_m: d, m; default ``EDGE_DISTANCE_M[axis]``.
        ankle_height_m: h, m.
        foot_inertia_kgm2: J_f, kg·m².
        pendulum_params: the body (m, g, K_s, B); default ``ReducedPendulumParams()``.
        admittance_params: the controller; default ``AdmittanceParams()`` (standing gains), its
            discretisation replaced by ``discretization``.

    Returns:
        Dict: ``"wrong_action"`` and ``"held_estimate"`` (spectral radii per tick of the axis),
        ``"wrong_action_tilt_mode"`` and ``"held_estimate_tilt_mode"`` (the largest real
        eigenvalue, per tick), ``"wrong_action_eigenvalues"``, ``"held_estimate_eigenvalues"``
        (complex, largest modulus first), ``"lever_inertia_kgm2"`` (J),
        ``"lever_stiffness_Nm_per_rad"`` (m g h), ``"predicted_growth_rate_1_per_s"`` (the
        continuous reading above for the unfiltered wrong action) and
        ``"wrong_action_growth_rate_1_per_s"`` (ln(z) / T of the wrong action's tilt mode z).
    """
    k = AxisIndex(axis)
    lever = FootTiltParams(axis, edge_distance_m, ankle_height_m, foot_inertia_kgm2, pendulum_params)
    _, admittance_params = _Params(None, admittance_params, discretization=discretization)
    result = {"axis": AXES[k], "discretization": discretization, "period_s": float(period_s),
              "filter_hz": float(filter_hz), "lever_inertia_kgm2": lever.inertia_kgm2,
              "lever_stiffness_Nm_per_rad": lever.mass_kg * lever.gravity_mps2 * lever.length_m}
    J, k_tilt = lever.inertia_kgm2, result["lever_stiffness_Nm_per_rad"]
    B = lever.physical_damping[k] if lever.damper == "on_link" else 0.0
    result["predicted_growth_rate_1_per_s"] = (-B + math.sqrt(B * B + 4.0 * J * k_tilt)) / (2.0 * J)
    for action, key in (("wrong", "wrong_action"), ("held", "held_estimate")):
        diagram = MakeFootTiltLoop(action, lever, admittance_params, period_s, filter_hz)
        A, _ = LinearizeDiscrete(diagram, Equilibrium(diagram))
        axes = StateAxes(diagram, {"estimate_filter": AXES})
        z = np.linalg.eigvals(AxisBlocks(A, axes)[AXES[k]])
        z = z[np.argsort(-np.abs(z))]
        real = z[np.abs(z.imag) <= 1e-12 * np.maximum(1.0, np.abs(z))].real
        result[key] = float(np.abs(z[0]))
        result[f"{key}_tilt_mode"] = float(np.max(real))
        result[f"{key}_eigenvalues"] = z
    result["wrong_action_growth_rate_1_per_s"] = math.log(result["wrong_action_tilt_mode"]) / period_s
    return result
