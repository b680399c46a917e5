"""Linearised stability of the stabiliser: the reduced model of Fig. 2 closed with the admittance law.

Closed loops here are difference equations x(i+1) = f(x(i)): every block updates once per control
period T with the same period (DESIGN.md §3), so one call of ``EvalUniquePeriodicDiscreteUpdate`` is
one tick of the whole loop. They are linearised by AutoDiff of that update on ``ToAutoDiffXd()`` of
the diagram (DESIGN.md §6; Drake's ``Linearize`` refuses several discrete state groups) and
cross-checked by central finite differences.

Contents:
    - ``MakeReducedLoop``: ``ReducedPendulum`` + ``AdmittanceController`` (+ an optional sensor delay,
      ``DelayLine``).
    - ``LinearizeDiscrete``, ``LinearizeDiscreteFD``, ``Equilibrium``: the one-tick Jacobian and the
      fixed point it is taken at.
    - ``ReducedEigenvalues``: closed-loop eigenvalues per axis beside the poles of the desired
      spring-damper I s² + B_d s + K_d = 0 (eq. 3) mapped to discrete time, z = exp(s T).
    - ``StabilityMap``, ``PlotStabilityMaps``: spectral radius over (K_d, B_d) per period and delay.
    - ``WrongActionSpectralRadius``: Fig. 5's argument (steering q0 by the foot inclination during
      under-actuation) as the spectral radius of a small linear model.

An eigenvalue z of the one-tick map corresponds to the continuous pole s = log(z)/T; the loop is
stable when the spectral radius max|z| is below 1.

What it shows (1 ms, tests/test_analysis.py pins the numbers): with eq. 1's damper across the spring
(the ``ReducedPendulum`` default) the consistent and measured forms are stable at the standing gains
(0.9973 per tick on both axes) and about y at the walking gains, but not about x at the walking gains
(B_d = 400: a growing ~350 Hz pair, 1.0056); their slow poles sit near the spring-damper with
B_d − B rather than B_d, because eq. 5 leaves out eq. 1's B θ̇_d. With the damper on the link (the
model eq. 5 inverts exactly) both gain sets are stable and the poles converge to eq. 3's as T → 0.
The literal form (eqs. 10-11) grows at ~5 1/s whatever the period; the consistent form does not
survive one tick of sensor delay, the measured form survives five.
"""


import copy
import math

import numpy as np
from pydrake.autodiffutils import ExtractGradient, ExtractValue, InitializeAutoDiff
from pydrake.systems.framework import DiagramBuilder, LeafSystem_
from pydrake.systems.primitives import ConstantVectorSource, Demultiplexer, LinearSystem
from pydrake.systems.scalar_conversion import TemplateSystem

from coman_drake._systems import CheckPeriod, DeclareTickCache, DeclareTickUpdate, ReadInput, ReadState
from coman_drake.admittance_controller import AdmittanceController, AdmittanceParams
from coman_drake.reduced_model import ReducedPendulum, ReducedPendulumParams

#: Paper, Section 3: (K_d [x, y] in N·m/rad, B_d [x, y] in N·m·s/rad) for standing ...
STANDING_GAINS = ([225.0, 110.0], [135.0, 50.0])
#: ... and for walking in place.
WALKING_GAINS = ([800.0, 110.0], [400.0, 80.0])

#: Control periods (s) and sensor delays (ticks) of the stability maps (issue 5).
MAP_PERIODS_S = (0.001, 0.002, 0.005, 0.01)
MAP_DELAYS_TICKS = (0, 1, 2, 3, 4, 5)

#: Foot geometry for ``WrongActionSpectralRadius`` (coman_facts.md, "recommended foot"): the ankle
#: axis is 0.09 m above the sole, 0.06 m in front of the heel and 0.05 m from the sides.
ANKLE_HEIGHT_M = 0.09
EDGE_DISTANCE_M = {"x": 0.05, "y": 0.06}

_AXES = ("x", "y")


def _Axis(axis) -> int:
    """0 for ``"x"``/0, 1 for ``"y"``/1; ValueError otherwise."""
    if axis in ("x", 0):
        return 0
    if axis in ("y", 1):
        return 1
    raise ValueError(f"axis = {axis!r}: accepted values 'x', 'y'")


# --- a sensor delay line ---------------------------------------------------------------------------

