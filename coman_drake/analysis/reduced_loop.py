"""The reduced loop of Fig. 2: ``ReducedPendulum`` closed with the ``AdmittanceController`` (an
optional sensor delay), and its eigenvalues per axis beside the poles of the desired spring-damper
I s² + B_d s + K_d = 0 (eq. 3) mapped to discrete time, z = exp(s T).
"""

import copy
import dataclasses

import numpy as np
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from coman_drake._internal.systems import CheckPeriod
from coman_drake.analysis.common import AXES, STANDING_GAINS
from coman_drake.analysis.delay_line import DelayLine
from coman_drake.analysis.linearization import Equilibrium, LinearizeDiscrete
from coman_drake.analysis.reduced_model import ReducedPendulum, ReducedPendulumParams
from coman_drake.analysis.state import StateAxes
from coman_drake.extensions.com_filter import MatchedEquilibrium
from coman_drake.extensions.support_authority import SupportAuthority
from coman_drake.stabilizer.admittance_controller import AdmittanceController, AdmittanceParams
from coman_drake.stabilizer.filters import LowPassFilter

_WRENCH_AXES = ("x", "y", None, None, None, None)
_COM_AXES = ("y", "x", None)


# --- the reduced loop ------------------------------------------------------------------------------

def MakeReducedLoop(pendulum_params: ReducedPendulumParams = None,
                    admittance_params: AdmittanceParams = None, period_s: float = 0.001,
                    sensor_delay_ticks: int = 0, equilibrium_rad=(0.0, 0.0),
                    terrain_inclination_rad=None, com_filter_hz: float = 0.0,
                    support_weight_l: float = None, support_authority=None,
                    equilibrium_match_hz: float = 0.0):
    """The reduced model of Fig. 2 closed with the admittance controller, as a Diagram.

    ``ReducedPendulum`` ("pendulum") feeds its wrench, sensor positions and (for the measured forms)
    COM to the ``AdmittanceController`` ("admittance"), whose ``pendulum_angle`` θ_d is the
    pendulum's reference. ``equilibrium`` (q0) and ``terrain_inclination`` (α of eq. 13) are
    constants. With ``sensor_delay_ticks`` = N > 0 the measured wrench and COM reach the controller
    through ``DelayLine`` systems ("wrench_delay", "com_delay") N ticks late. Every system updates
    with the same period, so the diagram is a difference equation.

    Args:
        pendulum_params: the plant; default ``ReducedPendulumParams()``.
        admittance_params: the controller; default ``AdmittanceParams()`` (standing gains,
            consistent form).
        period_s: control period T, s, of every block.
        sensor_delay_ticks: pure delay of the measured signals, control periods (>= 0).
        equilibrium_rad: q0 [x, y], rad.
        terrain_inclination_rad: α [x, y] given to the controller, rad; default the pendulum's
            ``slope_rad`` (the slope known exactly).
        com_filter_hz: > 0: the measured COM reaches the controller through the first-order
            low-pass of the walking diagram (the COM filter extension, ``filters.
            LowPassFilter``, "com_filter") at this cut-off, Hz; 0 (default): no filter.
        support_weight_l: the walking pattern's planned weight share on the left sole, in
            [0, 1], a constant for the controller's ``support_weight_l`` input (1 or 0: one
            foot; 0.5: both). Needed exactly with ``support_authority``.
        support_authority: None, or the one-foot authority [g_x, g_y] (the support authority
            extension's strategy, ``extensions.support_authority.SupportAuthority``).
        equilibrium_match_hz: > 0: q0 is compared through this low-pass (the COM filter
            extension's matched equilibrium; the measured form only), Hz; 0 (default): eq. 5 as
            written.

    Returns:
        The Diagram (named "reduced_loop") with input port ``external_torque`` (2, N·m, on the
        pendulum) and output ports ``angle`` (q, rad), ``pendulum_angle`` (θ_d, rad),
        ``resultant_torque`` (τ of eq. 24, N·m) and ``com_position`` (eq. 25, m).
    """
    pendulum_params = ReducedPendulumParams() if pendulum_params is None else pendulum_params
    admittance_params = AdmittanceParams() if admittance_params is None else admittance_params
    if admittance_params.length_m is None:  # the law's pendulum is the model's: this pendulum
        admittance_params = dataclasses.replace(admittance_params,
                                                length_m=pendulum_params.length_m)
    if admittance_params.mass_kg is None:
        admittance_params = dataclasses.replace(admittance_params,
                                                mass_kg=pendulum_params.mass_kg)
    period_s = CheckPeriod(period_s)
    if isinstance(sensor_delay_ticks, bool) or not (
            isinstance(sensor_delay_ticks, (int, np.integer)) and sensor_delay_ticks >= 0):
        raise ValueError(f"sensor_delay_ticks = {sensor_delay_ticks!r}: must be an integer in [0, inf)")
    if not (np.isfinite(com_filter_hz) and com_filter_hz >= 0.0):
        raise ValueError(f"com_filter_hz = {com_filter_hz!r}: accepted range [0, inf) Hz")
    alpha = pendulum_params.slope_rad if terrain_inclination_rad is None else terrain_inclination_rad
    builder = DiagramBuilder()
    pendulum = builder.AddNamedSystem("pendulum", ReducedPendulum(pendulum_params, period_s))
    strategies = {}
    if support_authority is not None:
        strategies["support_gain"] = SupportAuthority(support_authority)
    if equilibrium_match_hz > 0.0:
        strategies["equilibrium_match"] = MatchedEquilibrium(equilibrium_match_hz, period_s)
    controller = builder.AddNamedSystem("admittance", AdmittanceController(
        admittance_params, period_s, **strategies))
    equilibrium = builder.AddNamedSystem(
        "equilibrium", ConstantVectorSource(np.asarray(equilibrium_rad, dtype=float)))
    terrain = builder.AddNamedSystem("terrain_inclination",
                                     ConstantVectorSource(np.asarray(alpha, dtype=float)))
    builder.Connect(equilibrium.get_output_port(), controller.GetInputPort("equilibrium"))
    builder.Connect(terrain.get_output_port(), controller.GetInputPort("terrain_inclination"))
    if support_authority is not None:
        if support_weight_l is None or not 0.0 <= float(support_weight_l) <= 1.0:
            raise ValueError(f"support_weight_l = {support_weight_l!r}: the law takes the planned "
                             "weight share on the left sole; accepted range [0, 1]")
        weight = builder.AddNamedSystem("support_weight",
                                        ConstantVectorSource([float(support_weight_l)]))
        builder.Connect(weight.get_output_port(), controller.GetInputPort("support_weight_l"))
    elif support_weight_l is not None:
        raise ValueError(f"support_weight_l = {support_weight_l!r}: this law has no "
                         "support_weight_l input (no support_authority); pass None")
    _ConnectMeasurements(builder, pendulum, controller, period_s, sensor_delay_ticks,
                         com_filter_hz)
    builder.ExportInput(pendulum.GetInputPort("external_torque"), "external_torque")
    builder.ExportOutput(pendulum.GetOutputPort("angle"), "angle")
    for name in ("pendulum_angle", "resultant_torque", "com_position"):
        builder.ExportOutput(controller.GetOutputPort(name), name)
    diagram = builder.Build()
    diagram.set_name("reduced_loop")
    return diagram


