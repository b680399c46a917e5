"""The one-tick Jacobian of a closed loop: AutoDiff of ``EvalUniquePeriodicDiscreteUpdate`` on
``ToAutoDiffXd()`` of the diagram (DESIGN.md §6), central finite differences beside it, the fixed
point it is taken at, and the Drake 1.51 workaround ``CopyPdControllerGains``.
"""


import numpy as np
from pydrake.autodiffutils import ExtractGradient, ExtractValue, InitializeAutoDiff
from pydrake.multibody.plant import MultibodyPlant

from coman_drake.analysis.state import GetDiscreteState, SetDiscreteState, _Flatten


def CopyPdControllerGains(diagram, converted) -> list:
    """Gives the scalar-converted copy of a diagram the PD gains of its plants' joint actuators.

    Drake 1.51 drops them: after ``ToAutoDiffXd()`` every ``JointActuator`` of a MultibodyPlant
    reports ``has_controller() == False``, so the plant's implicit PD controllers (here the tilting
    platform's two motors, kp = 2e5 N·m/rad) silently vanish from the converted plant and AutoDiff
    differentiates a different system (measured on a one-joint plant: ∂v'/∂q = 0 instead of
    −51.5 1/s; in the closed loop the plant rows were 5 % off, the F/T rows 10 %). The
    gains can be set again on the converted plant before its context is made; afterwards the
    AutoDiff update equals the float one and its Jacobian matches central differences to 1e-9.

    Args:
        diagram: the float Diagram (or a MultibodyPlant).
        converted: ``diagram.ToAutoDiffXd()`` (or any scalar conversion), no context made yet.

    Returns:
        The names of the actuators whose gains were restored.
    """
    pairs = [(diagram, converted)] if isinstance(diagram, MultibodyPlant) else zip(
        diagram.GetSystems(), converted.GetSystems())
    restored = []
    for system, copy_ in pairs:
        if not isinstance(system, MultibodyPlant):
            continue
        if system.get_name() != copy_.get_name():
            raise RuntimeError(f"scalar conversion reordered the systems ({system.get_name()} vs "
                               f"{copy_.get_name()})")
        for index in system.GetJointActuatorIndices():
            actuator = system.get_joint_actuator(index)
            target = copy_.get_joint_actuator(index)
            if actuator.has_controller() and not target.has_controller():
                target.set_controller_gains(actuator.get_controller_gains())
                restored.append(f"{system.get_name()}/{actuator.name()}")
    return restored


class _DiscreteMap:
    """x -> f(x), one tick of a closed diagram, in float and (lazily) in AutoDiffXd."""

    def __init__(self, diagram, context):
        self._diagram = diagram
        self._context = context.Clone()
        self._ad_diagram = None
        self._ad_context = None
        self.restored_gains = []

    def Step(self, x) -> np.ndarray:
        """f(x) with every other part of the context as given."""
        SetDiscreteState(self._context, np.asarray(x, dtype=float))
        return _Flatten(self._diagram.EvalUniquePeriodicDiscreteUpdate(self._context))

    def _Seed(self, x):
        """The AutoDiff context with the discrete state x seeded as the independent variables."""
        if self._ad_diagram is None:
            self._ad_diagram = self._diagram.ToAutoDiffXd()
            self.restored_gains = CopyPdControllerGains(self._diagram, self._ad_diagram)
            self._ad_context = self._ad_diagram.CreateDefaultContext()
            self._ad_context.SetTimeStateAndParametersFrom(self._context)
            if self._diagram.num_input_ports() > 0:
                self._ad_diagram.FixInputPortsFrom(self._diagram, self._context, self._ad_context)
        x = np.asarray(x, dtype=float)
        SetDiscreteState(self._ad_context, InitializeAutoDiff(x).reshape(-1))
        return self._ad_context

    def Jacobian(self, x):
        """(∂f/∂x at x, f(x)) by AutoDiff."""
        context = self._Seed(x)
        fx = _Flatten(self._ad_diagram.EvalUniquePeriodicDiscreteUpdate(context))
        # Entries that do not depend on x (the constant 'initialised' flag) carry no derivatives;
        # ExtractGradient reads them as zero rows.
        return _Gradient(fx, len(x)), ExtractValue(fx).reshape(-1)

    def _SeedWithInput(self, x, input_name: str, u):
        """The AutoDiff context with [x; u] seeded: the discrete state x and the diagram input
        ``input_name`` fixed at u (derivatives n + m wide).
        """
        x, u = np.asarray(x, dtype=float), np.asarray(u, dtype=float).reshape(-1)
        context = self._Seed(x)
        seeded = InitializeAutoDiff(np.concatenate([x, u])).reshape(-1)
        SetDiscreteState(context, seeded[:x.size])
        self._ad_diagram.GetInputPort(input_name).FixValue(context, seeded[x.size:])
        return context, x.size

    def JacobianWithInput(self, x, input_name: str, u):
        """(∂f/∂x, ∂f/∂u, f) at (x, u) by AutoDiff, u the value of the diagram input
        ``input_name``: one tick x⁺ = f(x, u) ≈ f + A (x − x0) + B (u − u0).
        """
        context, n = self._SeedWithInput(x, input_name, u)
        fx = _Flatten(self._ad_diagram.EvalUniquePeriodicDiscreteUpdate(context))
        G = _Gradient(fx, n + len(np.atleast_1d(u)))
        return G[:, :n], G[:, n:], ExtractValue(fx).reshape(-1)

    def OutputJacobianWithInput(self, port_name: str, x, input_name: str, u):
        """(∂y/∂x, ∂y/∂u, y) at (x, u) by AutoDiff for the diagram output ``port_name``."""
        context, n = self._SeedWithInput(x, input_name, u)
        y = np.asarray(self._ad_diagram.GetOutputPort(port_name).Eval(context)).reshape(-1)
        G = _Gradient(y, n + len(np.atleast_1d(u)))
        return G[:, :n], G[:, n:], ExtractValue(y).reshape(-1)

    def OutputJacobian(self, port_name: str, x):
        """(∂y/∂x at x, y(x)) by AutoDiff for the diagram's output port ``port_name``."""
        context = self._Seed(x)
        y = np.asarray(self._ad_diagram.GetOutputPort(port_name).Eval(context)).reshape(-1)
        return _Gradient(y, len(x)), ExtractValue(y).reshape(-1)


def _Gradient(values, n) -> np.ndarray:
    """ExtractGradient with the width fixed to n (entries without derivatives read as zeros)."""
    G = ExtractGradient(values)
    if G.shape[1] == n:
        return G
    return np.zeros((len(values), n)) if G.size == 0 else G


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