@TemplateSystem.define("DelayLine_")
def DelayLine_(T):
    """The delay line, templated on the scalar type T (float, AutoDiffXd)."""

    class Impl(LeafSystem_[T]):
        """Pure delay of a vector signal by a whole number of control periods.

        Input port:
            u (size): the signal, any unit.

        Output port:
            delayed (size): u(i − ticks), a function of the state only; ``initial_value`` until
                ``ticks`` samples have been taken.

        Discrete state (one group, updated every ``period_s``): [u(i−1), u(i−2), ..., u(i−ticks)],
        ``initial_value`` in every slot by default. ``state_names()`` are ``"u<j>_d<k>"`` for
        component j of the sample k ticks old.

        Args:
            size: signal dimension (>= 1).
            ticks: delay in control periods (>= 1).
            period_s: control period T, s.
            component_axes: optional, per component, the axis ``"x"``/``"y"`` (or None) the component
                belongs to, for splitting the linearised loop by axis (``StateAxes``).
            initial_value: optional (size), the signal assumed before the first sample (default
                zeros), e.g. the upright COM, so that a loop at rest starts at its fixed point.
        """

        def _construct(self, size, ticks, period_s=0.001, component_axes=None, initial_value=None,
                       converter=None):
            LeafSystem_[T].__init__(self, converter)
            if not (isinstance(size, (int, np.integer)) and size >= 1):
                raise ValueError(f"size = {size!r}: must be an integer in [1, inf)")
            if not (isinstance(ticks, (int, np.integer)) and ticks >= 1):
                raise ValueError(f"ticks = {ticks!r}: must be an integer in [1, inf)")
            axes = tuple(component_axes) if component_axes is not None else (None,) * size
            if len(axes) != size or any(a not in (None, "x", "y") for a in axes):
                raise ValueError(f"component_axes = {component_axes!r}: {size} entries of 'x', 'y' "
                                 f"or None")
            self._size, self._ticks, self._axes = int(size), int(ticks), axes
            initial = np.zeros(self._size) if initial_value is None else np.asarray(
                initial_value, dtype=float).reshape(-1)
            if initial.shape != (self._size,) or not np.all(np.isfinite(initial)):
                raise ValueError(f"initial_value = {initial_value!r}: {size} finite numbers")
            self._initial = initial
            self._period_s = CheckPeriod(period_s)
            self._u = self.DeclareVectorInputPort("u", self._size)
            n = self._size * self._ticks
            self._state_index = self.DeclareDiscreteState(np.tile(initial, self._ticks))
            self._names = tuple(f"u{j}_d{k}" for k in range(1, self._ticks + 1)
                                for j in range(self._size))
            self.DeclareVectorOutputPort("delayed", self._size, self._CalcDelayed,
                                         prerequisites_of_calc={self.xd_ticket()})
            self._tick = DeclareTickCache(self, "tick", n, self._CalcNext, T)
            DeclareTickUpdate(self, self._period_s, self._tick, self._state_index, 0, n)

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other._size, other._ticks, other._period_s, other._axes,
                            other._initial, converter=converter)

        def state_names(self) -> tuple:
            """Names of the discrete state entries, in order."""
            return self._names

        def state_axes(self) -> tuple:
            """Per state entry, the axis ``"x"``/``"y"`` of its component, or None."""
            return self._axes * self._ticks

        def _CalcDelayed(self, context, output):
            output.SetFromVector(ReadState(context, self._state_index)[-self._size:])

        def _CalcNext(self, context):
            x = ReadState(context, self._state_index)
            return np.concatenate([ReadInput(self._u, context), x[:-self._size]])

    return Impl


DelayLine = DelayLine_[None]

#: Which pendulum axis each component of the delayed signals belongs to (q_y moves the COM along x).
_WRENCH_AXES = ("x", "y", None, None, None, None)
_COM_AXES = ("y", "x", None)


# --- the reduced loop ------------------------------------------------------------------------------