def _ConnectMeasurements(builder, pendulum, controller, period_s, delay_ticks,
                         com_filter_hz: float = 0.0):
    """Wires pendulum -> controller (optionally through delay lines and the COM low-pass) and
    θ_d back.
    """
    wrench = pendulum.GetOutputPort("wrench_l")
    com = pendulum.GetOutputPort("com_measured")
    has_com = controller.HasInputPort("com_measured")
    if delay_ticks > 0:
        wrench_delay = builder.AddNamedSystem(
            "wrench_delay", DelayLine(6, delay_ticks, period_s, _WRENCH_AXES))
        builder.Connect(wrench, wrench_delay.get_input_port())
        wrench = wrench_delay.get_output_port()
        if has_com:
            upright = [0.0, 0.0, pendulum.params().length_m]  # no atan2(0, 0) before the first sample
            com_delay = builder.AddNamedSystem(
                "com_delay", DelayLine(3, delay_ticks, period_s, _COM_AXES, upright))
            builder.Connect(com, com_delay.get_input_port())
            com = com_delay.get_output_port()
    builder.Connect(wrench, controller.GetInputPort("wrench_l"))
    builder.Connect(pendulum.GetOutputPort("wrench_r"), controller.GetInputPort("wrench_r"))
    for side in ("l", "r"):
        builder.Connect(pendulum.GetOutputPort("sensor_position"),
                        controller.GetInputPort(f"sensor_position_{side}"))
    if has_com and com_filter_hz > 0.0:
        low_pass = builder.AddNamedSystem("com_filter", LowPassFilter(3, com_filter_hz, period_s))
        builder.Connect(com, low_pass.get_input_port())
        com = low_pass.get_output_port()
    if has_com:
        builder.Connect(com, controller.GetInputPort("com_measured"))
    builder.Connect(controller.GetOutputPort("pendulum_angle"),
                    pendulum.GetInputPort("pendulum_angle_reference"))


