"""A simulated release from a deflection, fitted with a pole pair (:func:`FitPolePair`), beside
the linearisation's prediction and the reduced model's (:func:`FitReleaseDamping`).
"""

import copy
import math

import numpy as np
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import EventStatus

from coman_drake.analysis.common import AXES, AxisIndex
from coman_drake.analysis.full_loop import _COM_PORT, FullLoopModes, NeutralDirections, _FixedPoint
from coman_drake.analysis.linearization import Equilibrium, _DiscreteMap
from coman_drake.analysis.reduced_loop import ContinuousEquivalent, MakeReducedLoop, ReducedEigenvalues
from coman_drake.analysis.reduced_model import ReducedPendulumParams
from coman_drake.analysis.state import GetDiscreteState, StateLabels
from coman_drake.diagram import MakeStabilizationDiagram, SetInitialState
from coman_drake.robot.disturbances import Push
from coman_drake.scenario import Scenario


def _PairBasis(t, wn, zeta):
    """The two responses of the pole pair s = −ζω_n ± ω_n√(ζ² − 1) on the samples t."""
    if abs(zeta - 1.0) < 1e-6:
        e = np.exp(-wn * t)
        return e, t * e
    if zeta < 1.0:
        wd = wn * math.sqrt(1.0 - zeta * zeta)
        e = np.exp(-zeta * wn * t)
        return e * np.cos(wd * t), e * np.sin(wd * t)
    root = math.sqrt(zeta * zeta - 1.0)
    return np.exp((-zeta + root) * wn * t), np.exp((-zeta - root) * wn * t)


def FitPolePair(t, y) -> dict:
    """Least-squares fit of y(t) = c + (the free response of one pole pair), any damping.

    The pair is parametrised by its natural frequency ω_n and damping ratio ζ (poles
    s = −ζω_n ± ω_n√(ζ² − 1): a decaying sinusoid for ζ < 1, two real exponentials for ζ > 1), so
    an over-damped return — which the standing gains give — is fitted as well as an oscillation
    (``sysid.FitDampedOscillation`` fits only the latter). A log-spaced grid over (ω_n, ζ) with the
    three linear coefficients solved exactly, then a pattern search in log(ω_n), log(ζ).

    Returns:
        dict with ``natural_frequency_radps`` (ω_n), ``damping_ratio`` (ζ), ``poles`` (two
        complex s, 1/s, slowest first), ``offset`` (c), ``rms_residual``, ``rms_signal``
        (about the offset) and ``fit`` (the fitted curve).
    """
    t = np.asarray(t, dtype=float) - float(t[0])
    y = np.asarray(y, dtype=float)

    def cost(log_wn, log_zeta):
        b1, b2 = _PairBasis(t, math.exp(log_wn), math.exp(log_zeta))
        M = np.column_stack([np.ones_like(t), b1, b2])
        coef, *_ = np.linalg.lstsq(M, y, rcond=None)
        r = y - M @ coef
        return float(r @ r), coef, M @ coef

    best = None
    for log_wn in np.linspace(math.log(0.3), math.log(300.0), 70):
        for log_zeta in np.linspace(math.log(0.01), math.log(30.0), 60):
            c = cost(log_wn, log_zeta)
            if best is None or c[0] < best[0][0]:
                best = (c, log_wn, log_zeta)
    (c, log_wn, log_zeta), step = best, 0.05
    while step > 1e-7:
        improved = False
        for dw, dz in ((step, 0), (-step, 0), (0, step), (0, -step)):
            trial = cost(log_wn + dw, log_zeta + dz)
            if trial[0] < c[0]:
                c, log_wn, log_zeta, improved = trial, log_wn + dw, log_zeta + dz, True
        if not improved:
            step *= 0.5
    wn, zeta = math.exp(log_wn), math.exp(log_zeta)
    root = np.sqrt(complex(zeta * zeta - 1.0))
    poles = np.array([(-zeta + root) * wn, (-zeta - root) * wn])
    poles = poles[np.argsort(-poles.real, kind="stable")]
    return {"natural_frequency_radps": wn, "damping_ratio": zeta, "poles": poles,
            "offset": float(c[1][0]), "rms_residual": math.sqrt(c[0] / len(t)),
            "rms_signal": float(np.std(y)), "fit": c[2]}


