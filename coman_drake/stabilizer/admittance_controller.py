"""The admittance controller of Fig. 7: foot wrenches -> pendulum reference θ_d -> COM reference.

Paper (Li et al., Auton. Robots 2016), Section 2.1 and 2.3: the robot is a 1-DOF inverted pendulum
about each axis of Σ_B (eq. 1); the controller chooses the motor reference θ_d so that gravity and
the physical spring-damper (K_s, B) add up to a desired spring-damper (K_d, B_d) about the
equilibrium q0 (eq. 4), using the resultant ground torque of both feet (eq. 24) as the measurement
of the spring torque (eqs. 6-7). θ_d is turned into a Cartesian COM reference by eq. 25. The
equations are the functions of :mod:`coman_drake.stabilizer.admittance_law`; this module holds
the parameters and the block.

Sign conventions (DESIGN.md §2, paper eqs. 2, 6, 25). A positive angle about y leans the COM
forward (x_d = z_d·tan θ_y > 0), a positive angle about x leans it to the right (y_d = −z_d·tan θ_x
< 0); gravity then pushes the lean further (τ_g = m g l sin(q + α) > 0, eq. 2). The measured torque
τ (eq. 24) is the moment about the Σ_B origin of the wrench the ground exerts on the robot. In the
pendulum model of Fig. 2 that is the torque the spring applies to the link, τ = K_s(θ_d − q) =
−K_s θ_s (eq. 6), so q = θ_d − τ/K_s (eq. 7). Example: standing still with the COM 5 cm ahead of
the origin, the COP is 5 cm ahead too, f = (0, 0, m g) there, and (r × f)_y = r_z f_x − r_x f_z =
−0.05 m g < 0: τ_y < 0 while q_y > 0 — the spring holds gravity, and q = θ_d − τ/K_s > θ_d (the
link sags forward beyond its reference).
"""

import copy
import dataclasses
import math
import typing

import numpy as np
from pydrake.systems.framework import LeafSystem_
from pydrake.systems.scalar_conversion import TemplateSystem

from coman_drake._internal.config import Config, Field
from coman_drake._internal.layout import Layout
from coman_drake._internal.systems import (
    BlockAccessors,
    CheckPeriod,
    DeclareTickCache,
    DeclareTickOutput,
    DeclareTickUpdate,
    ReadInput,
    ReadState,
    ScalarValue,
)
from coman_drake.robot.model import StandingStartOf
from coman_drake.stabilizer import admittance_law as law

#: Accepted values of ``AdmittanceParams.discretization`` (:mod:`.admittance_law`).
DISCRETIZATIONS = ("consistent", "paper", "measured_rate", "measured")
#: The discretisations that read the COM measured by the kinematics (``com_measured``).
MEASURED_FORMS = ("measured_rate", "measured")

# Lower-body model used for the pendulum (coman_facts.md §2 "+ DWL + DWS" total, §6 "suggested
# lumped model": legs + pelvis + waist modules, 15.95 kg, COM ≈ 0.35 m above the Σ_B origin).
# The pendulum length the law uses is the model's own standing COM height unless a scenario sets
# it (``AdmittanceParams.length_m``); the lumped figure stays as a reference.
LOWER_BODY_MASS_KG = 15.95
LOWER_BODY_COM_HEIGHT_M = 0.35


def DefaultPendulumMass() -> float:
    """m, kg: the total mass of the default model (the lower body, read from the model file),
    the mass ``AdmittanceParams.mass_kg = None`` takes in a block built alone.
    """
    return StandingStartOf().mass_kg


def DefaultPendulumLength() -> float:
    """l, m: the COM height above Σ_B of the model in its default standing pose
    (``robot.model.StandingComHeight``), the length ``AdmittanceParams.length_m = None`` takes.
    """
    return StandingStartOf().com_height_m


