"""The admittance controller of Fig. 7: foot wrenches -> pendulum reference θ_d -> COM reference.

Paper (Li et al., Auton. Robots 2016), Section 2.1 and 2.3: the robot is a 1-DOF inverted pendulum
about each axis of Σ_B (eq. 1); the controller chooses the motor reference θ_d so that gravity and
the physical spring-damper (K_s, B) add up to a desired spring-damper (K_d, B_d) about the
equilibrium q0 (eq. 4), using the resultant ground torque of both feet (eq. 24) as the measurement
of the spring torque (eqs. 6-7). θ_d is turned into a Cartesian COM reference by eq. 25.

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

from coman_drake._internal.systems import (
    BlockAccessors,
    CheckNumber,
    CheckPair,
    CheckPeriod,
    DeclareTickCache,
    DeclareTickOutput,
    DeclareTickUpdate,
    ReadInput,
    ReadState,
)
from coman_drake.robot.model import MakeComanPlant, StandingComHeight, StandingJointPositions

#: Accepted values of ``AdmittanceParams.discretization``.
DISCRETIZATIONS = ("consistent", "paper", "measured_rate", "measured")

# Lower-body model used for the pendulum (coman_facts.md §2 "+ DWL + DWS" total, §6 "suggested
# lumped model": legs + pelvis + waist modules, 15.95 kg, COM ≈ 0.35 m above the Σ_B origin).
# The pendulum length the law uses is the model's own standing COM height unless a scenario sets
# it (``AdmittanceParams.length_m``); the lumped figure stays as a reference.
LOWER_BODY_MASS_KG = 15.95
LOWER_BODY_COM_HEIGHT_M = 0.35


def DefaultPendulumLength() -> float:
    """l, m: the COM height above Σ_B of the model in its default standing pose
    (``robot.model.StandingComHeight``), the length ``AdmittanceParams.length_m = None`` takes.
    """
    if not _DEFAULT_LENGTH_M:
        plant = MakeComanPlant()
        _DEFAULT_LENGTH_M.append(StandingComHeight(StandingJointPositions(plant), plant))
    return _DEFAULT_LENGTH_M[0]


_DEFAULT_LENGTH_M = []  # DefaultPendulumLength's cache


@dataclasses.dataclass
class AdmittanceParams:
    """Parameters of the admittance controller (paper eqs. 10-13; per-axis values are [x, y]).

    Attributes:
        desired_stiffness: K_d, desired spring about x and y, N·m/rad (> 0). Default: the standing
            gains of Section 3.
        desired_damping: B_d, desired damper about x and y, N·m·s/rad (>= 0). Default: Section 3.
        physical_stiffness: K_s, identified stiffness about the Σ_B origin, N·m/rad (> 0).
            Default: Fig. 3(a).
        physical_damping: B, identified viscous coefficient, N·m·s/rad (>= 0). Default: Fig. 3(b).
        mass_kg: m, pendulum mass, kg (> 0). Default: the lower-body model (coman_facts.md §2, §6).
        length_m: l, pivot-to-COM length, m (> 0), or None (the default): the model's standing
            COM height above Σ_B — the diagram builder uses the scenario's standing pose, a block
            built alone the default pose (:func:`DefaultPendulumLength`, 0.3497 m).
        gravity_mps2: g, m/s² (>= 0).
        elastic: True: A of eq. (11) (series-elastic robot); False: eq. (12), the rigid variant
            (K_s → ∞), which ignores ``discretization``.
        enabled: False holds θ_d = q0 every tick (no stabilisation, the baseline of Exp. II).
        discretization: ``"consistent"`` (eq. 5 with q and q̇ estimated by eq. 7 against the
            reference actually applied; DESIGN.md §3), ``"paper"`` (eqs. 10-11 literally) or
            ``"measured_rate"``: eq. 5 with q̂ from eq. 7 (torque and applied reference, as
            "consistent") but q̇ measured by the kinematics (input ``com_measured``: IMU and
            link-side encoders), low-pass filtered at ``rate_filter_hz``; or ``"measured"``:
            eq. 5 with both q and q̇ measured by the kinematics. The closed loop of the full model
            uses ``"measured"``: there the actuators do not realise θ_d within a tick, the
            consistent and paper forms diverge and measured_rate rings at the SEA motors'
            resonance (README, "Discretisation of the admittance law").
        rate_filter_hz: first-order low-pass cut-off on the measured q̇ (``measured_rate`` and
            ``measured``), Hz; 0 = no filter (this block's default). Not from the paper
            (engineering choice): the scenarios' default is 2 Hz (chosen with realistic
            sensing, ``coman_drake.scenario.ControllerParams``), the walking scenarios 5 Hz.
        filter_equilibrium_rate: ``measured_rate`` and ``measured`` only: pass q̇0 (the backward
            difference of the equilibrium) through the same low-pass as q̇, so the law's
            (q̇0 − q̇) is one filtered rate. Off in this block by default; on in the
            scenarios' default (``ControllerParams``) and the walking scenarios. In walking the
            estimate α̂ steps when the support foot changes, and the raw q̇0 of a step through
            its first-order filter, a·Δ/T, kicked θ_d by (B_d − B)/K_s · a·Δ/T ≈ 11° per 1°
            step about y (README).
        single_support_authority: g_ss in [0, 1], ``measured_rate`` and ``measured`` only. 1
            (default, the paper): the law acts the same in every support phase. Below 1 the
            block takes the walking pattern's planned weight share w on the left sole (input
            ``support_weight_l``) and scales its action about the equilibrium,
            θ_d = q0 + g (θ_d − q0), g = g_ss + (1 − g_ss)(1 − |2w − 1|): full in double
            support, g_ss on one foot. Not from the paper: the identified K_s of eq. 5 is the
            stiffness of the robot on both feet; on one foot the lateral stiffness is an order
            of magnitude lower and the sagittal about half, and with the full law the walking
            scenarios fell on the changing slopes (README, "Walking in place").
        single_support_authority_xy: ``[about x, about y]``, each in [0, 1], or None (the
            default: ``single_support_authority`` on both axes). Given, it replaces
            ``single_support_authority`` with one g_ss per axis. The values that return the
            one-foot reduced loop to rest fastest are ``analysis.support_phases.
            SupportPhaseModes``' ``best_authority``; exp5, exp5-sagittal and exp5-lateral set
            them, [0.20, 0.34] (README, issue 16 M and N: the rule on the training family).
        single_support_stiffness: K_s of the robot on one foot, [x, y], N·m/rad (> 0), or None
            (the default, the paper: one K_s in every support phase). With it (and
            ``single_support_damping``), ``measured_rate`` and ``measured`` only, eq. 5 is
            scheduled on the support: K_s and B blend from ``physical_stiffness`` /
            ``physical_damping`` (double support) to these (one foot) by s = |2w − 1| of the
            walking pattern's planned weight share w on the left sole (input
            ``support_weight_l``): K_s(s) = (1 − s) K_s,ds + s K_s,ss, likewise B. Not from the
            paper (issue 16): the values come from an identification on one foot
            (``coman_drake.runs.walking_sysid``), not from the evaluation runs.
        single_support_damping: B of the robot on one foot, [x, y], N·m·s/rad (>= 0), or None;
            given together with ``single_support_stiffness``.
        equilibrium_filter_hz: ``measured`` only: the cut-off, Hz, of a first-order low-pass
            (the COM filter's form, ``filters.LowPassFilter``) through which q0 passes where
            eq. 5 compares it with the measurement: θ_d = q0 + ((K_s − K_d)/K_s)(q − q0_m) +
            ((B_d − B)/K_s)(q̇0_m − q̇) − τ_g/K_s, q0_m the filtered q0 and q̇0_m its backward
            difference (through the rate filter as well with ``filter_equilibrium_rate``).
            0 (the default, the paper): q0_m = q0, which is eq. 5 as written. Set it to the cut-off
            of the filter the measured COM passes through (``controller.com_filter_hz``) so that
            both sides of each deviation carry the same delay: a q0 that moves (the walking
            pattern's sway) is then not read as a deviation by the filter's lag alone. Not from
            the paper (issue 16).
    """

    desired_stiffness: list[float] = dataclasses.field(default_factory=lambda: [225.0, 110.0])
    desired_damping: list[float] = dataclasses.field(default_factory=lambda: [135.0, 50.0])
    physical_stiffness: list[float] = dataclasses.field(default_factory=lambda: [2822.0, 217.0])
    physical_damping: list[float] = dataclasses.field(default_factory=lambda: [47.0, 3.5])
    mass_kg: float = LOWER_BODY_MASS_KG
    length_m: typing.Optional[float] = None
    gravity_mps2: float = 9.81
    elastic: bool = True
    enabled: bool = True
    discretization: str = "consistent"
    rate_filter_hz: float = 0.0
    filter_equilibrium_rate: bool = False
    single_support_authority: float = 1.0
    single_support_authority_xy: typing.Optional[list[float]] = None
    single_support_stiffness: typing.Optional[list[float]] = None
    single_support_damping: typing.Optional[list[float]] = None
    equilibrium_filter_hz: float = 0.0

    def __post_init__(self):
        self.validate()

    def validate(self, prefix: str = "AdmittanceParams"):
        """Checks every field (raises ValueError naming ``<prefix>.<field>`` and its accepted
        range); returns self.

        Called by ``__post_init__``, by the controller and by the scenario, since loaders such as
        ``yaml_load_typed`` assign fields after construction.
        """
        name = prefix
        self.desired_stiffness = CheckPair(f"{name}.desired_stiffness", self.desired_stiffness,
                                           positive=True)
        self.desired_damping = CheckPair(f"{name}.desired_damping", self.desired_damping,
                                         nonnegative=True)
        self.physical_stiffness = CheckPair(f"{name}.physical_stiffness",
                                            self.physical_stiffness, positive=True)
        self.physical_damping = CheckPair(f"{name}.physical_damping", self.physical_damping,
                                          nonnegative=True)
        for field, lower_open in (("mass_kg", True), ("length_m", True), ("gravity_mps2", False)):
            value = getattr(self, field)
            if field == "length_m" and value is None:  # the model's standing COM height
                continue
            bound = "(0, inf)" if lower_open else "[0, inf)"
            try:
                number = float(value)
            except (TypeError, ValueError):
                raise ValueError(f"{name}.{field} = {value!r}: must be a number in {bound}") \
                    from None
            if isinstance(value, bool) or not math.isfinite(number) or number < 0.0 or (
                    lower_open and number == 0.0):
                raise ValueError(f"{name}.{field} = {value!r}: accepted range {bound}")
            setattr(self, field, number)
        for field in ("elastic", "enabled", "filter_equilibrium_rate"):
            value = getattr(self, field)
            if not isinstance(value, (bool, np.bool_)):
                raise ValueError(f"{name}.{field} = {value!r}: must be True or False")
            setattr(self, field, bool(value))
        self.rate_filter_hz = CheckNumber(name, "rate_filter_hz", self.rate_filter_hz, 0.0,
                                          unit="Hz")
        self.single_support_authority = CheckNumber(
            name, "single_support_authority", self.single_support_authority, 0.0, 1.0)
        if self.single_support_authority_xy is not None:
            pair = CheckPair(f"{name}.single_support_authority_xy",
                             self.single_support_authority_xy)
            if not all(0.0 <= g <= 1.0 for g in pair):
                raise ValueError(f"{name}.single_support_authority_xy = "
                                 f"{self.single_support_authority_xy!r}: accepted range [0, 1] "
                                 "for each axis")
            self.single_support_authority_xy = pair
        if self.discretization not in DISCRETIZATIONS:
            raise ValueError(f"{name}.discretization = {self.discretization!r}: accepted values "
                             f"{', '.join(repr(d) for d in DISCRETIZATIONS)}")
        self.equilibrium_filter_hz = CheckNumber(name, "equilibrium_filter_hz",
                                                 self.equilibrium_filter_hz, 0.0, unit="Hz")
        if self.equilibrium_filter_hz > 0.0 and self.discretization != "measured":
            raise ValueError(f"{name}.equilibrium_filter_hz = {self.equilibrium_filter_hz}: only "
                             f"with discretization 'measured' (is {self.discretization!r})")
        if (self.single_support_stiffness is None) != (self.single_support_damping is None):
            raise ValueError(f"{name}.single_support_stiffness = {self.single_support_stiffness!r}"
                             f", single_support_damping = {self.single_support_damping!r}: give "
                             "both (the one-foot K_s and B) or neither")
        if self.single_support_stiffness is not None:
            self.single_support_stiffness = CheckPair(
                f"{name}.single_support_stiffness", self.single_support_stiffness, positive=True)
            self.single_support_damping = CheckPair(
                f"{name}.single_support_damping", self.single_support_damping, nonnegative=True)
            if self.discretization not in ("measured_rate", "measured"):
                raise ValueError(f"{name}.single_support_stiffness = "
                                 f"{self.single_support_stiffness}: only with discretization "
                                 "'measured' or 'measured_rate'")
        return self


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

        Output ports (values of the current tick):
            pendulum_angle (2): θ_d, the reference angle of the pendulum, rad (eq. 10 or eq. 5).
            com_position (3): COM reference p_BCom_B, m (eq. 25).
            resultant_torque (2): τ, tangential resultant ground torque about the Σ_B origin,
                N·m (eq. 24).

        Discrete state (one group, updated every ``period_s``; see ``state_names()``):
            θ_d(i−1) (2), τ(i−1) (2), q0(i−1) (2), then q̂(i−1) (2) for the consistent form only,
            then a 0/1 flag ``initialised``. The default state has the flag at 0: on that first
            tick the memories take the current inputs — τ(i−1) = τ(i), q0(i−1) = q0(i),
            θ_d(i−1) = q0(i) and q̂(i−1) = q0(i) − τ(i)/K_s — so every backward difference is
            zero and there is no start-up kick; the law then runs as on any other tick. For the
            consistent form the first tick gives θ_d = q0 − (K_s − K_d)τ/K_s² − τ_g/K_s with
            τ_g = m g l sin(q0 − τ/K_s + α); θ_d = q0 exactly when τ = 0 and q0 + α = 0.

        The law per axis, given τ(i) from eq. 24 and T = ``period_s``:

        - ``enabled=False``: θ_d(i) = q0(i).
        - ``discretization="consistent"`` (default, elastic): q̂(i) = θ_d(i−1) − τ(i)/K_s (eq. 7
          with the reference applied over the last period), q̂̇ = (q̂(i) − q̂(i−1))/T,
          q̇0 = (q0(i) − q0(i−1))/T, τ_g = m g l sin(q̂(i) + α(i)) (eq. 13), and eq. 5:
          θ_d(i) = (K_d/K_s) q0 + ((K_s − K_d)/K_s) q̂ + ((B_d − B)/K_s)(q̇0 − q̂̇) − τ_g/K_s.
        - ``discretization="paper"`` (elastic): eqs. 10, 11 and 13 literally, with
          τ̇ = (τ(i) − τ(i−1))/T and q̇0 = (q0(i) − q0(i−1))/T.
        - ``elastic=False`` (rigid, eq. 12 in eq. 10): τ_g = m g l sin(θ_d(i−1) + α(i)), which is
          eq. 13 in the limit K_s → ∞ that eq. 12 takes.

        With constant inputs every form has the fixed point of eq. 4 with q = θ_d − τ/K_s (q = θ_d
        for the rigid form): τ_g + K_s(θ_d − q) = K_d(q0 − q).

        Caveat (consistent form): q̂ assumes the torque answers the reference θ_d(i−1) within the
        tick, as in the reduced model of Fig. 2 with an ideal position source. A torque change
        that does not come from the link moving goes through q̂̇ with the gain
        ∂θ_d/∂τ ≈ (B_d − B)/(K_s² T) (≈ 1 rad per N·m about y at the defaults, 0.011 about x):
        torque noise reaches θ_d nearly undamped, and any actuator lag between θ_d and the
        measured torque makes that loop unstable (tests/test_admittance_controller.py).

        Args:
            params: AdmittanceParams (validated again here).
            period_s: control period T, s (the one periodic discrete update).
        """

        def _construct(self, params, period_s=0.001, converter=None):
            LeafSystem_[T].__init__(self, converter)
            if not isinstance(params, AdmittanceParams):
                raise TypeError(f"params must be an AdmittanceParams, got {type(params).__name__}")
            params = copy.deepcopy(params)
            params.validate()
            period_s = CheckPeriod(period_s)
            self._params = params
            self._period_s = period_s

            # The law's coefficients, per axis (plain floats).
            p = params
            self._Kd = tuple(p.desired_stiffness)
            self._Bd = tuple(p.desired_damping)
            self._Ks = tuple(p.physical_stiffness)
            self._B = tuple(p.physical_damping)
            self._length_m = DefaultPendulumLength() if p.length_m is None else p.length_m
            self._mgl = p.mass_kg * p.gravity_mps2 * self._length_m
            if not p.enabled:
                self._form = "disabled"
            elif not p.elastic:
                self._form = "rigid"
            else:
                self._form = p.discretization
            if self._form in ("paper", "rigid"):
                for k in range(2):
                    # Eq. 10 divides by K_d T + B_d − B.
                    if not self._Kd[k] * period_s + self._Bd[k] - self._B[k] > 0.0:
                        raise ValueError(
                            f"AdmittanceParams.desired_damping = {p.desired_damping}: eq. (10) "
                            f"needs desired_damping > physical_damping − desired_stiffness·"
                            f"period_s on each axis (axis {'xy'[k]})")
            # Per-axis coefficients of the law, computed once (T = period_s):
            T_s = period_s
            if self._form in ("consistent", "measured_rate", "measured"):  # eq. 5 coefficients
                self._coefficients = tuple(
                    (Kd / Ks, (Ks - Kd) / Ks, (Bd - B) / Ks, 1.0 / Ks)
                    for Kd, Bd, Ks, B in zip(self._Kd, self._Bd, self._Ks, self._B))
            elif self._form in ("paper", "rigid"):
                # eq. 10: T/(K_d T + B_d − B), (B_d − B)/(K_d T + B_d − B); eqs. 11-12: K_d,
                # B_d − B, (K_d − K_s)/K_s, (B_d − B)/K_s, 1/K_s
                self._coefficients = tuple(
                    (T_s / (Kd * T_s + Bd - B), (Bd - B) / (Kd * T_s + Bd - B), Kd, Bd - B,
                     (Kd - Ks) / Ks, (Bd - B) / Ks, 1.0 / Ks)
                    for Kd, Bd, Ks, B in zip(self._Kd, self._Bd, self._Ks, self._B))
            else:
                self._coefficients = ((), ())
            self._has_qhat = self._form == "consistent"
            self._state_names = (
                "theta_d_x", "theta_d_y", "tau_prev_x", "tau_prev_y", "q0_prev_x", "q0_prev_y")
            if self._has_qhat:
                self._state_names += ("qhat_prev_x", "qhat_prev_y")
            self._has_qkin = self._form in ("measured_rate", "measured")
            if self._has_qkin:
                self._state_names += ("qkin_prev_x", "qkin_prev_y", "qdot_filt_x", "qdot_filt_y")
            self._filter_q0_dot = self._has_qkin and bool(p.filter_equilibrium_rate)
            if self._filter_q0_dot:
                self._state_names += ("q0dot_filt_x", "q0dot_filt_y")
            fc = float(getattr(p, "rate_filter_hz", 0.0))
            self._rate_a = 1.0 - math.exp(-2.0 * math.pi * fc * period_s) if fc > 0 else 1.0
            fe = float(getattr(p, "equilibrium_filter_hz", 0.0))
            self._match = self._form == "measured" and fe > 0.0
            if self._match:  # q0_m, eq. 5's q0 where it meets the filtered measurement
                self._match_index = len(self._state_names)
                self._match_a = 1.0 - math.exp(-2.0 * math.pi * fe * period_s)
                self._state_names += ("q0_matched_x", "q0_matched_y")
            self._state_names += ("initialised",)
            n = len(self._state_names)
            self._num_states = n

            if T is float:
                self._sin, self._tan, self._sqrt = math.sin, math.tan, math.sqrt
            else:
                self._sin, self._tan, self._sqrt = np.sin, np.tan, np.sqrt

            self._equilibrium = self.DeclareVectorInputPort("equilibrium", 2)
            self._terrain_inclination = self.DeclareVectorInputPort("terrain_inclination", 2)
            self._wrench_l = self.DeclareVectorInputPort("wrench_l", 6)
            self._wrench_r = self.DeclareVectorInputPort("wrench_r", 6)
            self._sensor_position_l = self.DeclareVectorInputPort("sensor_position_l", 3)
            self._sensor_position_r = self.DeclareVectorInputPort("sensor_position_r", 3)
            if self._has_qkin:
                # discretization="measured_rate" only: the COM measured by the kinematics
                # (IMU + link-side encoders), in Σ_B, m.
                self._com_measured = self.DeclareVectorInputPort("com_measured", 3)

            g_ss = p.single_support_authority_xy or p.single_support_authority
            self._ss_authority = tuple(g_ss) if isinstance(g_ss, list) else (g_ss, g_ss)
            self._scaled = min(self._ss_authority) < 1.0
            if self._scaled and self._form in ("consistent", "paper", "rigid"):
                raise ValueError(
                    f"AdmittanceParams.single_support_authority"
                    f"{'_xy' if p.single_support_authority_xy else ''} = {g_ss}: below 1 "
                    "only with discretization 'measured' or 'measured_rate' (elastic, enabled)")
            self._support_weight = None
            self._schedule = None
            if p.single_support_stiffness is not None and self._form in ("measured_rate",
                                                                          "measured"):
                self._schedule = (tuple(p.single_support_stiffness),
                                  tuple(p.single_support_damping))
            if (self._scaled or self._schedule) and self._form != "disabled":
                # The planned share of the weight on the left sole, [0, 1] (walking pattern).
                self._support_weight = self.DeclareVectorInputPort("support_weight_l", 1)
            self._state_index = self.DeclareDiscreteState(n)
            # Tick vector: [new state (n), com_position (3)].
            self._tick = DeclareTickCache(self, "tick", n + 3, self._CalcTick, T)
            self._pendulum_angle = DeclareTickOutput(self, "pendulum_angle", self._tick, 0, 2)
            self._com_position = DeclareTickOutput(self, "com_position", self._tick, n, 3)
            # τ(i) is stored as the next tick's τ(i−1): the output reads that slot.
            self._resultant_torque = DeclareTickOutput(self, "resultant_torque", self._tick,
                                                       2, 2)
            DeclareTickUpdate(self, period_s, self._tick, self._state_index, 0, n)

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other._params, other._period_s, converter=converter)

        def state_names(self) -> tuple:
            """Names of the discrete state entries, in order."""
            return self._state_names

        def length_m(self) -> float:
            """l, the pendulum length the law uses, m (``params.length_m``, or the default
            standing COM height when that is None).
            """
            return self._length_m

        def _CalcTick(self, context):
            x = ReadState(context, self._state_index).tolist()
            q0 = ReadInput(self._equilibrium, context).tolist()
            alpha = ReadInput(self._terrain_inclination, context).tolist()
            w_l = ReadInput(self._wrench_l, context).tolist()
            w_r = ReadInput(self._wrench_r, context).tolist()
            r_l = ReadInput(self._sensor_position_l, context).tolist()
            r_r = ReadInput(self._sensor_position_r, context).tolist()

            # Eq. 24: τ_{x,y} = (τ_l + τ_r + r_l × f_l + r_r × f_r)_{x,y}, f = w[3:6].
            tau = [w_l[0] + w_r[0] + (r_l[1] * w_l[5] - r_l[2] * w_l[4])
                   + (r_r[1] * w_r[5] - r_r[2] * w_r[4]),
                   w_l[1] + w_r[1] + (r_l[2] * w_l[3] - r_l[0] * w_l[5])
                   + (r_r[2] * w_r[3] - r_r[0] * w_r[5])]

            initialised = x[-1] > 0.5  # a 0/1 flag; its derivative is zero either way
            # A non-finite measurement (a sensor fault is data, DESIGN.md §7: an F/T dropout,
            # NaN encoders) is not used: the axis keeps the torque of the last tick (its memory
            # x[2 + k]; 0 before the first tick).
            for k in range(2):
                if not _IsFinite(tau[k]):
                    tau[k] = x[2 + k] if initialised else 0.0 * x[2 + k]
            form = self._form
            inv_T = 1.0 / self._period_s
            mgl = self._mgl
            sin = self._sin
            theta = [q0[0], q0[1]]  # enabled=False: θ_d = q0
            qhat = [None, None]
            qkin = [None, None]
            qdot_f = [0.0, 0.0]
            q0dot_f = [0.0, 0.0]
            q0_m = [q0[0], q0[1]]
            if self._has_qkin:
                c = ReadInput(self._com_measured, context).tolist()
                atan2 = math.atan2 if T is float else np.arctan2
                qkin = [atan2(-c[1], c[2]), atan2(c[0], c[2])]  # eq. 25 inverted
                for k in range(2):  # a non-finite COM measurement: its last value (as τ)
                    if not _IsFinite(qkin[k]):
                        qkin[k] = x[6 + k] if initialised else q0[k]
            w = share = None
            if self._support_weight is not None:
                w = ReadInput(self._support_weight, context)[0]
                w_value = float(w.value()) if hasattr(w, "value") else float(w)
                if not math.isfinite(w_value):
                    w = w_value = 0.5  # no usable support schedule: double support
                if w_value < 0.0:
                    w = 0.0 * w
                elif w_value > 1.0:
                    w = 0.0 * w + 1.0
                share = 2.0 * w - 1.0 if w_value >= 0.5 else 1.0 - 2.0 * w  # s = |2w − 1|
            coefficients = self._coefficients
            if self._schedule is not None:
                # K_s(s), B(s) between double support and one foot (single_support_stiffness),
                # then the eq. 5 coefficients as in _construct.
                coefficients = []
                for k in range(2):
                    Ks = (1.0 - share) * self._Ks[k] + share * self._schedule[0][k]
                    B = (1.0 - share) * self._B[k] + share * self._schedule[1][k]
                    coefficients.append((self._Kd[k] / Ks, (Ks - self._Kd[k]) / Ks,
                                         (self._Bd[k] - B) / Ks, 1.0 / Ks))
            for k in range(2):
                if form == "disabled":
                    continue
                if initialised:
                    theta_prev, tau_prev, q0_prev = x[k], x[2 + k], x[4 + k]
                    qhat_prev = x[6 + k] if self._has_qhat else None
                    qkin_prev = x[6 + k] if self._has_qkin else None
                    qdot_prev = x[8 + k] if self._has_qkin else None
                    q0dot_prev = x[10 + k] if self._filter_q0_dot else None
                else:  # first tick: the memories take the current inputs (no start-up kick)
                    theta_prev, tau_prev, q0_prev = q0[k], tau[k], q0[k]
                    qhat_prev = q0[k] - tau[k] / self._Ks[k]
                    qkin_prev = qkin[k]
                    qdot_prev = 0.0
                    q0dot_prev = 0.0
                if self._match:  # q0_m: q0 through the COM measurement's low-pass
                    q0m_prev = x[self._match_index + k] if initialised else q0[k]
                    q0_m[k] = q0m_prev + self._match_a * (q0[k] - q0m_prev)
                    q0_dot = (q0_m[k] - q0m_prev) * inv_T  # backward difference of q0_m
                else:
                    q0_dot = (q0[k] - q0_prev) * inv_T  # backward difference
                if self._filter_q0_dot:  # the same low-pass as the measured q̇ (q̇0 − q̇ alike)
                    q0_dot = q0dot_prev + self._rate_a * (q0_dot - q0dot_prev)
                    q0dot_f[k] = q0_dot
                if form == "consistent":
                    c_q0, c_q, c_v, inv_Ks = self._coefficients[k]
                    qhat[k] = qh = theta_prev - tau[k] * inv_Ks  # eq. 7, applied reference
                    qhat_dot = (qh - qhat_prev) * inv_T
                    tau_g = mgl * sin(qh + alpha[k])  # eq. 13
                    # eq. 5: (K_d/K_s) q0 + ((K_s − K_d)/K_s) q̂ + ((B_d − B)/K_s)(q̇0 − q̂̇) − τ_g/K_s
                    theta[k] = c_q0 * q0[k] + c_q * qh + c_v * (q0_dot - qhat_dot) - tau_g * inv_Ks
                elif form in ("measured_rate", "measured"):
                    c_q0, c_q, c_v, inv_Ks = coefficients[k]
                    if form == "measured":
                        qh = qkin[k]  # q measured by the kinematics
                    else:
                        qh = theta_prev - tau[k] * inv_Ks  # eq. 7 (position), applied reference
                    q_dot = qdot_prev + self._rate_a * ((qkin[k] - qkin_prev) * inv_T - qdot_prev)
                    qdot_f[k] = q_dot
                    tau_g = mgl * sin(qh + alpha[k])  # eq. 13
                    # eq. 5 with q̂ from eq. 7 and q̇ measured
                    if self._match:  # eq. 5 as q0 + c_q (q − q0_m) + ...: c_q0 + c_q = 1
                        theta[k] = (q0[k] + c_q * (qh - q0_m[k]) + c_v * (q0_dot - q_dot)
                                    - tau_g * inv_Ks)
                    else:
                        theta[k] = (c_q0 * q0[k] + c_q * qh + c_v * (q0_dot - q_dot)
                                    - tau_g * inv_Ks)
                else:
                    c_A, c_theta, Kd, dB, c_tau, c_taud, inv_Ks = self._coefficients[k]
                    if form == "paper":
                        tau_dot = (tau[k] - tau_prev) * inv_T
                        tau_g = mgl * sin(theta_prev - tau[k] * inv_Ks + alpha[k])  # eq. 13
                        A = (Kd * q0[k] + dB * q0_dot + c_tau * tau[k] + c_taud * tau_dot
                             - tau_g)  # eq. 11
                    else:
                        tau_g = mgl * sin(theta_prev + alpha[k])  # eq. 13 with K_s → ∞
                        A = Kd * q0[k] + dB * q0_dot - tau[k] - tau_g  # eq. 12
                    theta[k] = c_A * A + c_theta * theta_prev  # eq. 10

            if self._support_weight is not None and self._scaled:
                # Authority over the support (README, "Walking in place"): θ_d = q0 + g (θ_d − q0),
                # g = g_ss + (1 − g_ss)(1 − |2w − 1|) per axis: 1 in double support (w = ½), g_ss
                # on one foot (w = 0 or 1), where the identified K_s of eq. 5 no longer holds.
                g = [g_ss + (1.0 - g_ss) * (1.0 - share) for g_ss in self._ss_authority]
                theta = [q0[k] + g[k] * (theta[k] - q0[k]) for k in range(2)]
            # Eq. 25: z_d = l·cos(atan2(sqrt(tan²θx + tan²θy), 1)) written as
            # l / sqrt(1 + tan²θx + tan²θy) (cos(atan2(r, 1)) = 1/sqrt(1 + r²)), which is smooth
            # at θ_d = 0 (sqrt(r²) has an infinite derivative there under AutoDiff).
            tan_x, tan_y = self._tan(theta[0]), self._tan(theta[1])
            z_d = self._length_m / self._sqrt(1.0 + tan_x * tan_x + tan_y * tan_y)
            com = [z_d * tan_y, -z_d * tan_x, z_d]  # x_d = z_d tan θy, y_d = z_d tan(−θx)

            new_state = theta + tau + q0
            if self._has_qhat:
                new_state += qhat
            if self._has_qkin:
                new_state += qkin + qdot_f
            if self._filter_q0_dot:
                new_state += q0dot_f
            if self._match:
                new_state += q0_m
            new_state.append(1.0)
            if T is float:
                return np.array(new_state + com)
            return np.array(new_state + com, dtype=object)

    return Impl


def _IsFinite(value) -> bool:
    """math.isfinite of a float or of an AutoDiffXd's value."""
    return math.isfinite(value.value() if hasattr(value, "value") else float(value))


AdmittanceController = AdmittanceController_[None]

__all__ = ["AdmittanceController", "AdmittanceController_", "AdmittanceParams",
           "DISCRETIZATIONS", "DefaultPendulumLength", "LOWER_BODY_COM_HEIGHT_M",
           "LOWER_BODY_MASS_KG"]