def _ComAngle(com, axis: str) -> np.ndarray:
    """The COM angle about the Σ_B origin (``sysid.ComAngles``), rad.

    About y atan2(x, z) (sagittal), about x atan2(−y, z) (lateral), for an (N, 3) or (3,) array of
    COM positions (m).
    """
    com = np.atleast_2d(com)
    if axis == "y":
        return np.arctan2(com[:, 0], com[:, 2])
    return np.arctan2(-com[:, 1], com[:, 2])


def _ComAngleGradient(com, axis: str) -> np.ndarray:
    """∂(``_ComAngle``)/∂COM at one COM position (3,)."""
    x, y, z = com
    if axis == "y":
        r2 = x * x + z * z
        return np.array([z / r2, 0.0, -x / r2])
    r2 = y * y + z * z
    return np.array([0.0, -z / r2, y / r2])


def _FitSummary(fit) -> dict:
    """``FitPolePair`` without the curve, JSON-ready."""
    return {"natural_frequency_radps": fit["natural_frequency_radps"],
            "damping_ratio": fit["damping_ratio"],
            "poles": [[float(p.real), float(p.imag)] for p in fit["poles"]],
            "rms_residual": fit["rms_residual"], "rms_signal": fit["rms_signal"]}


def _ReducedRelease(scenario, axis, torque_Nm, settle_s, ramp_s, hold_s, free_s):
    """The reduced loop's release: (t − t_release, q about ``axis``) after the release.

    ``MakeReducedLoop`` with the scenario's admittance law, pushed by an external torque about
    ``axis`` ramped, held and let go like the full model's push.
    """
    k = AxisIndex(axis)
    params = copy.deepcopy(scenario.controller.admittance)
    diagram = MakeReducedLoop(admittance_params=params, period_s=scenario.control_period_s)
    context = Equilibrium(diagram)
    port = diagram.GetInputPort("external_torque")
    angle = diagram.GetOutputPort("angle")
    t_release = settle_s + ramp_s + hold_s
    times, values = [], []

    def monitor(root):
        t = root.get_time()
        times.append(t)
        values.append(float(angle.Eval(root)[k]))
        fraction = 0.0 if t < settle_s or t >= t_release - 1e-12 else min(
            1.0, (t - settle_s) / ramp_s)
        torque = np.zeros(2)
        torque[k] = fraction * torque_Nm
        port.FixValue(root, torque)
        return EventStatus.Succeeded()

    context.SetTime(0.0)
    port.FixValue(context, np.zeros(2))
    simulator = Simulator(diagram, context)
    simulator.set_monitor(monitor)
    simulator.Initialize()
    simulator.AdvanceTo(t_release + free_s)
    times, values = np.array(times), np.array(values)
    keep = times >= t_release - 1e-9
    return times[keep] - t_release, values[keep]