def MakeReducedLoop(pendulum_params: ReducedPendulumParams = None,
                    admittance_params: AdmittanceParams = None, period_s: float = 0.001,
                    sensor_delay_ticks: int = 0, equilibrium_rad=(0.0, 0.0),
                    terrain_inclination_rad=None):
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

    Returns:
        The Diagram (named "reduced_loop") with input port ``external_torque`` (2, N·m, on the
        pendulum) and output ports ``angle`` (q, rad), ``pendulum_angle`` (θ_d, rad),
        ``resultant_torque`` (τ of eq. 24, N·m) and ``com_position`` (eq. 25, m).
    """
    pendulum_params = ReducedPendulumParams() if pendulum_params is None else pendulum_params
    admittance_params = AdmittanceParams() if admittance_params is None else admittance_params
    period_s = CheckPeriod(period_s)
    if isinstance(sensor_delay_ticks, bool) or not (
            isinstance(sensor_delay_ticks, (int, np.integer)) and sensor_delay_ticks >= 0):
        raise ValueError(f"sensor_delay_ticks = {sensor_delay_ticks!r}: must be an integer in [0, inf)")
    alpha = pendulum_params.slope_rad if terrain_inclination_rad is None else terrain_inclination_rad
    builder = DiagramBuilder()
    pendulum = builder.AddNamedSystem("pendulum", ReducedPendulum(pendulum_params, period_s))
    controller = builder.AddNamedSystem("admittance",
                                        AdmittanceController(admittance_params, period_s))
    equilibrium = builder.AddNamedSystem(
        "equilibrium", ConstantVectorSource(np.asarray(equilibrium_rad, dtype=float)))
    terrain = builder.AddNamedSystem("terrain_inclination",
                                     ConstantVectorSource(np.asarray(alpha, dtype=float)))
    builder.Connect(equilibrium.get_output_port(), controller.GetInputPort("equilibrium"))
    builder.Connect(terrain.get_output_port(), controller.GetInputPort("terrain_inclination"))
    _ConnectMeasurements(builder, pendulum, controller, period_s, sensor_delay_ticks)
    builder.ExportInput(pendulum.GetInputPort("external_torque"), "external_torque")
    builder.ExportOutput(pendulum.GetOutputPort("angle"), "angle")
    for name in ("pendulum_angle", "resultant_torque", "com_position"):
        builder.ExportOutput(controller.GetOutputPort(name), name)
    diagram = builder.Build()
    diagram.set_name("reduced_loop")
    return diagram


def _ConnectMeasurements(builder, pendulum, controller, period_s, delay_ticks):
    """Wires pendulum -> controller (optionally through delay lines) and θ_d back."""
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
    if has_com:
        builder.Connect(com, controller.GetInputPort("com_measured"))
    builder.Connect(controller.GetOutputPort("pendulum_angle"),
                    pendulum.GetInputPort("pendulum_angle_reference"))


# --- discrete state of a diagram -------------------------------------------------------------------

def _Flatten(values) -> np.ndarray:
    """All groups of a DiscreteValues as one vector (float or AutoDiffXd)."""
    groups = [values.get_vector(i).CopyToVector() for i in range(values.num_groups())]
    return np.concatenate(groups) if groups else np.zeros(0)


def GetDiscreteState(context) -> np.ndarray:
    """The whole discrete state of a (diagram) context as one vector, groups in order."""
    return _Flatten(context.get_discrete_state())


def SetDiscreteState(context, x):
    """Sets the whole discrete state of a (diagram) context from one vector, groups in order."""
    values = context.get_discrete_state()
    start = 0
    for i in range(values.num_groups()):
        size = values.get_vector(i).size()
        context.SetDiscreteState(i, x[start:start + size])
        start += size
    if start != len(x):
        raise ValueError(f"discrete state has {start} entries, got {len(x)}")


def _DiscreteGroupSizes(system, context=None) -> list:
    """Sizes of the discrete state groups of a system (its default context, or ``context``)."""
    context = system.CreateDefaultContext() if context is None else context
    return [context.get_discrete_state(i).size() for i in range(context.num_discrete_state_groups())]


def _StatefulSystems(diagram) -> list:
    """(system, number of discrete state entries) in the order of the diagram context's groups.

    Checked against the diagram's own groups: a DiagramContext lists its subsystems' groups in
    subsystem order, which is the order of ``GetSystems()``.
    """
    systems, sizes = [], []
    for system in diagram.GetSystems():
        group_sizes = _DiscreteGroupSizes(system)
        if group_sizes:
            systems.append((system, sum(group_sizes)))
            sizes += group_sizes
    if sizes != _DiscreteGroupSizes(diagram):
        raise RuntimeError(f"{diagram.get_name()}: subsystem discrete groups {sizes} do not match "
                           f"the diagram's {_DiscreteGroupSizes(diagram)}")
    return systems


def StateLabels(diagram) -> list:
    """Names of the diagram's discrete state entries, ``"<system>/<entry>"``, in the context's order.

    Systems with a ``state_names()`` method name their entries; others get ``"x<k>"``.
    """
    labels = []
    for system, size in _StatefulSystems(diagram):
        names = system.state_names() if hasattr(system, "state_names") else [f"x{k}" for k in range(size)]
        if len(names) != size:
            raise RuntimeError(f"{system.get_name()}: {len(names)} state names for {size} entries")
        labels += [f"{system.get_name()}/{name}" for name in names]
    return labels


def StateAxes(diagram, axes_by_system=None) -> list:
    """Per discrete state entry, the axis ``"x"``/``"y"`` it belongs to, or None.

    Entries named ``..._x``/``..._y`` (``ReducedPendulum``, ``AdmittanceController``) take that axis;
    ``DelayLine`` entries the axis of their component; other systems' entries the tuple given in
    ``axes_by_system[name]`` (one per entry), else None (e.g. the controller's ``initialised`` flag).
    """
    axes_by_system = axes_by_system or {}
    axes = []
    for system, size in _StatefulSystems(diagram):
        if system.get_name() in axes_by_system:
            entry_axes = tuple(axes_by_system[system.get_name()])
        elif hasattr(system, "state_axes"):
            entry_axes = system.state_axes()
        elif hasattr(system, "state_names"):
            entry_axes = tuple(name[-1] if name[-2:] in ("_x", "_y") else None
                               for name in system.state_names())
        else:
            entry_axes = (None,) * size
        if len(entry_axes) != size:
            raise RuntimeError(f"{system.get_name()}: {len(entry_axes)} axes for {size} entries")
        axes += list(entry_axes)
    return axes


# --- linearisation ---------------------------------------------------------------------------------

class _DiscreteMap:
    """x -> f(x), one tick of a closed diagram, in float and (lazily) in AutoDiffXd."""

    def __init__(self, diagram, context):
        self._diagram = diagram
        self._context = context.Clone()
        self._ad_diagram = None
        self._ad_context = None

    def Step(self, x) -> np.ndarray:
        """f(x) with every other part of the context as given."""
        SetDiscreteState(self._context, np.asarray(x, dtype=float))
        return _Flatten(self._diagram.EvalUniquePeriodicDiscreteUpdate(self._context))

    def Jacobian(self, x):
        """(∂f/∂x at x, f(x)) by AutoDiff."""
        if self._ad_diagram is None:
            self._ad_diagram = self._diagram.ToAutoDiffXd()
            self._ad_context = self._ad_diagram.CreateDefaultContext()
            self._ad_context.SetTimeStateAndParametersFrom(self._context)
            if self._diagram.num_input_ports() > 0:
                self._ad_diagram.FixInputPortsFrom(self._diagram, self._context, self._ad_context)
        x = np.asarray(x, dtype=float)
        SetDiscreteState(self._ad_context, InitializeAutoDiff(x).reshape(-1))
        fx = _Flatten(self._ad_diagram.EvalUniquePeriodicDiscreteUpdate(self._ad_context))
        # Entries that do not depend on x (the constant 'initialised' flag) carry no derivatives;
        # ExtractGradient reads them as zero rows.
        return ExtractGradient(fx), ExtractValue(fx).reshape(-1)


def LinearizeDiscrete(diagram, context):
    """Jacobian of the diagram's unique periodic discrete update w.r.t. its whole discrete state.

    AutoDiff route of DESIGN.md §6: ``diagram.ToAutoDiffXd()``, the AutoDiff context set from the
    float one (time, state, parameters, fixed inputs), the discrete state seeded with
    ``InitializeAutoDiff``, ``EvalUniquePeriodicDiscreteUpdate``, ``ExtractGradient``. Drake's
    ``Linearize`` is not used (it aborts on several discrete state groups).

    Args:
        diagram: a Diagram whose systems all update with one period (a difference equation).
        context: its float context at the operating point (inputs, if any, fixed).

    Returns:
        (A, x0): A (n × n; entry (i, j) in units of x_i per unit of x_j, per tick) with
        x(i+1) − f(x0) ≈ A (x(i) − x0); x0 (n), the discrete state of ``context`` (groups in
        order, see ``StateLabels``).
    """
    x0 = GetDiscreteState(context)
    A, _ = _DiscreteMap(diagram, context).Jacobian(x0)
    return A, x0


def LinearizeDiscreteFD(diagram, context, h: float = 1e-6):
    """The Jacobian of ``LinearizeDiscrete`` by central finite differences (for cross-checks).

    Args:
        diagram: as for ``LinearizeDiscrete``.
        context: its float context at the operating point.
        h: perturbation of each state entry, in the entry's unit (rad, rad/s, N·m, ...).

    Returns:
        (A, x0) as ``LinearizeDiscrete``; column j is (f(x0 + h e_j) − f(x0 − h e_j)) / (2h).
    """
    x0 = GetDiscreteState(context)
    step = _DiscreteMap(diagram, context).Step
    columns = [(step(x0 + h * e) - step(x0 - h * e)) / (2.0 * h) for e in np.eye(x0.size)]
    return np.column_stack(columns) if columns else np.zeros((0, 0)), x0


def Equilibrium(diagram, context=None, warmup_ticks: int = 1, tol: float = 1e-12,
                max_iterations: int = 20):
    """A float context at the loop's fixed point x* = f(x*), initialised blocks included.

    Starts from ``context`` (default: the diagram's default context, at rest: q = θ_d = 0), fixes any
    unconnected diagram input to zero, runs ``warmup_ticks`` ticks so that every block has passed
    its first tick (one is enough for the admittance controller: its ``initialised`` flag is then
    1 and its memories hold the current inputs), then Newton steps x ← x − (A − I)⁺ (f(x) − x) with
    the AutoDiff Jacobian A. Newton also finds the fixed point of an unstable loop (the literal
    discretisation, or any form with a sensor delay), where a long warm-up would diverge.

    Args:
        diagram: a closed loop (difference equation).
        context: its float context to start from, or None. Not modified.
        warmup_ticks: ticks simulated before the Newton steps (>= 1; keep it small for unstable
            loops).
        tol: convergence on max|f(x) − x| (state units).
        max_iterations: Newton steps allowed.

    Returns:
        The float context (a new one) at the fixed point.

    Raises:
        RuntimeError: no fixed point within ``max_iterations``.
    """
    context = diagram.CreateDefaultContext() if context is None else context.Clone()
    for i in range(diagram.num_input_ports()):
        port = diagram.get_input_port(i)
        if not port.HasValue(context):
            port.FixValue(context, np.zeros(port.size()))
    discrete_map = _DiscreteMap(diagram, context)
    x = GetDiscreteState(context)
    for _ in range(max(1, int(warmup_ticks))):
        x = discrete_map.Step(x)
    for _ in range(max_iterations + 1):
        residual = discrete_map.Step(x) - x
        if np.max(np.abs(residual), initial=0.0) <= tol:
            SetDiscreteState(context, x)
            return context
        A, _ = discrete_map.Jacobian(x)
        if not np.all(np.isfinite(A)):
            raise RuntimeError("Equilibrium: the Jacobian is not finite at the warm-up state")
        x = x - np.linalg.lstsq(A - np.eye(x.size), residual, rcond=None)[0]
    raise RuntimeError(f"Equilibrium: no fixed point after {max_iterations} Newton steps "
                       f"(residual {np.max(np.abs(residual)):.3g})")


# --- eigenvalues of the reduced loop ---------------------------------------------------------------

def _Params(pendulum_params, admittance_params, **changes):
    """Copies of the parameters (defaults when None), the admittance's fields replaced by ``changes``."""
    pendulum_params = ReducedPendulumParams() if pendulum_params is None else copy.deepcopy(
        pendulum_params)
    admittance_params = AdmittanceParams() if admittance_params is None else copy.deepcopy(
        admittance_params)
    for field, value in changes.items():
        setattr(admittance_params, field, value)
    admittance_params.Validate()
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
    for k, axis in enumerate(_AXES):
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


# --- stability maps --------------------------------------------------------------------------------

def StabilityMap(desired_stiffness_grid, desired_damping_grid, period_s: float = 0.001,
                 delay_ticks: int = 0, discretization: str = "consistent", axis="y",
                 pendulum_params: ReducedPendulumParams = None,
                 admittance_params: AdmittanceParams = None) -> np.ndarray:
    """Spectral radius of one axis of the reduced loop over a (K_d, B_d) grid.

    The other axis keeps the gains of ``admittance_params`` (it does not change this axis's
    eigenvalues at the upright equilibrium: the axes are decoupled there).

    Args:
        desired_stiffness_grid: K_d values, N·m/rad (> 0).
        desired_damping_grid: B_d values, N·m·s/rad (>= 0).
        period_s: control period T, s.
        delay_ticks: sensor delay, control periods.
        discretization: the law's form (``AdmittanceParams.discretization``).
        axis: ``"x"`` or ``"y"``.
        pendulum_params: the plant (default ``ReducedPendulumParams()``).
        admittance_params: the other controller fields (default ``AdmittanceParams()``).

    Returns:
        Array of shape (len(desired_damping_grid), len(desired_stiffness_grid)): the spectral radius
        per tick at [i, j] = (B_d[i], K_d[j]); NaN where the law is undefined (the literal and rigid
        forms need K_d T + B_d − B > 0, eq. 10).
    """
    k = _Axis(axis)
    base_p, base_a = _Params(pendulum_params, admittance_params, discretization=discretization)
    rho = np.full((len(desired_damping_grid), len(desired_stiffness_grid)), np.nan)
    for i, damping in enumerate(desired_damping_grid):
        for j, stiffness in enumerate(desired_stiffness_grid):
            params = copy.deepcopy(base_a)
            params.desired_stiffness[k] = float(stiffness)
            params.desired_damping[k] = float(damping)
            try:
                diagram = MakeReducedLoop(base_p, params, period_s, delay_ticks)
            except ValueError:
                uses_eq10 = params.enabled and (params.discretization == "paper" or not params.elastic)
                if not uses_eq10:
                    raise
                continue  # eq. 10's denominator K_d T + B_d − B <= 0: undefined, left NaN
            A, _ = LinearizeDiscrete(diagram, Equilibrium(diagram))
            block = AxisBlocks(A, StateAxes(diagram))[_AXES[k]]
            rho[i, j] = np.max(np.abs(np.linalg.eigvals(block)))
    return rho


#: Default (K_d, B_d) grids of ``PlotStabilityMaps`` per axis, N·m/rad and N·m·s/rad.
MAP_GRIDS = {"x": (np.linspace(50.0, 1200.0, 12), np.linspace(10.0, 600.0, 12)),
             "y": (np.linspace(10.0, 300.0, 12), np.linspace(5.0, 150.0, 12))}


def PlotStabilityMaps(path, axis="y", discretization: str = "consistent",
                      desired_stiffness_grid=None, desired_damping_grid=None,
                      periods_s=MAP_PERIODS_S, delays_ticks=MAP_DELAYS_TICKS,
                      pendulum_params: ReducedPendulumParams = None,
                      admittance_params: AdmittanceParams = None):
    """Writes a PNG of stability maps over (K_d, B_d): one panel per control period and sensor delay.

    Each panel shows σ = ln(ρ)/T (1/s; ρ the spectral radius per tick, so σ < 0 is stable and σ is
    comparable across periods; the colours saturate at ±10 1/s), the stability boundary ρ = 1 as a
    black line, and the paper's standing (circle) and walking (square) gains of the axis. Grey: the
    law is undefined.

    Args:
        path: output file (PNG), str or path-like.
        axis: ``"x"`` or ``"y"``.
        discretization: the law's form (``AdmittanceParams.discretization``).
        desired_stiffness_grid: K_d values, N·m/rad; default ``MAP_GRIDS[axis][0]``.
        desired_damping_grid: B_d values, N·m·s/rad; default ``MAP_GRIDS[axis][1]``.
        periods_s: control periods, s (columns); default 1, 2, 5, 10 ms.
        delays_ticks: sensor delays, control periods (rows); default 0-5.
        pendulum_params: the plant (default ``ReducedPendulumParams()``).
        admittance_params: the other controller fields (default ``AdmittanceParams()``).

    Returns:
        ``(path, maps)``: the path written and a dict {(period_s, delay_ticks): spectral radius
        array as ``StabilityMap`` returns it}.
    """
    from matplotlib.figure import Figure  # no pyplot: no global backend state (Agg renders the PNG)

    k = _Axis(axis)
    stiffness = np.asarray(MAP_GRIDS[_AXES[k]][0] if desired_stiffness_grid is None
                           else desired_stiffness_grid, dtype=float)
    damping = np.asarray(MAP_GRIDS[_AXES[k]][1] if desired_damping_grid is None
                         else desired_damping_grid, dtype=float)
    maps = {}
    rows, cols = len(delays_ticks), len(periods_s)
    figure = Figure(figsize=(3.0 * cols + 1.5, 2.3 * rows + 0.8), layout="constrained")
    panels = figure.subplots(rows, cols, squeeze=False, sharex=True, sharey=True)
    limit = 10.0  # 1/s: the slow poles of the stable loops lie within a few 1/s of 0
    mesh = None
    for r, delay in enumerate(delays_ticks):
        for c, period in enumerate(periods_s):
            rho = StabilityMap(stiffness, damping, period, delay, discretization, axis,
                               pendulum_params, admittance_params)
            maps[(float(period), int(delay))] = rho
            sigma = np.clip(np.log(rho) / period, -limit, limit)
            panel = panels[r, c]
            panel.set_facecolor("0.8")
            mesh = panel.pcolormesh(stiffness, damping, np.ma.masked_invalid(sigma), cmap="RdBu_r",
                                    vmin=-limit, vmax=limit, shading="nearest")
            if np.nanmin(rho) < 1.0 < np.nanmax(rho):
                panel.contour(stiffness, damping, np.ma.masked_invalid(rho), levels=[1.0],
                              colors="k", linewidths=1.0)
            for gains, marker in ((STANDING_GAINS, "o"), (WALKING_GAINS, "s")):
                panel.plot(gains[0][k], gains[1][k], marker, mfc="none", mec="k", ms=6)
            panel.set_title(f"T = {period * 1e3:g} ms, delay {delay}", fontsize=9)
            if r == rows - 1:
                panel.set_xlabel(f"K_d,{_AXES[k]} [N·m/rad]")
            if c == 0:
                panel.set_ylabel(f"B_d,{_AXES[k]} [N·m·s/rad]")
    figure.suptitle(f"Reduced loop, axis {_AXES[k]}, '{discretization}' form: "
                    f"σ = ln(spectral radius)/T [1/s] (black: ρ = 1)")
    figure.colorbar(mesh, ax=panels, shrink=0.5, label="σ = ln ρ / T [1/s] (< 0 stable)")
    figure.savefig(path, dpi=110)
    return path, maps


# --- Fig. 5: the wrong action during under-actuation -----------------------------------------------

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
    d = EDGE_DISTANCE_M[_AXES[_Axis(axis)]] if edge_distance_m is None else float(edge_distance_m)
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
    k = _Axis(axis)
    lever = FootTiltParams(axis, edge_distance_m, ankle_height_m, foot_inertia_kgm2, pendulum_params)
    _, admittance_params = _Params(None, admittance_params, discretization=discretization)
    result = {"axis": _AXES[k], "discretization": discretization, "period_s": float(period_s),
              "filter_hz": float(filter_hz), "lever_inertia_kgm2": lever.inertia_kgm2,
              "lever_stiffness_Nm_per_rad": lever.mass_kg * lever.gravity_mps2 * lever.length_m}
    J, k_tilt = lever.inertia_kgm2, result["lever_stiffness_Nm_per_rad"]
    B = lever.physical_damping[k] if lever.damper == "on_link" else 0.0
    result["predicted_growth_rate_1_per_s"] = (-B + math.sqrt(B * B + 4.0 * J * k_tilt)) / (2.0 * J)
    for action, key in (("wrong", "wrong_action"), ("held", "held_estimate")):
        diagram = MakeFootTiltLoop(action, lever, admittance_params, period_s, filter_hz)
        A, _ = LinearizeDiscrete(diagram, Equilibrium(diagram))
        axes = StateAxes(diagram, {"estimate_filter": _AXES})
        z = np.linalg.eigvals(AxisBlocks(A, axes)[_AXES[k]])
        z = z[np.argsort(-np.abs(z))]
        real = z[np.abs(z.imag) <= 1e-12 * np.maximum(1.0, np.abs(z))].real
        result[key] = float(np.abs(z[0]))
        result[f"{key}_tilt_mode"] = float(np.max(real))
        result[f"{key}_eigenvalues"] = z
    result["wrong_action_growth_rate_1_per_s"] = math.log(result["wrong_action_tilt_mode"]) / period_s
    return result


__all__ = [
    "ANKLE_HEIGHT_M", "AxisBlocks", "ContinuousEquivalent", "DelayLine", "DelayLine_",
    "DesiredPoles", "EDGE_DISTANCE_M", "Equilibrium", "FootTiltParams", "GetDiscreteState",
    "LinearizeDiscrete", "LinearizeDiscreteFD", "MAP_DELAYS_TICKS", "MAP_GRIDS", "MAP_PERIODS_S",
    "MakeFootTiltLoop", "MakeReducedLoop", "PlotStabilityMaps", "ReducedEigenvalues",
    "SetDiscreteState", "STANDING_GAINS", "StabilityMap", "StateAxes", "StateLabels",
    "WALKING_GAINS", "WrongActionSpectralRadius",
]


def _ModeTable(A, period_s, labels, count=8, neutral_tol=1e-6):
    """The ``count`` eigenvalues of largest modulus that are not neutral (|λ − 1| > tol), as
    frequency (Hz), damping ratio and the state entries with the largest eigenvector share.
    """
    evals, evecs = np.linalg.eig(A)
    keep = np.nonzero(np.abs(evals - 1.0) > neutral_tol)[0]
    order = keep[np.argsort(-np.abs(evals[keep]))]
    modes, seen = [], set()
    for i in order:
        lam = evals[i]
        key = (round(lam.real, 9), round(abs(lam.imag), 9))
        if key in seen:
            continue  # the conjugate of a listed pair
        seen.add(key)
        s = np.log(lam + 0j) / period_s
        wn = abs(s)
        share = np.abs(evecs[:, i])
        share = share / max(share.sum(), 1e-300)
        top = np.argsort(-share)[:3]
        modes.append({"eigenvalue": [float(lam.real), float(lam.imag)],
                      "modulus": float(abs(lam)),
                      "frequency_hz": float(abs(s.imag) / (2 * np.pi)),
                      "damping_ratio": float(-s.real / wn) if wn > 0 else None,
                      "dofs": [[labels[j], float(share[j])] for j in top]})
        if len(modes) == count:
            break
    return modes


def LinearizeFullLoop(scenario=None, settle_s: float = 1.0, h: float = 1e-6):
    """Linearises the whole closed loop (plant, sensors, SEA and every Fig. 7 block) about quiet
    standing, by AutoDiff of its discrete update and by central finite differences.

    Args:
        scenario: the scenario (default: flat, still platform, the package defaults).
        settle_s: simulated time before linearising (s), so the operating point is at rest.
        h: finite-difference step (state units).

    Returns:
        dict with ``state_dim``, ``spectral_radius`` (finite differences) and
        ``spectral_radius_autodiff``, ``autodiff_vs_fd_rel_err`` (whole matrix),
        ``autodiff_vs_fd_rel_err_by_system`` (rows of each system, waist quaternion columns
        excluded), ``dominant_modes`` (of the finite-difference matrix), ``labels`` and the two
        matrices ``A_autodiff``, ``A_fd``. The finite differences are consistent for h from 1e-4
        to 1e-7; the AutoDiff rows of the plant and of the sensors' sampled reaction forces (the
        derivatives through the contact solver) do not yet agree with them (README).
    """
    from pydrake.systems.analysis import Simulator

    from coman_drake.diagram import MakeStabilizationDiagram, SetInitialState
    from coman_drake.scenario import Scenario

    scenario = Scenario(duration_s=settle_s) if scenario is None else scenario
    diagram = MakeStabilizationDiagram(scenario)
    context = diagram.CreateDefaultContext()
    SetInitialState(diagram, context, scenario)
    simulator = Simulator(diagram, context)
    simulator.Initialize()
    simulator.AdvanceTo(settle_s)
    A_ad, _ = LinearizeDiscrete(diagram, context)
    A_fd, _ = LinearizeDiscreteFD(diagram, context, h)
    labels = StateLabels(diagram)
    cols = [j for j, name in enumerate(labels) if not name.startswith("plant/x") or
            int(name.split("/x")[1]) >= 4]  # drop the waist quaternion (first four plant entries)
    by_system = {}
    for system in dict.fromkeys(name.split("/")[0] for name in labels):
        rows = [i for i, name in enumerate(labels) if name.startswith(system + "/")]
        ref = np.linalg.norm(A_fd[np.ix_(rows, cols)])
        by_system[system] = float(np.linalg.norm((A_ad - A_fd)[np.ix_(rows, cols)]) / max(ref, 1e-12))
    return {
        "state_dim": int(A_fd.shape[0]),
        "spectral_radius": float(np.max(np.abs(np.linalg.eigvals(A_fd)))),
        "spectral_radius_autodiff": float(np.max(np.abs(np.linalg.eigvals(A_ad)))),
        "autodiff_vs_fd_rel_err": float(np.linalg.norm(A_ad - A_fd) / np.linalg.norm(A_fd)),
        "autodiff_vs_fd_rel_err_by_system": by_system,
        "dominant_modes": _ModeTable(A_fd, scenario.control_period_s, labels),
        "labels": labels, "A_autodiff": A_ad, "A_fd": A_fd,
    }