def _Params(pendulum_params, admittance_params, **changes):
    """Copies of the parameters (defaults when None), the admittance's fields replaced by ``changes``."""
    pendulum_params = ReducedPendulumParams() if pendulum_params is None else copy.deepcopy(
        pendulum_params)
    admittance_params = AdmittanceParams() if admittance_params is None else copy.deepcopy(
        admittance_params)
    for field, value in changes.items():
        setattr(admittance_params, field, value)
    admittance_params.validate()
    return pendulum_params, admittance_params


def AxisBlocks(A, axes) -> dict:
    """The per-axis diagonal blocks of a one-tick Jacobian and their coupling.

    Args:
        A: n × n Jacobian.
        axes: per state entry, ``"x"``, ``"y"`` or None (``StateAxes``).

    Returns:
        Dict with ``"x"`` and ``"y"``: the blocks A[ix, ix] and A[iy, iy]; ``"coupling"``: the
        largest |entry| of A linking an x entry with a y entry either way (0 when the axes are
        decoupled, as at the upright equilibrium). Unlabelled entries (None) are left out: the
        controller's ``initialised`` flag and delayed signal components the law does not use.
    """
    ix = [i for i, a in enumerate(axes) if a == "x"]
    iy = [i for i, a in enumerate(axes) if a == "y"]
    coupling = max(np.max(np.abs(A[np.ix_(ix, iy)]), initial=0.0),
                   np.max(np.abs(A[np.ix_(iy, ix)]), initial=0.0))
    return {"x": A[np.ix_(ix, ix)], "y": A[np.ix_(iy, iy)], "coupling": float(coupling)}


def DesiredPoles(inertia_kgm2: float, desired_stiffness: float, desired_damping: float,
                 period_s: float):
    """Poles of the desired spring-damper I s² + B_d s + K_d = 0 (eq. 3), continuous and mapped.

    Args:
        inertia_kgm2: I, kg·m².
        desired_stiffness: K_d, N·m/rad.
        desired_damping: B_d, N·m·s/rad.
        period_s: T, s.

    Returns:
        (s, z): the two poles s (rad/s, complex, slowest first: largest real part) and
        z = exp(s T) (per tick).
    """
    s = np.roots([inertia_kgm2, desired_damping, desired_stiffness]).astype(complex)
    s = s[np.argsort(-s.real)]
    return s, np.exp(s * period_s)