def FitReleaseDamping(scenario=None, axis="y", force_N: float = 20.0, settle_s: float = 1.0,
                      ramp_s: float = 1.0, hold_s: float = 0.5, free_s: float = 2.5,
                      fit_s: float = None) -> dict:
    """The closed loop's damping about one axis from a simulated release, beside the
    linearisation's prediction and the reduced model's.

    1. Full model: the whole closed loop (``MakeStabilizationDiagram``) on the flat still platform,
       pushed at the COM by a horizontal force ramped over ``ramp_s`` (along +x for ``axis="y"``,
       the sagittal plane; along −y for ``"x"``, lateral; as ``sysid``), held ``hold_s``, let go at
       once; the COM angle about the Σ_B origin (``true_com_B``, eq. 25 inverted) is recorded every
       tick for ``free_s`` after the release.
    2. Linearisation: the loop's fixed point x* after the run (``_FixedPoint``), its AutoDiff
       Jacobian A and COM Jacobian C; the predicted release is θ* + ∇θ·C A^k (x_release − x*) from
       the full state at the release instant; its modal decomposition (amplitude of each mode in
       θ) names the modes the release excites.
    3. Reduced model: ``MakeReducedLoop`` with the scenario's admittance law and the default
       pendulum, pushed by the equivalent torque F·l about the same axis, released likewise.

    Each of the three responses is fitted over [0, ``fit_s``] after the release with the same
    two-pole model (``FitPolePair``): c + the free response of a pole pair with any ζ. With the
    standing gains the desired spring-damper is over-damped (ζ = B_d / (2√(K_d I)) = 1.45 about y,
    2.7 about x), so the fitted ζ is an effective damping ratio above 1: a dominant slow real pole
    and a faster one that lumps the quicker modes. The dominant modes' own eigenvalues are
    reported beside it.

    Args:
        scenario: base scenario (default ``Scenario()``); its pushes are replaced.
        axis: ``"y"`` (sagittal) or ``"x"`` (lateral).
        force_N: peak push force, N.
        settle_s: standing before the push, s.
        ramp_s: rise time of the push (linear), s.
        hold_s: time the peak force is held, s.
        free_s: time simulated after the release, s.
        fit_s: fitted window after the release, s (default ``free_s``).

    Returns:
        dict with ``axis``, ``force_N``, ``release_time_s``, ``fit_s``; per source ``release``
        (nonlinear simulation), ``linearisation`` and ``reduced``: ``FitPolePair`` summaries
        (``natural_frequency_radps``, ``damping_ratio``, ``poles`` [[re, im], slowest first],
        ``rms_residual``, ``rms_signal``); ``damping_ratio`` {source: ζ},
        ``damping_ratio_rel_err`` {``linearisation``, ``reduced``: ζ / ζ_release − 1};
        ``slow_pole_per_s`` {``release``, ``linearisation`` (the dominant mode's eigenvalue),
        ``linearisation_fit``, ``reduced`` (the reduced loop's slowest eigenvalue on this axis),
        ``reduced_fit``}; ``linear_prediction_error`` (max |θ − θ_lin| / max |θ − θ*|);
        ``dominant_modes`` (the linearisation's modes by amplitude in θ: ``eigenvalue``, ``s``,
        ``damping_ratio``, ``frequency_hz``, ``amplitude_rad``, ``share`` of the summed
        amplitudes, ``axis`` from ``FullLoopModes``); ``operating_point`` (fixed-point residuals);
        ``wall_s``; and the curves ``t_s``, ``theta_rad``, ``theta_linear_rad``,
        ``theta_reduced_rad`` (on ``t_reduced_s``), ``fit_release_rad`` (over the fitted window, a
        prefix of ``t_s``), ``theta_star_rad`` (the fixed point's angle).
    """
    import time



    k = AxisIndex(axis)
    axis = AXES[k]
    fit_s = free_s if fit_s is None else fit_s
    if not 0.0 < fit_s <= free_s:
        raise ValueError(f"fit_s = {fit_s!r}: accepted range (0, free_s = {free_s}] s")
    started = time.perf_counter()
    scenario = Scenario() if scenario is None else copy.deepcopy(scenario)
    t_release = settle_s + ramp_s + hold_s
    t_end = t_release + free_s
    force = [force_N, 0.0, 0.0] if axis == "y" else [0.0, -force_N, 0.0]
    scenario.pushes = [Push(start_s=settle_s, duration_s=ramp_s + hold_s, force_N=force,
                            shape="ramp", rise_s=ramp_s, at_com=True)]
    scenario.duration_s = t_end
    scenario.validate()
    diagram = MakeStabilizationDiagram(scenario)
    context = diagram.CreateDefaultContext()
    SetInitialState(diagram, context, scenario)
    com_port = diagram.GetOutputPort(_COM_PORT)
    times, coms = [], []

    def monitor(root):
        times.append(root.get_time())
        coms.append(np.array(com_port.Eval(root)))
        return EventStatus.Succeeded()

    simulator = Simulator(diagram, context)
    simulator.set_monitor(monitor)
    simulator.Initialize()
    simulator.AdvanceTo(t_release)
    x_release = GetDiscreteState(context).copy()
    simulator.AdvanceTo(t_end)
    times, coms = np.array(times), np.array(coms)
    keep = times >= t_release - 1e-9
    t = times[keep] - t_release
    theta = _ComAngle(coms[keep], axis)

    # The linearisation at the fixed point after the run (the push is over: zero from t_release).
    fixed_context = context.Clone()
    info = _FixedPoint(diagram, fixed_context)
    x_star = info.pop("x")
    discrete_map = _DiscreteMap(diagram, fixed_context)
    A, _ = discrete_map.Jacobian(x_star)
    C, com_star = discrete_map.OutputJacobian(_COM_PORT, x_star)
    theta_star = float(_ComAngle(com_star, axis)[0])
    gradient = _ComAngleGradient(com_star, axis) @ C
    dx = x_release - x_star
    theta_linear = np.empty(t.size)
    for i in range(t.size):
        theta_linear[i] = theta_star + gradient @ dx
        dx = A @ dx
    deflection = np.max(np.abs(theta - theta_star))
    prediction_error = float(np.max(np.abs(theta - theta_linear)) / deflection)

    evals, evecs = np.linalg.eig(A)
    coefficients = np.linalg.lstsq(evecs, x_release - x_star, rcond=None)[0]
    amplitudes = (gradient @ evecs) * coefficients
    period = scenario.control_period_s
    labels = StateLabels(diagram)
    R, _ = NeutralDirections(diagram, fixed_context)
    shapes = {(round(m["eigenvalue"][0], 12), round(abs(m["eigenvalue"][1]), 12)): m
              for m in FullLoopModes(A, period, labels, R, C)}
    modes, seen = [], set()
    total = float(np.sum(np.abs(amplitudes)))
    for i in np.argsort(-np.abs(amplitudes)):
        z = evals[i]
        key = (round(z.real, 12), round(abs(z.imag), 12))
        if key in seen:
            continue
        seen.add(key)
        pair = 2.0 if abs(z.imag) > 0 else 1.0  # a conjugate pair contributes both members
        s = complex(ContinuousEquivalent(z, period))
        shape = shapes.get(key, {})
        modes.append({"eigenvalue": [float(z.real), float(abs(z.imag))], "s": [s.real, abs(s.imag)],
                      "damping_ratio": float(-s.real / abs(s)) if np.isfinite(abs(s)) else None,
                      "frequency_hz": float(abs(s.imag) / (2 * np.pi)),
                      "amplitude_rad": float(pair * abs(amplitudes[i])),
                      "share": float(pair * abs(amplitudes[i]) / total) if total > 0 else 0.0,
                      "axis": shape.get("axis"), "dofs": shape.get("dofs")})
        if len(modes) == 8:
            break

    reduced_params = ReducedPendulumParams()
    t_reduced, theta_reduced = _ReducedRelease(scenario, axis, force_N * reduced_params.length_m,
                                               settle_s, ramp_s, hold_s, free_s)
    window = t <= fit_s + 1e-9
    window_reduced = t_reduced <= fit_s + 1e-9
    fits = {"release": FitPolePair(t[window], theta[window]),
            "linearisation": FitPolePair(t[window], theta_linear[window]),
            "reduced": FitPolePair(t_reduced[window_reduced], theta_reduced[window_reduced])}
    reduced = ReducedEigenvalues(scenario.controller.admittance.desired_stiffness,
                                 scenario.controller.admittance.desired_damping,
                                 scenario.controller.admittance.discretization, period,
                                 admittance_params=scenario.controller.admittance,
                                 pendulum_params=reduced_params)
    reduced_slow = ContinuousEquivalent(reduced[axis]["matched_eigenvalues"][0], period)
    zeta = {name: fit["damping_ratio"] for name, fit in fits.items()}
    result = {
        "axis": axis, "force_N": float(force_N), "release_time_s": float(t_release),
        "fit_s": float(fit_s),
        **{name: _FitSummary(fit) for name, fit in fits.items()},
        "damping_ratio": zeta,
        "damping_ratio_rel_err": {name: zeta[name] / zeta["release"] - 1.0
                                  for name in ("linearisation", "reduced")},
        "slow_pole_per_s": {"release": float(fits["release"]["poles"][0].real),
                            "linearisation": modes[0]["s"][0] if modes else None,
                            "linearisation_fit": float(fits["linearisation"]["poles"][0].real),
                            "reduced": float(np.real(reduced_slow)),
                            "reduced_fit": float(fits["reduced"]["poles"][0].real)},
        "linear_prediction_error": prediction_error, "dominant_modes": modes,
        "operating_point": info, "wall_s": time.perf_counter() - started,
        "t_s": t, "theta_rad": theta, "theta_linear_rad": theta_linear,
        "t_reduced_s": t_reduced, "theta_reduced_rad": theta_reduced,
        "fit_release_rad": fits["release"]["fit"], "theta_star_rad": theta_star,
    }
    return result
