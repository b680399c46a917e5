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
    - The whole closed loop of Fig. 7 (plant, sensors, SEA, every block; 103 states):
      ``QuietStanding`` (its fixed point), ``LinearizeFullLoop`` (AutoDiff Jacobian beside
      ``LinearizeFullLoopFD``; spectrum, ``NeutralDirections``, ``FullLoopModes``),
      ``CopyPdControllerGains`` (a Drake 1.51 scalar-conversion workaround), and
      ``FitReleaseDamping`` (a simulated release fitted with ``FitPolePair``, beside the
      linearisation's prediction and the reduced model's).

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

The whole loop at quiet standing (package defaults): AutoDiff and finite differences agree to ~1e-6
(every system's rows); four eigenvalues are 1 (x, y, yaw and quaternion norm of the free robot on
the plate, which friction does not restore), every other mode is inside the unit circle (0.9999993:
a friction creep mode). The release from a sagittal push is dominated by a real pole at −2.03 1/s;
the two-pole fit of the simulated release, of the linearisation's prediction of it and of the reduced
model give effective damping ratios 1.91, 1.91 and 1.83 (lateral: 1.24, 1.24, 3.3).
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

    Systems with a ``state_names()`` method name their entries; a MultibodyPlant its state
    (``GetStateNames``: ``<joint>_q``, ``<joint>_w``, ``<body>_qw`` ..., ``<body>_vx`` ...); the
    package's sensor, SEA, terrain-estimator, attitude and COM-IK blocks by their documented state
    layouts (``_KnownStateNames``); others get ``"x<k>"``.
    """
    labels = []
    for system, size in _StatefulSystems(diagram):
        names = _KnownStateNames(system, size)
        if len(names) != size:
            raise RuntimeError(f"{system.get_name()}: {len(names)} state names for {size} entries")
        labels += [f"{system.get_name()}/{name}" for name in names]
    return labels


def _KnownStateNames(system, size) -> list:
    """State entry names of ``system`` (see ``StateLabels``)."""
    if hasattr(system, "state_names"):
        return list(system.state_names())
    from pydrake.multibody.plant import MultibodyPlant
    if isinstance(system, MultibodyPlant):
        names = list(system.GetStateNames(False))
        return names if len(set(names)) == len(names) else list(system.GetStateNames(True))
    from coman_drake.attitude_compensation import AttitudeCompensation_
    from coman_drake.com_inverse_kinematics import ComInverseKinematics_
    from coman_drake.model import LEG_JOINT_NAMES
    from coman_drake.sensors import ComanSensors_
    from coman_drake.series_elastic_actuators import COMPLIANT_INDICES, SeriesElasticActuators_
    from coman_drake.terrain_estimator import TerrainEstimator_
    compliant = [LEG_JOINT_NAMES[i] for i in COMPLIANT_INDICES]
    known = (  # (template, names) from each block's documented state layout
        (ComanSensors_, [f"ft_{side}_{c}" for side in "lr"
                         for c in ("tx", "ty", "tz", "fx", "fy", "fz")]),
        (SeriesElasticActuators_, [f"motor_q_{j}" for j in compliant]
         + [f"motor_w_{j}" for j in compliant]),
        (TerrainEstimator_, [f"{name}_{a}" for name in ("alpha_t_l", "alpha_t_r", "alpha_hat",
                                                         "alpha_hat_filtered") for a in "xy"]),
        (AttitudeCompensation_, ["torso_qw", "torso_qx", "torso_qy", "torso_qz"]),
        (ComInverseKinematics_, ["waist_x", "waist_y", "waist_z"] + [f"{j}_q" for j in
                                                                     LEG_JOINT_NAMES]),
    )
    for template, names in known:
        if isinstance(system, template[float]) and len(names) == size:
            return names
    return [f"x{k}" for k in range(size)]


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
    from pydrake.multibody.plant import MultibodyPlant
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



# --- the whole closed loop -------------------------------------------------------------------------

#: Central-difference step of the full loop's rows through the contact solver (state units; see
#: ``LinearizeFullLoopFD``). Measured at quiet standing, plant rows against AutoDiff: 6.5e-5 at
#: 1e-4, 9e-6 at 1e-5, 6e-7 at 3e-6, 2e-6 at 1e-6 (the solver's tolerance); 0.6 at 3e-4 and above.
FULL_LOOP_FD_STEP = 3e-6

#: A mode counts as neutral when |z − 1| is below this and its eigenvector lies in the span of
#: ``NeutralDirections`` (cosine above ``_NEUTRAL_ALIGNMENT``).
NEUTRAL_TOL = 1e-7
_NEUTRAL_ALIGNMENT = 0.9

#: The diagram output read as "the COM" by the mode table and the release fit (Σ_B, m).
_COM_PORT = "coman.true_com_B"


def _GroupOffsets(diagram) -> dict:
    """{system name: offset of its entries in the diagram's discrete state}."""
    offsets, start = {}, 0
    for system, size in _StatefulSystems(diagram):
        offsets[system.get_name()] = start
        start += size
    return offsets


def _FloatingQuaternions(diagram) -> list:
    """Index arrays (4) of the quaternion entries of every free body of every plant in the state."""
    from pydrake.multibody.plant import MultibodyPlant
    offsets = _GroupOffsets(diagram)
    out = []
    for system in diagram.GetSystems():
        if isinstance(system, MultibodyPlant) and system.get_name() in offsets:
            for index in sorted(system.GetFloatingBaseBodies()):
                body = system.get_body(index)
                if body.has_quaternion_dofs():
                    start = offsets[system.get_name()] + body.floating_positions_start()
                    out.append(np.arange(start, start + 4))
    return out


def NeutralDirections(diagram, context) -> tuple:
    """State directions no force of the standing loop restores, for each free body of each plant.

    A free-floating robot standing on a flat plate by friction alone can be moved rigidly along
    the plate and turned about the vertical without changing any force (SAP's friction has no
    position memory: stiction is a regularised, viscous-like law), and its quaternion's norm does
    not enter the dynamics (Drake normalises it; q' = q + T N(q) v keeps any scale at rest). Per
    free body with a quaternion, four directions of the whole discrete state: ``x`` and ``y``
    (translation, m), ``yaw`` (rotation about the world vertical through the body origin,
    dq = ½ ẑ ⊗ q per rad) and ``quaternion_norm`` (dq = q). Every other entry of the state
    (sensors, controller) is left unchanged, as the blocks see the robot relative to its feet.

    Returns:
        (R, names): R (n × k) the directions as columns, names the ``"<body>:<direction>"`` labels.
    """
    from pydrake.multibody.plant import MultibodyPlant
    offsets = _GroupOffsets(diagram)
    n = GetDiscreteState(context).size
    columns, names = [], []
    for system in diagram.GetSystems():
        if not isinstance(system, MultibodyPlant) or system.get_name() not in offsets:
            continue
        q = system.GetPositions(system.GetMyContextFromRoot(context))
        for index in sorted(system.GetFloatingBaseBodies()):
            body = system.get_body(index)
            if not body.has_quaternion_dofs():
                continue
            start = offsets[system.get_name()] + body.floating_positions_start()
            w, x, y, z = q[body.floating_positions_start():body.floating_positions_start() + 4]
            for name, entries in (("x", {4: 1.0}), ("y", {5: 1.0}),
                                  ("yaw", dict(enumerate(0.5 * np.array([-z, -y, x, w])))),
                                  ("quaternion_norm", dict(enumerate([w, x, y, z])))):
                column = np.zeros(n)
                for k, value in entries.items():
                    column[start + k] = value
                columns.append(column)
                names.append(f"{body.name()}:{name}")
    return (np.column_stack(columns) if columns else np.zeros((n, 0))), names


def _NeutralMatch(evals, evecs, R) -> list:
    """Per eigenpair, (indices of the neutral directions it matches, cosine), or None.

    A mode is neutral when |z − 1| < NEUTRAL_TOL and the plant-position part of its eigenvector
    (the entries where R is nonzero) lies in the span of R (cosine > ``_NEUTRAL_ALIGNMENT``); the
    other entries (forces resampled after a shift, in N) are left out of the comparison, their
    units being unrelated.
    """
    if R.shape[1] == 0:
        return [None] * len(evals)
    support = np.nonzero(np.any(R != 0, axis=1))[0]
    Q, _ = np.linalg.qr(R[support])
    out = []
    for z, v in zip(evals, evecs.T):
        part = v[support]
        norm = np.linalg.norm(part)
        if abs(z - 1.0) >= NEUTRAL_TOL or norm == 0:
            out.append(None)
            continue
        cosine = np.linalg.norm(Q.T @ part) / norm
        if cosine <= _NEUTRAL_ALIGNMENT:
            out.append(None)
            continue
        shares = np.abs(R[support].T @ part) / np.linalg.norm(R[support], axis=0)
        out.append((tuple(int(j) for j in np.argsort(-shares)[:2 if abs(z.imag) > 0 else 1]),
                    float(cosine)))
    return out


def _FixedPoint(diagram, context, max_steps: int = 8, tol: float = 1e-7) -> dict:
    """Newton steps towards x* = f(x*) that keep the neutral directions (``NeutralDirections``).

    The loop's fixed points form a family (the robot anywhere on the plate, at any yaw); plain
    Newton (``Equilibrium``) wanders along it through the near-singular A − I (0.1 m across the
    plate and the quaternion off the unit sphere, measured). Here each step solves
    (A − I) P ξ = −(f(x) − x) by least squares with P an orthonormal basis of the complement of the
    neutral directions, and renormalises the quaternions.

    Returns:
        dict with ``x`` (the fixed point), ``residual`` (max |f(x) − x| there, state units),
        ``initial_residual`` and ``steps``; ``context`` is modified to hold x.
    """
    discrete_map = _DiscreteMap(diagram, context)
    x = GetDiscreteState(context)
    R, _ = NeutralDirections(diagram, context)
    if R.shape[1]:
        U, _, _ = np.linalg.svd(R, full_matrices=True)
        P = U[:, R.shape[1]:]
    else:
        P = np.eye(x.size)
    quaternions = _FloatingQuaternions(diagram)
    residual = discrete_map.Step(x) - x
    initial = float(np.max(np.abs(residual), initial=0.0))
    steps = 0
    while np.max(np.abs(residual), initial=0.0) > tol and steps < max_steps:
        A, _ = discrete_map.Jacobian(x)
        xi = np.linalg.lstsq((A - np.eye(x.size)) @ P, -residual, rcond=None)[0]
        x = x + P @ xi
        for index in quaternions:
            x[index] /= np.linalg.norm(x[index])
        residual = discrete_map.Step(x) - x
        steps += 1
    SetDiscreteState(context, x)
    return {"x": x, "residual": float(np.max(np.abs(residual), initial=0.0)),
            "initial_residual": initial, "steps": steps}


def QuietStanding(scenario=None, settle_s: float = 1.0, newton_steps: int = 8, tol: float = 1e-7):
    """The closed loop of Fig. 7 (``MakeStabilizationDiagram``) at its quiet-standing fixed point.

    Simulates ``settle_s`` from the scenario's initial state, then refines the state to the fixed
    point of one tick with ``_FixedPoint`` (2-3 Newton steps). After 1 s the robot still rings in
    its lightly damped leg modes (40 Hz and 21 Hz, ζ ≈ 0.005: |v| ≈ 0.03 rad/s); the Jacobian taken
    there has a spurious growing mode (|z| = 1.0000045), which the fixed point does not have.

    Returns:
        (diagram, context, info): ``info`` as ``_FixedPoint`` plus ``settle_s``,
        ``max_velocity_settled`` (max |v| of the plant after ``settle_s``) and ``wall_s``
        (``build_and_simulate``, ``fixed_point``).
    """
    import time

    from pydrake.systems.analysis import Simulator

    from coman_drake.diagram import MakeStabilizationDiagram, SetInitialState
    from coman_drake.scenario import Scenario

    t0 = time.perf_counter()
    scenario = Scenario(duration_s=settle_s) if scenario is None else scenario
    diagram = MakeStabilizationDiagram(scenario)
    context = diagram.CreateDefaultContext()
    SetInitialState(diagram, context, scenario)
    simulator = Simulator(diagram, context)
    simulator.Initialize()
    simulator.AdvanceTo(settle_s)
    plant = diagram.GetSubsystemByName("plant")
    v = plant.GetVelocities(plant.GetMyContextFromRoot(context))
    t1 = time.perf_counter()
    info = _FixedPoint(diagram, context, newton_steps, tol)
    info["settle_s"] = float(settle_s)
    info["max_velocity_settled"] = float(np.max(np.abs(v)))
    info["wall_s"] = {"build_and_simulate": t1 - t0, "fixed_point": time.perf_counter() - t1}
    return diagram, context, info


def _ModeShape(v, labels, plant_q, com_jacobian):
    """Top plant coordinates of a mode and its COM displacement, the shape scaled to max |q_j| = 1."""
    q = v[plant_q]
    k = int(np.argmax(np.abs(q)))
    scaled = v / q[k] if abs(q[k]) > 0 else v
    top = np.argsort(-np.abs(scaled[plant_q]))[:4]
    dofs = [[labels[plant_q[j]], float(np.real(scaled[plant_q[j]]))] for j in top]
    com = np.abs(com_jacobian @ scaled) if com_jacobian is not None else np.full(3, np.nan)
    return dofs, com


def _ComAxis(com) -> str:
    """``"sagittal"`` (COM along x), ``"lateral"`` (along y) or ``"internal"`` (COM still)."""
    horizontal = np.hypot(com[0], com[1])
    if not np.isfinite(horizontal) or horizontal < 1e-3:  # < 1 mm per rad of the largest joint
        return "internal"
    if com[0] >= 2.0 * com[1]:
        return "sagittal"
    if com[1] >= 2.0 * com[0]:
        return "lateral"
    return "mixed"


def FullLoopModes(A, period_s: float, labels, R=None, com_jacobian=None) -> list:
    """Every mode of a full-loop Jacobian, largest modulus first, conjugate pairs listed once.

    Args:
        A: the one-tick Jacobian (n × n).
        period_s: the tick T, s.
        labels: ``StateLabels`` of the diagram (plant coordinates named ``plant/<joint>_q`` ...).
        R: ``NeutralDirections`` (n × k) or None.
        com_jacobian: ∂(COM in Σ_B)/∂x (3 × n) or None.

    Returns:
        A list of dicts: ``eigenvalue`` [re, im] (per tick), ``modulus``, ``s`` [re, im]
        (log(z)/T, 1/s), ``frequency_hz`` (|Im s|/2π), ``natural_frequency_hz`` (|s|/2π),
        ``damping_ratio`` (−Re s/|s|; 1 for real poles), ``time_constant_s`` (−1/Re s; inf for a
        neutral mode), ``neutral`` (bool), ``dofs`` (the four plant coordinates with the largest
        share, scaled to the largest = 1: rad or m), ``com_displacement_m`` (|ΔCOM| x, y, z for
        that shape) and ``axis`` (``_ComAxis``).
    """
    evals, evecs = np.linalg.eig(A)
    R = np.zeros((A.shape[0], 0)) if R is None else R
    neutral = _NeutralMatch(evals, evecs, R)
    plant_q = [i for i, name in enumerate(labels) if name.startswith("plant/")
               and not name.split("/")[1].endswith(("_w", "_v", "_wx", "_wy", "_wz", "_vx", "_vy",
                                                     "_vz"))]
    modes = []
    for i in np.argsort(-np.abs(evals), kind="stable"):
        z = evals[i]
        if z.imag < 0 and np.any(np.isclose(evals, np.conj(z), rtol=0, atol=1e-12 * max(1, abs(z)))):
            continue  # the conjugate of a listed pair
        s = complex(ContinuousEquivalent(z, period_s))
        wn = abs(s)
        dofs, com = _ModeShape(evecs[:, i], labels, plant_q, com_jacobian)
        finite = np.isfinite(wn) and wn > 0
        modes.append({
            "eigenvalue": [float(z.real), float(z.imag)], "modulus": float(abs(z)),
            "s": [float(s.real), float(s.imag)] if finite else None,
            "frequency_hz": float(abs(s.imag) / (2 * np.pi)) if finite else None,
            "natural_frequency_hz": float(wn / (2 * np.pi)) if finite else None,
            "damping_ratio": float(-s.real / wn) if finite else None,
            "time_constant_s": float(-1.0 / s.real) if finite and s.real < 0 else None,
            "neutral": neutral[i] is not None,
            "neutral_directions": list(neutral[i][0]) if neutral[i] is not None else None,
            "dofs": dofs, "com_displacement_m": [float(c) for c in com],
            "axis": _ComAxis(com)})
    return modes


def _RowGroups(diagram, labels):
    """(rows through the contact solver, the plant's velocity rows).

    The rows of every MultibodyPlant and of every ``ComanSensors`` (its F/T state samples the
    reaction forces) pass through the contact solve.
    """
    from pydrake.multibody.plant import MultibodyPlant

    from coman_drake.sensors import ComanSensors_
    contact, velocity = [], []
    offsets = _GroupOffsets(diagram)
    for system, size in _StatefulSystems(diagram):
        start = offsets[system.get_name()]
        if isinstance(system, (MultibodyPlant, ComanSensors_[float])):
            contact += list(range(start, start + size))
        if isinstance(system, MultibodyPlant):
            velocity += list(range(start + system.num_positions(), start + size))
    return contact, velocity


def LinearizeFullLoopFD(diagram, context, h: float = FULL_LOOP_FD_STEP, h_blocks: float = 1e-6,
                        max_h: float = 1e-2):
    """Central finite differences of the full loop's tick, with the steps its two kinds of rows need.

    Measured at quiet standing (tests/test_analysis.py): no single step serves every row.

    - Rows through the contact solver (the plant, and the sensors' F/T memory, which samples the
      reaction forces): step ``h``. A column whose effect on the contact solve is small reads
      exactly zero there: SAP accepts its warm start when the momentum residual is already below
      its tolerance (relative 1e-6, ``SapSolverParameters``, not settable from pydrake), so ±h give
      bit-identical velocities (the SEA motor velocities at 1e-5 rad/s, for instance). Such a
      column is retried at 10 h, 100 h ... (at most ``max_h``) until the plant's velocities change
      on both sides (with one side still in the dead zone the difference reads half the slope:
      the admittance's COM memory at 3e-6, with the servo gains of the walking calibration);
      there it matches AutoDiff to 1e-10. With the retries the plant rows agree with AutoDiff to
      6e-7 at h = 3e-6 (9e-6 at 1e-5, 2e-6 at 1e-6); a plain central difference at 1e-5 is 7e-5
      off (the dead-zone columns) and at 3e-4 60 % off (the positional columns leave the sole
      contacts' smooth range: each sphere is compressed 2e-5 m).
    - Every other row (SEA, estimator, admittance, attitude, COM IK): step ``h_blocks``. The COM
      IK's Newton step is strongly curved in the admittance's q0 memory (gain ~800 per rad): at
      1e-5 those rows are 8e-4 off, at 1e-6 7e-9.

    Args:
        diagram: the closed loop (``MakeStabilizationDiagram``), as ``LinearizeDiscreteFD``.
        context: its float context at the operating point.
        h: step for the rows through the contact solver.
        h_blocks: step for the other rows.
        max_h: largest step of a retried (dead-zone) column.

    Returns:
        (A, info): A (n × n), info with ``h``, ``h_blocks``, ``max_h``, ``escalated_columns``
        ({label: step used} for the retried columns that then moved the plant),
        ``unresolved_columns`` (labels whose ±max_h still left the plant's velocities
        bit-identical: the tick's plant update does not depend on them — AutoDiff gives exact
        zeros for most — or too weakly for SAP's tolerance; their contact rows read 0) and
        ``contact_rows`` (labels of the rows taken at ``h``).
    """
    x0 = GetDiscreteState(context)
    step = _DiscreteMap(diagram, context).Step
    labels = StateLabels(diagram)
    contact, velocity = _RowGroups(diagram, labels)
    others = np.setdiff1d(np.arange(x0.size), contact)
    A = np.zeros((x0.size, x0.size))
    escalated, unresolved = {}, []
    base = step(x0)
    for j in range(x0.size):
        e = np.zeros(x0.size)
        e[j] = 1.0
        column = (step(x0 + h_blocks * e) - step(x0 - h_blocks * e)) / (2.0 * h_blocks)
        A[others, j] = column[others]
        hj = h
        while True:
            plus, minus = step(x0 + hj * e), step(x0 - hj * e)
            # Both sides must move off the unperturbed solve: with one side inside SAP's dead
            # zone the central difference reads half the slope.
            moved = np.any(plus[velocity] != base[velocity]) and \
                np.any(minus[velocity] != base[velocity])
            if moved or hj >= max_h or not velocity:
                break
            hj = min(10.0 * hj, max_h)
        A[contact, j] = ((plus - minus) / (2.0 * hj))[contact]
        if velocity and not moved:
            unresolved.append(labels[j])
        elif hj != h:
            escalated[labels[j]] = float(hj)
    return A, {"h": float(h), "h_blocks": float(h_blocks), "max_h": float(max_h),
               "escalated_columns": escalated, "unresolved_columns": unresolved,
               "contact_rows": [labels[i] for i in contact]}


def LinearizeFullLoop(scenario=None, settle_s: float = 1.0, h: float = FULL_LOOP_FD_STEP,
                      h_blocks: float = 1e-6, dominant_count: int = 12) -> dict:
    """Linearises the whole closed loop (plant, sensors, SEA and every Fig. 7 block) about quiet
    standing, by AutoDiff of its discrete update and by central finite differences.

    The operating point is the loop's fixed point (``QuietStanding``). The reported Jacobian ``A``
    is the AutoDiff one, every row of it: all blocks convert to AutoDiffXd, and once the plant's
    PD gains are restored on the converted copy (``CopyPdControllerGains``: Drake 1.51's scalar
    conversion drops them — the cause of the earlier 5 % / 10 % mismatch of the plant and F/T
    rows) the AutoDiff tick equals the float one and its Jacobian agrees with the finite
    differences of ``LinearizeFullLoopFD`` to their own accuracy (~1e-6), on every system's rows.

    Spectrum: four eigenvalues are 1 to ~1e-10 — the neutral directions of a free robot standing
    by friction on a flat plate (``NeutralDirections``: x, y, yaw, quaternion norm). They are
    listed in ``neutral_modes``, not hidden; ``spectral_radius_excluding_neutral`` is the radius
    over every other mode. The slowest of those are friction creep modes (SAP's regularised
    stiction lets the feet slide slowly; time constants 30-1400 s), then the controller's.

    Args:
        scenario: the scenario (default: flat, still platform, the package defaults).
        settle_s: simulated time before the fixed-point refinement (s).
        h: finite-difference step of the rows through the contact solver; 0/None: no FD.
        h_blocks: finite-difference step of the other rows.
        dominant_count: number of non-neutral modes in ``dominant_modes``.

    Returns:
        dict with

        - ``state_dim``; ``spectral_radius`` (finite-difference matrix, as the CLI labels it; the
          AutoDiff one without FD), ``spectral_radius_fd``, ``spectral_radius_autodiff``,
          ``spectral_radius_excluding_neutral`` (AutoDiff; neutral modes left out),
          ``neutral_modes`` (every such eigenvalue, modulus, the ``directions`` it lies along) and
          ``neutral_directions`` (names);
        - ``autodiff_vs_fd_rel_err`` (‖A_ad − A_fd‖_F / ‖A_fd‖_F, whole matrix),
          ``autodiff_vs_fd_rel_err_by_system`` (each system's rows, all columns),
          ``autodiff_vs_fd_max_abs_err``, ``fd_steps`` (``LinearizeFullLoopFD`` info),
          ``autodiff_in_unresolved_fd_columns_max`` (max |A_ad| over the contact rows of the
          columns the differences could not resolve: what they miss there);
        - ``jacobian_source`` (per system, where its rows of ``A`` come from: ``"autodiff"`` for
          all), ``autodiff_workarounds`` (PD gains restored), ``autodiff_value_err``
          (max |f_ad(x*) − f(x*)|);
        - ``operating_point`` (``QuietStanding`` info without the state);
        - ``dominant_modes`` (the ``dominant_count`` non-neutral modes of largest modulus,
          ``FullLoopModes``), ``sagittal_modes`` / ``lateral_modes`` (modes with a time constant
          from 5 ticks to 10 s moving the COM along x / y, largest COM motion first, four each);
        - ``timing_s`` (wall, s): ``build_and_simulate`` (build + ``settle_s`` simulated),
          ``fixed_point``, ``autodiff``, ``finite_differences``, ``linearisation`` (the three
          after the simulation) and ``total``;
        - ``labels``, ``A`` (= ``A_autodiff``), ``A_autodiff``, ``A_fd`` (None without h),
          ``com_jacobian`` (∂COM_B/∂x, 3 × n), ``x0``.
    """
    import time

    t0 = time.perf_counter()
    diagram, context, info = QuietStanding(scenario, settle_s)
    t1 = time.perf_counter()
    x0 = info.pop("x")
    discrete_map = _DiscreteMap(diagram, context)
    A_ad, f_ad = discrete_map.Jacobian(x0)
    t2 = time.perf_counter()
    A_fd, fd_info = LinearizeFullLoopFD(diagram, context, h, h_blocks) if h else (None, None)
    t3 = time.perf_counter()
    period = diagram.GetSubsystemByName("plant").time_step()
    labels = StateLabels(diagram)
    R, neutral_names = NeutralDirections(diagram, context)
    C, _ = discrete_map.OutputJacobian(_COM_PORT, x0)
    modes = FullLoopModes(A_ad, period, labels, R, C)
    moduli = np.abs(np.linalg.eigvals(A_ad))
    neutral = []
    for m in modes:
        if m["neutral"]:
            entry = {"eigenvalue": m["eigenvalue"], "modulus": m["modulus"],
                     "directions": [neutral_names[j] for j in m["neutral_directions"]]}
            neutral += [entry] * (2 if abs(m["eigenvalue"][1]) > 0 else 1)  # a pair counts twice
    result = {
        "state_dim": int(A_ad.shape[0]),
        "spectral_radius_autodiff": float(np.max(moduli)),
        "spectral_radius_excluding_neutral": float(max(m["modulus"] for m in modes
                                                       if not m["neutral"])),
        "neutral_modes": neutral, "neutral_directions": neutral_names,
        "jacobian_source": {system.get_name(): "autodiff" for system, _ in
                            _StatefulSystems(diagram)},
        "autodiff_workarounds": [f"PD gains restored on the AutoDiff copy: {name}"
                                 for name in discrete_map.restored_gains],
        "autodiff_value_err": float(np.max(np.abs(f_ad - discrete_map.Step(x0)))),
        "operating_point": info,
        "dominant_modes": [m for m in modes if not m["neutral"]][:dominant_count],
        "fd_steps": fd_info,
        "timing_s": {"build_and_simulate": info["wall_s"]["build_and_simulate"],
                     "fixed_point": info["wall_s"]["fixed_point"], "autodiff": t2 - t1,
                     "finite_differences": t3 - t2,
                     "linearisation": info["wall_s"]["fixed_point"] + (t3 - t1),
                     "total": t3 - t0},
        "labels": labels, "A": A_ad, "A_autodiff": A_ad, "A_fd": A_fd, "com_jacobian": C,
        "x0": x0,
    }
    slow = [m for m in modes if not m["neutral"] and m["time_constant_s"] is not None
            and 5.0 * period <= m["time_constant_s"] < 10.0]
    for axis, k in (("sagittal", 0), ("lateral", 1)):
        chosen = [m for m in slow if m["axis"] == axis]
        result[f"{axis}_modes"] = sorted(chosen, key=lambda m: -m["com_displacement_m"][k])[:4]
    result["spectral_radius_fd"] = None
    result["autodiff_vs_fd_rel_err"] = result["autodiff_vs_fd_max_abs_err"] = None
    result["autodiff_vs_fd_rel_err_by_system"] = None
    result["spectral_radius"] = result["spectral_radius_autodiff"]
    if A_fd is not None:
        result["spectral_radius_fd"] = float(np.max(np.abs(np.linalg.eigvals(A_fd))))
        result["spectral_radius"] = result["spectral_radius_fd"]
        result["autodiff_vs_fd_rel_err"] = float(np.linalg.norm(A_ad - A_fd) / np.linalg.norm(A_fd))
        result["autodiff_vs_fd_max_abs_err"] = float(np.max(np.abs(A_ad - A_fd)))
        by_system = {}
        for system in dict.fromkeys(name.split("/")[0] for name in labels):
            rows = [i for i, name in enumerate(labels) if name.startswith(system + "/")]
            ref = np.linalg.norm(A_fd[rows])
            by_system[system] = float(np.linalg.norm((A_ad - A_fd)[rows]) / max(ref, 1e-300))
        result["autodiff_vs_fd_rel_err_by_system"] = by_system
        contact = [labels.index(name) for name in fd_info["contact_rows"]]
        unresolved = [labels.index(name) for name in fd_info["unresolved_columns"]]
        result["autodiff_in_unresolved_fd_columns_max"] = float(
            np.max(np.abs(A_ad[np.ix_(contact, unresolved)]), initial=0.0))
    return result


# --- release from a deflection ---------------------------------------------------------------------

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
    from pydrake.systems.analysis import Simulator
    from pydrake.systems.framework import EventStatus

    k = _Axis(axis)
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

    from pydrake.systems.analysis import Simulator
    from pydrake.systems.framework import EventStatus

    from coman_drake.diagram import MakeStabilizationDiagram, SetInitialState
    from coman_drake.disturbances import Push
    from coman_drake.scenario import Scenario

    k = _Axis(axis)
    axis = _AXES[k]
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



def FormatModes(modes, count: int = None) -> str:
    """A text table of ``FullLoopModes`` entries (or ``LinearizeFullLoop`` mode lists)."""
    lines = [f"{'|z|':>11s} {'f [Hz]':>7s} {'zeta':>6s} {'tau [s]':>9s} {'axis':9s} "
             f"{'COM x,y [m/unit]':>17s}  main coordinates"]
    for m in modes[:count]:
        tau = m["time_constant_s"]
        dofs = ", ".join(f"{name.split('/')[-1]} {value:+.2f}" for name, value in m["dofs"][:3])
        lines.append(f"{m['modulus']:11.8f} {m['frequency_hz'] or 0.0:7.2f} "
                     f"{m['damping_ratio'] if m['damping_ratio'] is not None else float('nan'):6.3f} "
                     f"{tau if tau is not None else float('inf'):9.3g} {m['axis']:9s} "
                     f"{m['com_displacement_m'][0]:8.4f},{m['com_displacement_m'][1]:8.4f}  {dofs}")
    return "\n".join(lines)


def PlotReleaseFit(path, results):
    """Writes a PNG of ``FitReleaseDamping`` results: one panel per result (axis).

    Each panel: the COM angle after the release from the full simulation, the linearisation's
    prediction from the same state, the reduced model's release, and the two-pole fit of the
    simulation, about the final angle; the legend gives each effective damping ratio.

    Returns:
        ``path``.
    """
    from matplotlib.figure import Figure

    results = [results] if isinstance(results, dict) else list(results)
    figure = Figure(figsize=(5.5 * len(results), 3.6), layout="constrained")
    panels = figure.subplots(1, len(results), squeeze=False)[0]
    for panel, r in zip(panels, results):
        zeta, star = r["damping_ratio"], r["theta_star_rad"]
        t = r["t_s"]
        panel.plot(t, np.degrees(r["theta_rad"] - star), lw=2.0,
                   label=f"full model, simulated (ζ = {zeta['release']:.2f})")
        panel.plot(t, np.degrees(r["theta_linear_rad"] - star), "--",
                   label=f"full-loop linearisation (ζ = {zeta['linearisation']:.2f})")
        fit = r["fit_release_rad"]  # over the fitted window, a prefix of t
        panel.plot(t[:len(fit)], np.degrees(fit - star), ":", color="k", lw=1.0,
                   label="two-pole fit of the simulation")
        reduced = r["theta_reduced_rad"]
        panel.plot(r["t_reduced_s"], np.degrees(reduced - reduced[-1]), "-.",
                   label=f"reduced model (ζ = {zeta['reduced']:.2f})")
        name = "sagittal (about y)" if r["axis"] == "y" else "lateral (about x)"
        panel.set_title(f"{name}: release after a {r['force_N']:g} N push; slow pole "
                        f"{r['slow_pole_per_s']['linearisation']:.2f} 1/s", fontsize=9)
        panel.set_xlabel("time after release [s]")
        panel.set_ylabel("COM angle − final [deg]")
        panel.legend(fontsize=8)
    figure.savefig(path, dpi=110)
    return path


__all__ = [
    "ANKLE_HEIGHT_M", "AxisBlocks", "ContinuousEquivalent", "CopyPdControllerGains", "DelayLine",
    "DelayLine_", "DesiredPoles", "EDGE_DISTANCE_M", "Equilibrium", "FULL_LOOP_FD_STEP",
    "FitPolePair", "FitReleaseDamping", "FootTiltParams", "FormatModes", "FullLoopModes",
    "GetDiscreteState",
    "LinearizeDiscrete", "LinearizeDiscreteFD", "LinearizeFullLoop", "LinearizeFullLoopFD",
    "MAP_DELAYS_TICKS", "MAP_GRIDS", "MAP_PERIODS_S", "MakeFootTiltLoop", "MakeReducedLoop",
    "NEUTRAL_TOL", "NeutralDirections", "PlotReleaseFit", "PlotStabilityMaps", "QuietStanding",
    "ReducedEigenvalues",
    "SetDiscreteState", "STANDING_GAINS", "StabilityMap", "StateAxes", "StateLabels",
    "WALKING_GAINS", "WrongActionSpectralRadius",
]