@dataclasses.dataclass
class AdmittanceParams(Config):
    """Parameters of the admittance controller (paper eqs. 10-13; per-axis values are [x, y]).

    Attributes:
        desired_stiffness: K_d, desired spring about x and y, N·m/rad. Default: the standing
            gains of Section 3.
        desired_damping: B_d, desired damper about x and y, N·m·s/rad. Default: Section 3.
        physical_stiffness: K_s, identified stiffness about the Σ_B origin, N·m/rad.
            Default: Fig. 3(a).
        physical_damping: B, identified viscous coefficient, N·m·s/rad. Default: Fig. 3(b).
        mass_kg: m, pendulum mass, kg, or None (the default): the simulated model's total
            mass (Table 1's m, read from the model: 15.948 kg for the lower body, 31.45 kg for
            the whole body); a block built alone takes the lower body's
            (:func:`DefaultPendulumMass`).
        length_m: l, pivot-to-COM length, m, or None (the default): the model's standing
            COM height above Σ_B — the diagram builder uses the scenario's standing pose, a block
            built alone the default pose (:func:`DefaultPendulumLength`, 0.3497 m).
        gravity_mps2: g, m/s².
        elastic: True: A of eq. (11) (series-elastic robot); False: eq. (12), the rigid variant
            (K_s → ∞), which ignores ``discretization``.
        enabled: False holds θ_d = q0 every tick (no stabilisation, the baseline of Exp. II).
        discretization: how eq. 5 is discretised (:mod:`.admittance_law`): ``"consistent"``
            (this block's default: q and q̇ estimated by eq. 7 against the reference actually
            applied), ``"paper"`` (eqs. 10-11 literally), ``"measured_rate"`` (q from eq. 7,
            q̇ measured by the kinematics, input ``com_measured``) or ``"measured"`` (q and q̇
            both measured). The scenarios' default is ``"measured"``: on the full model the
            actuators do not realise θ_d within a tick, the consistent and paper forms diverge
            and measured_rate rings at the SEA motors' resonance (decision record: the
            measured discretisation).
        rate_filter_hz: first-order low-pass cut-off on the measured q̇ (the measured forms),
            Hz; 0 = no filter (this block's default). The scenarios' default is 2 Hz, the
            walking scenarios' 5 Hz (decision record: the rate filter).
        filter_equilibrium_rate: the measured forms only: pass q̇0 (the backward difference of
            the equilibrium) through the same low-pass as q̇, so the law's (q̇0 − q̇) is one
            filtered rate. Off in this block by default; on in the scenarios' default.
    """

    desired_stiffness: list[float] = Field([225.0, 110.0], "N·m/rad", "(0, inf)", size=2)
    desired_damping: list[float] = Field([135.0, 50.0], "N·m·s/rad", "[0, inf)", size=2)
    physical_stiffness: list[float] = Field([2822.0, 217.0], "N·m/rad", "(0, inf)", size=2)
    physical_damping: list[float] = Field([47.0, 3.5], "N·m·s/rad", "[0, inf)", size=2)
    mass_kg: typing.Optional[float] = Field(None, "kg", "(0, inf)")
    length_m: typing.Optional[float] = Field(None, "m", "(0, inf)")
    gravity_mps2: float = Field(9.81, "m/s²", "[0, inf)")
    elastic: bool = Field(True)
    enabled: bool = Field(True)
    discretization: str = Field("consistent", choices=DISCRETIZATIONS)
    rate_filter_hz: float = Field(0.0, "Hz", "[0, inf)")
    filter_equilibrium_rate: bool = Field(False)

    def form(self) -> str:
        """The law that runs: ``"disabled"``, ``"rigid"`` or the discretisation."""
        if not self.enabled:
            return "disabled"
        return "rigid" if not self.elastic else self.discretization

    def reads_measured_com(self) -> bool:
        """Whether the law reads the COM measured by the kinematics (``com_measured``)."""
        return self.form() in MEASURED_FORMS


class AdmittanceInputs:
    """One tick's inputs of the law (per axis [x, y]): q0, α, τ (eq. 24), the measured q, and
    the support weight where a strategy declared it; ``initialised`` once a tick has run.
    """

    def __init__(self, **values):
        self.__dict__.update(values)


