"""Stiffness and damping identification of the whole robot, done as the paper did (Fig. 3).

With the actuators holding the fixed standing references, an external force at the COM pushes
the robot slowly sideways (then, in a second run, forwards); the resultant torque of eq. (24),
computed from both foot F/T sensors in Σ_B, is fitted against the COM's angular deflection about
the Σ_B origin to give the stiffness about x and y (τ = −K_s θ_s, eq. 6). The force is then
released and the free damped oscillation of the COM angle is fitted with an exponentially
decaying sinusoid, giving the damping ratio; the viscous coefficient follows as
B = 2 ζ √(K_s I) with I the pendulum inertia about the Σ_B origin (the paper's conversion; with
I = 2.7 kg·m² it turns ζ = 0.27 / 0.072 into B = 47 / 3.5 N·m·s/rad).
"""

import dataclasses
import time
import typing

import numpy as np
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from coman_drake._internal.config import Config, Field
from coman_drake.diagram import AddComanOnPlatform, SetInitialState
from coman_drake.robot.disturbances import Push
from coman_drake.robot.model import StandingStartOf
from coman_drake.runs.stacked_log import StackedLog
from coman_drake.scenario import Scenario

#: The paper's identified figures (Section 2.1, Fig. 3).
PAPER_STIFFNESS_NM_PER_RAD = {"x": 2822.0, "y": 217.0}
PAPER_DAMPING_RATIO = {"x": 0.27, "y": 0.072}
PAPER_DAMPING_NMS_PER_RAD = {"x": 47.0, "y": 3.5}


@dataclasses.dataclass
class SysIdParams(Config):
    """The identification experiment, per axis (x: lateral push along y; y: push along x).

    Attributes:
        settle_s: quiet standing before the push (s).
        ramp_s: time over which the push force rises linearly (s): slow, quasi-static.
        hold_s: time the peak force is held before release (s).
        free_s: time recorded after the release (s).
        force_x_axis_N: peak lateral force (along −y, tilting the COM about +x), N, or None
            (the default): the model's (:func:`IdentificationForce`; 20 N on the lower body).
        force_y_axis_N: peak forward force (along +x, tilting the COM about +y), N, or None
            (the default): the model's.
        fit_fraction: the part of the ramp [a, b] (fractions of ramp_s) used for the fit.
        sample_period_s: logging period (s).
    """

    settle_s: float = Field(1.0, "s", "(0, inf)")
    ramp_s: float = Field(3.0, "s", "(0, inf)")
    hold_s: float = Field(0.5, "s", "(0, inf)")
    free_s: float = Field(3.0, "s", "(0, inf)")
    force_x_axis_N: typing.Optional[float] = Field(None, "N", "(0, 200]")
    force_y_axis_N: typing.Optional[float] = Field(None, "N", "(0, 200]")
    fit_fraction: list[float] = Field([0.2, 1.0], "", "[0, 1]", size=2)
    sample_period_s: float = Field(0.001, "s", "(0, inf)")

    def _CheckConsistency(self, prefix: str):
        """A fit window [a, b] with a < b."""
        a, b = self.fit_fraction
        if not a < b:
            raise ValueError(f"{prefix}.fit_fraction = {self.fit_fraction}: need 0 <= a < b <= 1")


def ResultantTorque(wrench_l, wrench_r, p_l, p_r):
    """Eq. (24): τ_{x,y} = (τ_l + τ_r + r_l × f_l + r_r × f_r)_{x,y}, for arrays of samples.

    Args:
        wrench_l: (N, 6) left wrench [τ, f] in Σ_B about the sensor origin.
        wrench_r: (N, 6) right wrench, likewise.
        p_l: (N, 3) left sensor origin in Σ_B.
        p_r: (N, 3) right sensor origin in Σ_B.

    Returns:
        (N, 2) resultant torque about the Σ_B origin, [about x, about y] (N·m).
    """
    tau = wrench_l[:, :3] + wrench_r[:, :3] + np.cross(p_l, wrench_l[:, 3:]) \
        + np.cross(p_r, wrench_r[:, 3:])  # eq. (24)
    return tau[:, :2]