def ContinuousEquivalent(z, period_s: float) -> np.ndarray:
    """Continuous equivalents s = log(z)/T (rad/s, principal branch) of per-tick eigenvalues z; −inf at 0."""
    z = np.asarray(z, dtype=complex)
    with np.errstate(divide="ignore"):
        return np.where(z == 0, -np.inf, np.log(np.where(z == 0, 1.0, z)) / period_s)


def ReducedEigenvalues(desired_stiffness=STANDING_GAINS[0], desired_damping=STANDING_GAINS[1],
                       discretization: str = "consistent", period_s: float = 0.001,
                       delay_ticks: int = 0, pendulum_params: ReducedPendulumParams = None,
                       admittance_params: AdmittanceParams = None) -> dict:
    """Closed-loop eigenvalues of the reduced loop per axis, beside the desired spring-damper's.

    Builds ``MakeReducedLoop`` with the given gains and discretisation, finds its fixed point
    (``Equilibrium``; the upright rest for a flat slope and q0 = 0), linearises it by AutoDiff
    (``LinearizeDiscrete``) and splits the Jacobian by axis (``AxisBlocks``). The desired poles are
    those of eq. 3, I s² + B_d s + K_d = 0, with the pendulum's I, and z = exp(s T). Each desired
    pole is matched with the closed-loop eigenvalue nearest in continuous terms, |log(z)/T − s|.

    Args:
        desired_stiffness: K_d [x, y], N·m/rad. Default: standing gains (Section 3).
        desired_damping: B_d [x, y], N·m·s/rad.
        discretization: the law's form (``AdmittanceParams.discretization``).
        period_s: control period T of every block, s.
        delay_ticks: sensor delay, control periods.
        pendulum_params: the plant (default ``ReducedPendulumParams()``).
        admittance_params: the other controller fields (default ``AdmittanceParams()``); its
            gains and discretisation are replaced by the arguments.

    Returns:
        Dict: ``"period_s"``, ``"discretization"``, ``"delay_ticks"``, ``"spectral_radius"`` (of the
        whole loop, per tick), ``"axis_coupling"`` (``AxisBlocks``), and per axis ``"x"``, ``"y"`` a
        dict with ``"eigenvalues"`` (complex, per tick, largest modulus first),
        ``"spectral_radius"``, ``"desired_poles_s"`` (rad/s, slowest first), ``"desired_poles_z"``
        (per tick), ``"matched_eigenvalues"`` (per tick, one per desired pole) and
        ``"pole_distance_rad_s"`` (|log(z)/T − s| per desired pole, rad/s).
    """
    pendulum_params, admittance_params = _Params(
        pendulum_params, admittance_params, desired_stiffness=list(desired_stiffness),
        desired_damping=list(desired_damping), discretization=discretization)
    diagram = MakeReducedLoop(pendulum_params, admittance_params, period_s, delay_ticks)
    A, _ = LinearizeDiscrete(diagram, Equilibrium(diagram))
    blocks = AxisBlocks(A, StateAxes(diagram))
    result = {"period_s": float(period_s), "discretization": discretization,
              "delay_ticks": int(delay_ticks),
              "spectral_radius": float(np.max(np.abs(np.linalg.eigvals(A)))),
              "axis_coupling": blocks["coupling"]}
    for k, axis in enumerate(AXES):
        z = np.linalg.eigvals(blocks[axis])
        z = z[np.argsort(-np.abs(z))]
        s_desired, z_desired = DesiredPoles(pendulum_params.inertia_kgm2,
                                            admittance_params.desired_stiffness[k],
                                            admittance_params.desired_damping[k], period_s)
        s_closed = ContinuousEquivalent(z, period_s)
        nearest = [int(np.argmin(np.abs(s_closed - s))) for s in s_desired]
        result[axis] = {
            "eigenvalues": z, "spectral_radius": float(np.max(np.abs(z))),
            "desired_poles_s": s_desired, "desired_poles_z": z_desired,
            "matched_eigenvalues": z[nearest],
            "pole_distance_rad_s": np.abs(s_closed[nearest] - s_desired)}
    return result