def _IsFinite(value) -> bool:
    """math.isfinite of a float or of an AutoDiffXd's value."""
    return math.isfinite(ScalarValue(value))


@TemplateSystem.define("AdmittanceController_")
def AdmittanceController_(T):
    """The admittance controller, templated on the scalar type T (float, AutoDiffXd)."""

    class Impl(BlockAccessors, LeafSystem_[T]):
        """Admittance control about x and y of Σ_B (paper eqs. 5, 7, 10-13, 24, 25).

        Input ports:
            equilibrium (2): q0, equilibrium of the pendulum [about x, about y], rad (eq. 20).
            terrain_inclination (2): α for the gravity torque of eq. 13, rad.
            wrench_l, wrench_r (6): [τx, τy, τz, fx, fy, fz] the ground exerts on the robot through
                each foot, about the F/T sensor origin, expressed in Σ_B, N·m and N.
            sensor_position_l, sensor_position_r (3): F/T sensor origins in Σ_B, m (r of eq. 24).
            com_measured (3; the measured forms only): the COM measured by the kinematics (IMU
                and link-side encoders) in Σ_B, m.
            (a ``support_gain`` strategy may declare more: its ``INPUTS``.)

        Output ports (values of the current tick):
            pendulum_angle (2): θ_d, the reference angle of the pendulum, rad (eq. 10 or eq. 5).
            com_position (3): COM reference p_BCom_B, m (eq. 25).
            resultant_torque (2): τ, tangential resultant ground torque about the Σ_B origin,
                N·m (eq. 24).

        Discrete state (one group, updated every ``period_s``; see ``state_names()``):
            θ_d(i−1) (2), τ(i−1) (2), q0(i−1) (2), then q̂(i−1) (2) for the consistent form, the
            measured q(i−1) and the filtered q̇ (2 each) for the measured forms, the filtered q̇0
            (2) with ``filter_equilibrium_rate``, the strategies' state, then a 0/1 flag
            ``initialised``. The default state has the flag at 0: on that first tick the
            memories take the current inputs — τ(i−1) = τ(i), q0(i−1) = q0(i), θ_d(i−1) = q0(i)
            and q̂(i−1) = q0(i) − τ(i)/K_s — so every backward difference is zero and there is no
            start-up kick; the law then runs as on any other tick. For the consistent form the
            first tick gives θ_d = q0 − (K_s − K_d)τ/K_s² − τ_g/K_s with τ_g = m g l sin(q0 −
            τ/K_s + α); θ_d = q0 exactly when τ = 0 and q0 + α = 0.

        The law per axis (:mod:`.admittance_law`), given τ(i) from eq. 24 and T = ``period_s``:
        ``enabled=False``: θ_d(i) = q0(i); otherwise the function of ``discretization``
        (``elastic=False``: eqs. 10, 12). With constant inputs every form has the fixed point
        of eq. 4 with q = θ_d − τ/K_s (q = θ_d for the rigid form): τ_g + K_s(θ_d − q) =
        K_d(q0 − q).

        Caveat (consistent form): q̂ assumes the torque answers the reference θ_d(i−1) within the
        tick, as in the reduced model of Fig. 2 with an ideal position source. A torque change
        that does not come from the link moving goes through q̂̇ with the gain
        ∂θ_d/∂τ ≈ (B_d − B)/(K_s² T) (≈ 1 rad per N·m about y at the defaults, 0.011 about x):
        torque noise reaches θ_d nearly undamped, and any actuator lag between θ_d and the
        measured torque makes that loop unstable (tests/test_admittance_controller.py).

        Faults: a non-finite torque or COM measurement (an F/T dropout, NaN encoders) is not
        used: the axis keeps the value of the last tick.

        Args:
            params: AdmittanceParams (validated again here).
            period_s: control period T, s (the one periodic discrete update).
            support_gain: a strategy that scales the law's action about q0 by the support
                (measured forms only; default None: the paper's law in every support phase).
            equilibrium_match: a strategy through which q0 passes where eq. 5 compares it with
                the measurement (the measured form only; default None: eq. 5 as written).
        """

        def _construct(self, params, period_s=0.001, support_gain=None, equilibrium_match=None,
                       converter=None):
            LeafSystem_[T].__init__(self, converter)
            if not isinstance(params, AdmittanceParams):
                raise TypeError(f"params must be an AdmittanceParams, got {type(params).__name__}")
            self._params = copy.deepcopy(params).validate()
            self._period_s = CheckPeriod(period_s)
            self._support, self._match = support_gain, equilibrium_match
            p, form = self._params, self._params.form()
            self._form = form
            self._CheckStrategies()
            self._Kd, self._Bd = tuple(p.desired_stiffness), tuple(p.desired_damping)
            self._Ks, self._B = tuple(p.physical_stiffness), tuple(p.physical_damping)
            self._length_m = DefaultPendulumLength() if p.length_m is None else p.length_m
            self._mass_kg = DefaultPendulumMass() if p.mass_kg is None else p.mass_kg
            self._mgl = self._mass_kg * p.gravity_mps2 * self._length_m
            self._coefficients = self._Coefficients()
            fc = p.rate_filter_hz
            self._rate_a = 1.0 - math.exp(-2.0 * math.pi * fc * self._period_s) if fc > 0 else 1.0
            if T is float:
                self._sin, self._tan, self._sqrt = math.sin, math.tan, math.sqrt
            else:
                self._sin, self._tan, self._sqrt = np.sin, np.tan, np.sqrt
            self._DeclarePorts()
            self._state = self._StateLayout()
            self._tick_layout = self._state + Layout(("com_position", 3))
            self._state_index = self.DeclareDiscreteState(self._state.size)
            self._tick = DeclareTickCache(self, "tick", self._tick_layout.size, self._CalcTick,
                                          T)
            DeclareTickOutput(self, "pendulum_angle", self._tick,
                              *self._tick_layout.Slice("theta_d"))
            DeclareTickOutput(self, "com_position", self._tick,
                              *self._tick_layout.Slice("com_position"))
            # τ(i) is stored as the next tick's τ(i−1): the output reads that slot.
            DeclareTickOutput(self, "resultant_torque", self._tick,
                              *self._tick_layout.Slice("tau_prev"))
            DeclareTickUpdate(self, self._period_s, self._tick, self._state_index, 0,
                              self._state.size)

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other._params, other._period_s, other._support, other._match,
                            converter=converter)

        def _CheckStrategies(self):
            """A support gain needs a measured form; an equilibrium match the measured one."""
            if self._support is not None and self._form not in MEASURED_FORMS:
                raise ValueError(f"AdmittanceController: a support gain (the one-foot authority) "
                                 f"needs discretization 'measured' or 'measured_rate' with the law"
                                 f" enabled and elastic (the law that runs: {self._form!r})")
            if self._match is not None and self._form != "measured":
                raise ValueError(f"AdmittanceController: the equilibrium match (the COM filter's) "
                                 f"needs discretization 'measured' with the law enabled and "
                                 f"elastic (the law that runs: {self._form!r})")
            if self._form in ("paper", "rigid"):
                for k in range(2):  # eq. 10 divides by K_d T + B_d − B
                    p = self._params
                    if not (p.desired_stiffness[k] * self._period_s + p.desired_damping[k]
                            - p.physical_damping[k] > 0.0):
                        raise ValueError(
                            f"AdmittanceParams.desired_damping = {p.desired_damping}: eq. (10) "
                            f"needs desired_damping > physical_damping − desired_stiffness·"
                            f"period_s on each axis (axis {'xy'[k]})")

        def _Coefficients(self):
            """Per-axis coefficients of the law, computed once (plain floats)."""
            gains = tuple(zip(self._Kd, self._Bd, self._Ks, self._B))
            if self._form in ("consistent",) + MEASURED_FORMS:
                return tuple(law.Eq5Coefficients(*g) for g in gains)
            if self._form in ("paper", "rigid"):
                return tuple(law.Eq10Coefficients(*g, self._period_s) for g in gains)
            return ((), ())

        def _StateLayout(self) -> Layout:
            parts = [("theta_d", 2), ("tau_prev", 2), ("q0_prev", 2)]
            if self._form == "consistent":
                parts.append(("qhat_prev", 2))
            if self._form in MEASURED_FORMS:
                parts += [("qkin_prev", 2), ("qdot_filt", 2)]
                if self._params.filter_equilibrium_rate:
                    parts.append(("q0dot_filt", 2))
            layout = Layout(*parts)
            if self._match is not None:
                layout = layout + self._match.STATE
            return layout + Layout(("initialised", 1))

        def _DeclarePorts(self):
            self._equilibrium = self.DeclareVectorInputPort("equilibrium", 2)
            self._terrain_inclination = self.DeclareVectorInputPort("terrain_inclination", 2)
            self._wrench = [self.DeclareVectorInputPort(f"wrench_{s}", 6) for s in "lr"]
            self._sensor_position = [self.DeclareVectorInputPort(f"sensor_position_{s}", 3)
                                     for s in "lr"]
            self._com_measured = None
            if self._form in MEASURED_FORMS:  # the COM measured by the kinematics, Σ_B, m
                self._com_measured = self.DeclareVectorInputPort("com_measured", 3)
            self._support_inputs = {name: self.DeclareVectorInputPort(name, size)
                                    for name, size in getattr(self._support, "INPUTS", ())}

        def state_names(self) -> tuple:
            """Names of the discrete state entries, in order."""
            return self._state.scalar_names()

        def strategy_inputs(self) -> tuple:
            """(name, size) of the input ports the strategies declared."""
            return tuple(getattr(self._support, "INPUTS", ()))

        def length_m(self) -> float:
            """l, the pendulum length the law uses, m (``params.length_m``, or the default
            standing COM height when that is None).
            """
            return self._length_m

        def _Inputs(self, context, x) -> AdmittanceInputs:
            """This tick's inputs; a non-finite τ or measured q takes its last value (0 or q0
            before the first tick).
            """
            initialised = ScalarValue(x.initialised) > 0.5  # 0/1; no derivative either way
            w_l, w_r = (ReadInput(port, context).tolist() for port in self._wrench)
            r_l, r_r = (ReadInput(port, context).tolist() for port in self._sensor_position)
            q0 = ReadInput(self._equilibrium, context).tolist()
            tau = law.ResultantTorque(w_l, w_r, r_l, r_r)  # eq. 24
            for k in range(2):  # a sensor fault is data (DESIGN.md §7)
                if not _IsFinite(tau[k]):
                    tau[k] = x.tau_prev[k] if initialised else 0.0 * x.tau_prev[k]
            qkin = None
            if self._com_measured is not None:
                c = ReadInput(self._com_measured, context).tolist()
                atan2 = math.atan2 if T is float else np.arctan2
                qkin = [atan2(-c[1], c[2]), atan2(c[0], c[2])]  # eq. 25 inverted
                for k in range(2):
                    if not _IsFinite(qkin[k]):
                        qkin[k] = x.qkin_prev[k] if initialised else q0[k]
            return AdmittanceInputs(
                q0=q0, alpha=ReadInput(self._terrain_inclination, context).tolist(), tau=tau,
                qkin=qkin, initialised=initialised,
                support={name: ReadInput(port, context).tolist()
                         for name, port in self._support_inputs.items()})

        def _EquilibriumRate(self, k, x, u, parts):
            """(q̇0 by backward difference, q0 as eq. 5 compares it) for axis k, filling the
            new state ``parts`` of the rate filter and of the equilibrium match.
            """
            inv_T = 1.0 / self._period_s
            q0 = u.q0[k]
            if self._match is not None:  # q0 through the COM measurement's low-pass
                prev = self._match.Previous(x, k) if u.initialised else q0
                q0_ref = self._match.Filter(q0, prev)
                q0_dot = (q0_ref - prev) * inv_T  # backward difference of the matched q0
                parts[self._match.PART][k] = q0_ref
            else:
                q0_ref = q0
                q0_prev = x.q0_prev[k] if u.initialised else q0
                q0_dot = (q0 - q0_prev) * inv_T  # backward difference
            if "q0dot_filt" in parts:  # the same low-pass as the measured q̇ (q̇0 − q̇ alike)
                prev = x.q0dot_filt[k] if u.initialised else 0.0
                q0_dot = prev + self._rate_a * (q0_dot - prev)
                parts["q0dot_filt"][k] = q0_dot
            return q0_dot, q0_ref

        def _AxisTheta(self, k, x, u, parts):
            """θ_d of axis k by the block's discretisation; fills the memories in ``parts``."""
            c, sin, mgl, inv_T = self._coefficients[k], self._sin, self._mgl, 1.0 / self._period_s
            q0, tau, alpha = u.q0[k], u.tau[k], u.alpha[k]
            theta_prev = x.theta_d[k] if u.initialised else q0
            q0_dot, q0_ref = self._EquilibriumRate(k, x, u, parts)
            form = self._form
            if form == "paper":
                tau_prev = x.tau_prev[k] if u.initialised else tau
                return law.ThetaPaper(c, q0, q0_dot, tau, tau_prev, theta_prev, alpha, mgl,
                                      inv_T, sin)
            if form == "rigid":
                return law.ThetaRigid(c, q0, q0_dot, tau, theta_prev, alpha, mgl, sin)
            if form == "consistent":
                qhat_prev = x.qhat_prev[k] if u.initialised else q0 - tau / self._Ks[k]
                theta, parts["qhat_prev"][k] = law.ThetaConsistent(
                    c, q0, q0_dot, tau, theta_prev, qhat_prev, alpha, mgl, inv_T, sin)
                return theta
            q = u.qkin[k]  # the measured forms
            q_prev = x.qkin_prev[k] if u.initialised else q
            q_dot_prev = x.qdot_filt[k] if u.initialised else 0.0
            parts["qkin_prev"][k] = q
            q_dot = parts["qdot_filt"][k] = law.MeasuredRate(q, q_prev, q_dot_prev, self._rate_a,
                                                             inv_T)
            if form == "measured_rate":
                return law.ThetaMeasuredRate(c, q0, q0_dot, tau, theta_prev, q_dot, alpha, mgl,
                                             sin)
            if self._match is not None:
                return self._match.Theta(c, q0, q0_ref, q, q0_dot, q_dot, alpha, mgl, sin)
            return law.ThetaMeasured(c, q0, q0_dot, q, q_dot, alpha, mgl, sin)

        def _CalcTick(self, context):
            x = self._state.Unpack(ReadState(context, self._state_index).tolist())
            u = self._Inputs(context, x)
            parts = {name: [None, None] for name in self._state.names()
                     if name not in ("theta_d", "tau_prev", "q0_prev", "initialised")}
            if self._form == "disabled":
                theta = [u.q0[0], u.q0[1]]  # no stabilisation: θ_d = q0
            else:
                theta = [self._AxisTheta(k, x, u, parts) for k in range(2)]
            if self._support is not None:  # the law's action scaled by the support (strategy)
                theta = self._support.Scale(theta, u.q0, u.support)
            com = law.ComReference(theta, self._length_m, self._tan, self._sqrt)  # eq. 25
            values = self._tick_layout.Pack(theta_d=theta, tau_prev=u.tau, q0_prev=u.q0,
                                            **parts, initialised=1.0, com_position=com)
            if T is float:
                return np.array(values)
            return np.array(values, dtype=object)

    return Impl


AdmittanceController = AdmittanceController_[None]

__all__ = ["AdmittanceController", "AdmittanceController_", "AdmittanceInputs",
           "AdmittanceParams", "DISCRETIZATIONS", "DefaultPendulumLength",
           "LOWER_BODY_COM_HEIGHT_M", "LOWER_BODY_MASS_KG", "DefaultPendulumMass", "MEASURED_FORMS"]