def ComAngles(p_com_B):
    """COM angles about the Σ_B origin, [about x, about y] = [atan2(−y, z), atan2(x, z)] (eq. 25
    inverted), for an (N, 3) array of COM positions in Σ_B.
    """
    return np.column_stack([np.arctan2(-p_com_B[:, 1], p_com_B[:, 2]),
                            np.arctan2(p_com_B[:, 0], p_com_B[:, 2])])


def FitLine(x, y):
    """Least-squares y = a x + b; returns (a, b, r²)."""
    A = np.column_stack([x, np.ones_like(x)])
    (a, b), *_ = np.linalg.lstsq(A, y, rcond=None)
    resid = y - (a * x + b)
    ss = np.sum((y - y.mean()) ** 2)
    return float(a), float(b), float(1.0 - resid @ resid / ss) if ss > 0 else 1.0


def FitDampedOscillation(t, y):
    """Fits y(t) = c + e^(−σ t)(a cos ω t + b sin ω t) by least squares.

    A grid over (σ, ω) with the linear coefficients solved exactly, then a local refinement.

    Returns:
        dict with ``sigma_per_s``, ``omega_d_radps``, ``omega_n_radps``, ``damping_ratio``
        (σ/ω_n), ``offset``, ``amplitude``, ``rms_residual`` and the fitted curve ``fit``.
    """
    t = np.asarray(t) - t[0]
    y = np.asarray(y)

    def solve(sigma, omega):
        e = np.exp(-sigma * t)
        A = np.column_stack([np.ones_like(t), e * np.cos(omega * t), e * np.sin(omega * t)])
        coef, *_ = np.linalg.lstsq(A, y, rcond=None)
        r = y - A @ coef
        return r @ r, coef, A @ coef

    best = None
    for omega in np.geomspace(2 * np.pi * 0.2, 2 * np.pi * 20.0, 90):
        for sigma in np.geomspace(0.01, 3.0 * omega, 50):
            cost, coef, fit = solve(sigma, omega)
            if best is None or cost < best[0]:
                best = (cost, sigma, omega, coef, fit)
    _, sigma, omega, coef, fit = best
    step_s, step_w = 0.1 * sigma, 0.02 * omega
    for _ in range(60):
        improved = False
        for ds, dw in ((step_s, 0), (-step_s, 0), (0, step_w), (0, -step_w)):
            s2, w2 = max(1e-6, sigma + ds), max(1e-6, omega + dw)
            cost, c2, f2 = solve(s2, w2)
            if cost < best[0]:
                best, sigma, omega, coef, fit, improved = (cost, s2, w2, c2, f2), s2, w2, c2, \
                    f2, True
        if not improved:
            step_s, step_w = 0.5 * step_s, 0.5 * step_w
    wn = float(np.hypot(sigma, omega))
    return {"sigma_per_s": float(sigma), "omega_d_radps": float(omega), "omega_n_radps": wn,
            "damping_ratio": float(sigma / wn), "offset": float(coef[0]),
            "amplitude": float(np.hypot(coef[1], coef[2])),
            "rms_residual": float(np.sqrt(best[0] / len(t))), "fit": fit}


#: The lower body's identification push, N (either axis): what the other model's is scaled from.
LOWER_BODY_FORCE_N = 20.0


def IdentificationForce(scenario: Scenario, axis: str) -> float:
    """The default identification push about ``axis`` ("x" or "y") on the scenario's model, N:
    the force that deflects the COM as far as 20 N deflects the lower body, by the quasi-static
    pendulum θ = F l / (K_s − m g l) with the paper's K_s (Fig. 3) and each model's m and l
    (Table 1, read from the model): 20 N on the lower body, 12.7 N (x) and 4.3 N (y) on the
    whole body, whose gravity nearly balances the paper's sagittal stiffness (m g l = 164 of
    217 N·m/rad) so that 20 N would tip it.
    """
    k = PAPER_STIFFNESS_NM_PER_RAD[axis]
    lower = StandingStartOf(scenario.robot.standing, "lower_body")
    model = StandingStartOf(scenario.robot.standing, scenario.robot.model)
    net = lambda s: k - s.mass_kg * 9.81 * s.com_height_m  # noqa: E731
    return LOWER_BODY_FORCE_N * (lower.com_height_m / model.com_height_m) * net(model) / net(lower)


def PendulumInertia(scenario: Scenario):
    """The robot's inertia about the Σ_B origin (x and y axes) in the standing pose, kg·m²: I of
    the paper's Table 1, read from the scenario's model (``robot.model``).
    """
    return StandingStartOf(scenario.robot.standing, scenario.robot.model).inertia_about_pivot_kgm2


def _simulate_axis(scenario, params, axis, progress):
    given = params.force_x_axis_N if axis == "x" else params.force_y_axis_N
    magnitude = IdentificationForce(scenario, axis) if given is None else given
    if axis == "x":
        force = [0.0, -magnitude, 0.0]  # −y push tilts the COM about +x
    else:
        force = [magnitude, 0.0, 0.0]
    sc = dataclasses.replace(scenario, pushes=[Push(
        start_s=params.settle_s, duration_s=params.ramp_s + params.hold_s, force_N=force,
        shape="ramp", rise_s=params.ramp_s, at_com=True)])
    duration = params.settle_s + params.ramp_s + params.hold_s + params.free_s
    builder = DiagramBuilder()
    parts = AddComanOnPlatform(builder, sc)
    ref = builder.AddNamedSystem("references", ConstantVectorSource(parts.standing_q))
    builder.Connect(ref.get_output_port(), parts.actuators.GetInputPort("position_reference"))
    names = ("wrench_l", "wrench_r", "sensor_position_l", "sensor_position_r", "true_com_B",
             "cop_l", "cop_r", "force_z_l", "force_z_r")
    ports = {n: parts.sensor(n) for n in names}
    ports["push_force"] = parts.pushes.GetOutputPort("push_force")
    logged = StackedLog(builder, ports, params.sample_period_s)
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    SetInitialState(diagram, context, sc, parts.standing_q)
    sim = Simulator(diagram, context)
    sim.Initialize()
    t0 = time.perf_counter()
    for k in range(1, 11):
        sim.AdvanceTo(duration * k / 10)
        if progress:
            progress(f"sysid axis {axis}: {duration * k / 10:5.2f} / {duration:.2f} s")
    wall = time.perf_counter() - t0
    data = logged.Read(context)
    data["wall_s"] = wall
    data["duration_s"] = duration
    return data


def RunIdentification(scenario: Scenario = None, params: SysIdParams = None, progress=print):
    """Runs both identification experiments and fits stiffness and damping.

    Returns:
        dict with ``metrics`` (the figures of Fig. 3 and their paper values) and ``raw`` (time
        series per axis) for plotting and ``log.npz``.
    """
    scenario = Scenario(name="sysid", duration_s=8.0) if scenario is None else scenario
    params = SysIdParams() if params is None else params
    params.validate()
    scenario.validate()
    inertia = dict(zip(("x", "y"), PendulumInertia(scenario)))
    metrics, raw = {}, {}
    for k, axis in enumerate(("x", "y")):
        data = _simulate_axis(scenario, params, axis, progress)
        t = data["t"]
        tau = ResultantTorque(data["wrench_l"], data["wrench_r"], data["sensor_position_l"],
                              data["sensor_position_r"])[:, k]
        theta = ComAngles(data["true_com_B"])[:, k]
        a, b = params.fit_fraction
        t_push = params.settle_s
        ramp = (t >= t_push + a * params.ramp_s) & (t <= t_push + b * params.ramp_s)
        theta0 = float(np.mean(theta[(t > t_push - 0.3) & (t < t_push)]))
        tau0 = float(np.mean(tau[(t > t_push - 0.3) & (t < t_push)]))
        slope, intercept, r2 = FitLine(theta[ramp] - theta0, tau[ramp] - tau0)
        stiffness = -slope  # τ = −K_s θ_s (eq. 6)
        t_rel = t_push + params.ramp_s + params.hold_s
        free = t > t_rel + 2 * params.sample_period_s
        osc = FitDampedOscillation(t[free], theta[free])
        # Refit over the part where the oscillation stands out: about five decay times.
        window = free & (t <= t[free][0] + max(0.5, 5.0 / osc["sigma_per_s"]))
        if window.sum() < free.sum():
            free = window
            osc = FitDampedOscillation(t[free], theta[free])
        zeta = osc["damping_ratio"]
        B = 2.0 * zeta * np.sqrt(stiffness * inertia[axis])
        given = params.force_x_axis_N if axis == "x" else params.force_y_axis_N
        metrics[f"force_{axis}_N"] = IdentificationForce(scenario, axis) if given is None \
            else float(given)
        metrics[f"stiffness_{axis}_Nm_per_rad"] = stiffness
        metrics[f"stiffness_{axis}_fit_r2"] = r2
        metrics[f"damping_ratio_{axis}"] = zeta
        metrics[f"damping_{axis}_Nms_per_rad"] = float(B)
        metrics[f"damped_frequency_{axis}_hz"] = osc["omega_d_radps"] / (2 * np.pi)
        metrics[f"decay_rate_{axis}_per_s"] = osc["sigma_per_s"]
        metrics[f"pendulum_inertia_{axis}_kgm2"] = inertia[axis]
        metrics[f"release_amplitude_{axis}_rad"] = osc["amplitude"]
        metrics[f"max_deflection_{axis}_rad"] = float(np.max(np.abs(theta - theta0)))
        metrics[f"realtime_factor_{axis}"] = data["duration_s"] / data["wall_s"]
        raw[axis] = {"t": t, "theta_rad": theta, "tau_Nm": tau, "theta0_rad": theta0,
                     "tau0_Nm": tau0, "ramp_mask": ramp, "free_mask": free,
                     "free_fit_rad": osc["fit"], "fit_intercept": intercept,
                     "push_force_N": data["push_force"], "cop_l": data["cop_l"],
                     "cop_r": data["cop_r"], "force_z_l": data["force_z_l"][:, 0],
                     "force_z_r": data["force_z_r"][:, 0]}
    for axis in ("x", "y"):
        metrics[f"paper_stiffness_{axis}_Nm_per_rad"] = PAPER_STIFFNESS_NM_PER_RAD[axis]
        metrics[f"paper_damping_ratio_{axis}"] = PAPER_DAMPING_RATIO[axis]
        metrics[f"paper_damping_{axis}_Nms_per_rad"] = PAPER_DAMPING_NMS_PER_RAD[axis]
        metrics[f"stiffness_{axis}_rel_error"] = (
            metrics[f"stiffness_{axis}_Nm_per_rad"] / PAPER_STIFFNESS_NM_PER_RAD[axis] - 1.0)
        metrics[f"damping_ratio_{axis}_rel_error"] = (
            metrics[f"damping_ratio_{axis}"] / PAPER_DAMPING_RATIO[axis] - 1.0)
    return {"metrics": metrics, "raw": raw, "params": dataclasses.asdict(params)}


__all__ = ["ComAngles", "FitDampedOscillation", "FitLine", "PAPER_DAMPING_RATIO",
           "PAPER_STIFFNESS_NM_PER_RAD", "PendulumInertia", "ResultantTorque", "RunIdentification",
           "SysIdParams"]
