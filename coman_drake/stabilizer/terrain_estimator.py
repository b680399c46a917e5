"""Terrain inclination estimation from IMU, leg kinematics and foot contact (paper eqs. 14-20).

The ``TerrainEstimator`` block of Fig. 7: each foot is a probe of the terrain while it is firmly
loaded (COP inside a central region of the sole, normal force above a threshold); the support
phase decides which feet the overall estimate comes from; a first-order low-pass filter smooths
the switching; the admittance controller's equilibrium is the opposite of the filtered estimate.

Per tick (T = the control period; every 2-vector of angles is [about x, about y], rad):

- eq. 14: R_IMU = R_y(pitch)·R_x(roll), the IMU's roll and pitch with the yaw dropped;
- eq. 15: R_f = R_IMU·R_foot, the sole in the yaw-free world frame (R_foot from the joint
  encoders: the sole frame in the waist frame);
- eq. 16: k = R_f·e_z, α_f = [atan2(−k_y, k_z), atan2(k_x, k_z)] (:func:`FootInclination`);
- eq. 18: X = {x− ≤ COP_x ≤ x+}, Y = {y− ≤ COP_y ≤ y+}, F = {F_z > F_z^min}
  (:meth:`TerrainEstimator._ContactSets`);
- eq. 17: α_t = α_f where X∩Y∩F holds, else α_t holds its last value (the paper's "α_f(i−1)"
  read as "hold the estimate", as its text says) (:func:`TakeOrHold`);
- eq. 19: α̂ by support phase: the mean of both feet's α_t in double support, the loaded foot's
  in single support, held with no foot loaded (:func:`SupportPhaseEstimate`);
- §2.2: the first-order low-pass y ← y + a (α̂ − y), a = 1 − exp(−2π f_c T), per axis
  (:class:`FirstOrderLowPass`);
- eq. 20: q0 = −α̂ filtered.

The block is given three strategies, each defaulting to the paper's: which loaded feet eq. 19
averages (``foot_selection``, default :class:`LoadedFeet`), what eq. 17 does for a held foot
(``held_foot_probe``, default None: hold), and the filter on α̂ (``inclination_filter``,
default :class:`FirstOrderLowPass`). Other strategies live in ``coman_drake.extensions``.
"""

import dataclasses
import math

import numpy as np
from pydrake.autodiffutils import AutoDiffXd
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
)


@dataclasses.dataclass
class TerrainEstimatorParams(Config):
    """Parameters of the terrain inclination estimator (defaults: the paper, Sections 2.2 and 3).

    Attributes:
        cop_x_range_m: ``[x−, x+]``, m: the COP band along the sole's x axis (sole frame) inside
            which a loaded foot is a valid probe of the terrain (set X of eq. 18).
        cop_y_range_m: ``[y−, y+]``, m: the same along the sole's y axis (set Y of eq. 18).
        force_z_min_N: F_z^min, N: a foot is loaded when its normal force exceeds this (set F of
            eq. 18, support phases of eq. 19).
        cutoff_hz: ``[about x, about y]`` cut-off frequencies, Hz, of the first-order low-pass
            filters on α̂ (Section 3: 5 Hz standing; 2 Hz about x for walking, §3.5).
        use_contact_logic: ``False`` is the paper's naive baseline α_t = α_f (no X∩Y∩F test in
            eq. 17; eq. 19 still selects feet by their normal force).
        adapt_equilibrium: ``False`` outputs a zero equilibrium instead of eq. (20) (the
            inclination is still estimated): the paper's no-adaptation baseline.
    """

    cop_x_range_m: list[float] = Field([-0.03, 0.10], "m", "(-inf, inf)", size=2)
    cop_y_range_m: list[float] = Field([-0.04, 0.04], "m", "(-inf, inf)", size=2)
    force_z_min_N: float = Field(10.0, "N", "[0, inf)")
    cutoff_hz: list[float] = Field([5.0, 5.0], "Hz", "(0, inf)", size=2)
    use_contact_logic: bool = Field(True)
    adapt_equilibrium: bool = Field(True)

    def _CheckConsistency(self, prefix: str):
        """Each COP band [lower, upper] with lower < upper."""
        for name in ("cop_x_range_m", "cop_y_range_m"):
            lower, upper = getattr(self, name)
            if not lower < upper:
                raise ValueError(f"{prefix}.{name} = {[lower, upper]!r}: empty or inverted range;"
                                 " accepted: [lower, upper] in m, two finite numbers with "
                                 "lower < upper")


def _val(x):
    """The value of a scalar: ``x.value()`` for AutoDiffXd, ``x`` itself for a float."""
    return x.value() if isinstance(x, AutoDiffXd) else x


def _identity(x):
    return x


#: Elementary functions per scalar type: (sin, cos, atan2, sqrt, value-of). The float tick works
#: on plain Python floats with the C library's functions (the same ones AutoDiffXd calls, so both
#: scalar types give bit-identical values); AutoDiffXd goes through numpy's object dispatch.
FLOAT_OPS = (math.sin, math.cos, math.atan2, math.sqrt, _identity)
GENERIC_OPS = (np.sin, np.cos, np.arctan2, np.sqrt, _val)

#: The paper's state: α_t per foot, α̂ and α̂ filtered (rad, per axis).
_PAPER_STATE = Layout(("alpha_t_l", 2), ("alpha_t_r", 2), ("alpha_hat", 2),
                      ("alpha_hat_filtered", 2))
#: The outputs that follow the state in the tick vector.
_OUTPUTS = Layout(("equilibrium", 2), ("foot_inclination_l", 2), ("foot_inclination_r", 2),
                  ("foot_valid", 2))


def Finite(values, value_of) -> bool:
    """True when every scalar in ``values`` has a finite value."""
    for x in values:
        if not math.isfinite(value_of(x)):
            return False
    return True


def UnitQuaternion(q, ops):
    """``q`` ``[w, x, y, z]`` divided by its norm, or None when the norm is not finite or ~0."""
    sqrt, value_of = ops[3], ops[4]
    w, x, y, z = q
    norm_sq = w * w + x * x + y * y + z * z
    n2 = value_of(norm_sq)
    if not (math.isfinite(n2) and n2 > 1e-12):
        return None
    norm = sqrt(norm_sq)
    return w / norm, x / norm, y / norm, z / norm


def FootInclination(c_r, s_r, c_p, s_p, q, ops):
    """α_f = [about x, about y] (rad) of one sole (eqs. 14-16), or None when the quaternion is
    unusable.

    Args:
        c_r: cos(roll) of the IMU.
        s_r: sin(roll) of the IMU.
        c_p: cos(pitch) of the IMU.
        s_p: sin(pitch) of the IMU.
        q: ``[w, x, y, z]`` orientation of the sole frame in the waist frame (any norm > 0).
        ops: the elementary functions of the scalar type.
    """
    atan2 = ops[2]
    unit = UnitQuaternion(q, ops)
    if unit is None:
        return None
    w, x, y, z = unit
    # R_foot·e_z: third column of the rotation matrix of the unit quaternion [w, x, y, z].
    cx = 2.0 * (x * z + w * y)
    cy = 2.0 * (y * z - w * x)
    cz = 1.0 - 2.0 * (x * x + y * y)
    # k = R_f·e_z = R_IMU·(R_foot·e_z) with R_IMU = R_y(pitch)·R_x(roll)  (eqs. 14, 15)
    k_x = c_p * cx + s_p * (s_r * cy + c_r * cz)
    k_y = c_r * cy - s_r * cz
    k_z = -s_p * cx + c_p * (s_r * cy + c_r * cz)
    return [atan2(-k_y, k_z), atan2(k_x, k_z)]  # eq. (16)


def TakeOrHold(alpha_t, alpha_f, probe: bool, use_contact_logic: bool):
    """Eq. 17 for one foot: α_f where the foot is a probe (X∩Y∩F), else the held α_t; α_f
    always without the contact logic (the naive baseline). An unusable α_f (None) holds.
    """
    if alpha_f is not None and (probe or not use_contact_logic):
        return alpha_f
    return alpha_t


def SupportPhaseEstimate(alpha_t_l, alpha_t_r, use_l: bool, use_r: bool, alpha_hat):
    """Eq. 19: α̂ = the mean of both feet's α_t in double support, the one foot's in single
    support, the last α̂ with no foot.
    """
    if use_l and use_r:
        return [0.5 * (alpha_t_l[0] + alpha_t_r[0]), 0.5 * (alpha_t_l[1] + alpha_t_r[1])]
    if use_l:
        return alpha_t_l
    if use_r:
        return alpha_t_r
    return alpha_hat


class LoadedFeet:
    """Eq. 19's feet as the paper has them: every loaded foot (F of eq. 18) counts.

    The interface of a ``foot_selection`` strategy: ``STATE`` (the state it adds, a Layout) and
    :meth:`Select`.
    """

    STATE = Layout()

    def Select(self, tick, state):
        """(use_l, use_r, the strategy's new state parts) for eq. 19."""
        return tick.loaded[0], tick.loaded[1], {}


class FirstOrderLowPass:
    """The paper's filter on α̂ (§2.2): y ← y + a (α̂ − y) per axis, a = 1 − exp(−2π f_c T).

    The interface of an ``inclination_filter`` strategy: ``STATE`` and :meth:`Step`.

    Args:
        cutoff_hz: [about x, about y], Hz.
        period_s: the control period T, s.
    """

    STATE = Layout()

    def __init__(self, cutoff_hz, period_s):
        self.gain = tuple(float(1.0 - np.exp(-2.0 * np.pi * f * period_s)) for f in cutoff_hz)

    def Step(self, filtered, alpha_hat, state):
        """(the new filtered α̂, the strategy's new state parts)."""
        a_x, a_y = self.gain
        return [filtered[0] + a_x * (alpha_hat[0] - filtered[0]),
                filtered[1] + a_y * (alpha_hat[1] - filtered[1])], {}


class TerrainTick:
    """What one tick of the estimator has measured and derived, handed to its strategies.

    Attributes (every 2-vector [about x, about y], rad; per-foot pairs [left, right]):
        ops: the scalar type's elementary functions (``FLOAT_OPS`` or ``GENERIC_OPS``).
        one, zero: 1 and 0 of the scalar type.
        use_contact_logic: the X∩Y∩F test of eq. 17 applies.
        cop_x_range_m: the X band of eq. 18, m.
        imu: (cos roll, sin roll, cos pitch, sin pitch) of the IMU, or None if not finite.
        foot_orientation: the two sole quaternions in the waist frame.
        cop: the two COPs in the sole frames, m.
        alpha_f: the two feet's α_f (eq. 16), each None when unusable.
        loaded, probes: F and X∩Y∩F of eq. 18 per foot.
        alpha_t: the two feet's α_t after eq. 17 (a strategy may replace them).
        alpha_hat_prev: α̂ of the last tick.
    """

    def __init__(self, **values):
        self.__dict__.update(values)


@TemplateSystem.define("TerrainEstimator_")
def TerrainEstimator_(T):
    """The terrain estimator, templated on the scalar type (float, AutoDiffXd)."""

    class Impl(BlockAccessors, LeafSystem_[T]):
        """Estimates the terrain inclination under the feet (Li et al. 2016, eqs. 14-20).

        Every 2-vector of angles is ``[about x (lateral plane), about y (sagittal plane)]`` in
        rad, in the world frame W with yaw dropped (the IMU's roll and pitch only). All outputs
        carry this tick's values: one cache entry computes them from the current inputs and the
        previous state, and the periodic update stores the new state (DESIGN.md §3).

        Input ports:
            imu_rpy (3): waist roll, pitch, yaw in W, rad (yaw is not used, eq. 14).
            foot_orientation_l (4): quaternion ``[w, x, y, z]`` of the ``l_sole`` frame in the
                waist frame (forward kinematics); normalised here.
            foot_orientation_r (4): the same for ``r_sole``.
            cop_l (2): COP of the left foot in the ``l_sole`` frame ``[x, y]``, m.
            cop_r (2): the same for the right foot, m.
            force_z_l (1): normal force on the left foot, N, positive when loaded.
            force_z_r (1): the same for the right foot, N.
            (a ``held_foot_probe`` strategy may declare more: its ``INPUTS``.)

        Output ports:
            terrain_inclination (2): α̂_t^filter, the low-pass filtered estimate, rad.
            equilibrium (2): q0 = −α̂_t^filter (eq. 20), rad; zeros when
                ``adapt_equilibrium`` is False.
            terrain_inclination_raw (2): α̂_t before filtering (eq. 19), rad.
            foot_inclination_l (2): α_f^l, the left sole's inclination (eq. 16), rad; while
                the IMU or that foot's quaternion is not finite it repeats α_t^l.
            foot_inclination_r (2): α_f^r, the same for the right foot, rad.
            foot_valid (2): 1.0 where X∩Y∩F (eq. 18) holds for the left, right foot, else 0.0.

        State (one discrete group, initial zeros: flat ground assumed): α_t^l (2), α_t^r (2),
        α̂_t (2), α̂_t^filter (2), rad; then the state of the strategies (``state_names()``).

        Parameters:
            params: a ``TerrainEstimatorParams`` (COP ranges in m, F_z^min in N, cut-offs in Hz,
                the two switches).
            period_s: the control period T, s (the periodic update's period, offset 0).
            foot_selection: eq. 19's choice of feet (default :class:`LoadedFeet`, the paper).
            held_foot_probe: what refreshes a held foot's α_t (default None: eq. 17 holds it).
            inclination_filter: the filter on α̂ (default :class:`FirstOrderLowPass` at
                ``params.cutoff_hz``, the paper).

        Faults: a non-finite normal force or COP means "no reliable contact" for that foot (F
        fails, in eq. 18 and in eq. 19); a non-finite IMU roll/pitch or quaternion (or a zero
        quaternion) means no reliable orientation, and the affected feet hold α_t. Outputs
        stay finite. Logic is decided on values, so AutoDiffXd derivatives flow through the
        branch taken.
        """

        def _construct(self, params: TerrainEstimatorParams, period_s: float = 0.001,
                       foot_selection=None, held_foot_probe=None, inclination_filter=None,
                       converter=None):
            LeafSystem_[T].__init__(self, converter)
            if not isinstance(params, TerrainEstimatorParams):
                raise ValueError(f"TerrainEstimator: params = {params!r}: must be a "
                                 "TerrainEstimatorParams")
            self._params = dataclasses.replace(params).validate()  # a validated private copy
            self._period_s = CheckPeriod(period_s)
            p = self._params
            self._x_lo, self._x_hi = p.cop_x_range_m
            self._y_lo, self._y_hi = p.cop_y_range_m
            self._f_min = p.force_z_min_N
            self._selection = foot_selection or LoadedFeet()
            self._probe = held_foot_probe
            self._filter = inclination_filter or FirstOrderLowPass(p.cutoff_hz, self._period_s)
            self._ops = FLOAT_OPS if T is float else GENERIC_OPS
            self._one = 1.0 if T is float else T(1.0)
            self._zero = 0.0 if T is float else T(0.0)

            self._imu_rpy = self.DeclareVectorInputPort("imu_rpy", 3)
            self._foot_orientation = [self.DeclareVectorInputPort(f"foot_orientation_{s}", 4)
                                      for s in "lr"]
            self._cop = [self.DeclareVectorInputPort(f"cop_{s}", 2) for s in "lr"]
            self._force_z = [self.DeclareVectorInputPort(f"force_z_{s}", 1) for s in "lr"]
            self._probe_inputs = {}
            for name, size in getattr(self._probe, "INPUTS", ()):
                self._probe_inputs[name] = self.DeclareVectorInputPort(name, size)

            self._state = _PAPER_STATE + self._selection.STATE + self._filter.STATE
            self._tick_layout = self._state + _OUTPUTS
            self._state_index = self.DeclareDiscreteState(self._state.size)
            self._tick = DeclareTickCache(self, "tick", self._tick_layout.size, self._CalcTick,
                                          T)
            for port, part in (("terrain_inclination", "alpha_hat_filtered"),
                               ("equilibrium", "equilibrium"),
                               ("terrain_inclination_raw", "alpha_hat"),
                               ("foot_inclination_l", "foot_inclination_l"),
                               ("foot_inclination_r", "foot_inclination_r"),
                               ("foot_valid", "foot_valid")):
                DeclareTickOutput(self, port, self._tick, *self._tick_layout.Slice(part))
            DeclareTickUpdate(self, self._period_s, self._tick, self._state_index, 0,
                              self._state.size)

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other._params, other._period_s, other._selection,
                            other._probe, other._filter, converter=converter)

        def state_names(self) -> tuple:
            """Names of the discrete state entries: α_t per foot, α̂ and α̂ filtered (rad, per
            axis), then the strategies' (e.g. a foot's freshness flag, a filter's rate).
            """
            return self._state.scalar_names()

        def strategy_inputs(self) -> tuple:
            """(name, size) of the input ports the strategies declared."""
            return tuple(getattr(self._probe, "INPUTS", ()))

        def _ContactSets(self, cop, force, value_of):
            """(F, X∩Y∩F) of eq. 18 for one foot; a non-finite F/T or COP fails F."""
            f = value_of(force)
            x = value_of(cop[0])
            y = value_of(cop[1])
            if not (math.isfinite(f) and math.isfinite(x) and math.isfinite(y)):
                return False, False
            loaded = f > self._f_min  # F (eq. 18)
            valid = (loaded and self._x_lo <= x <= self._x_hi  # X (eq. 18)
                     and self._y_lo <= y <= self._y_hi)  # Y (eq. 18)
            return loaded, valid

        def _FootInclinations(self, rpy, quaternions):
            """(imu, [α_f^l, α_f^r]) from eqs. 14-16; None where a measurement is unusable."""
            sin, cos = self._ops[0], self._ops[1]
            if not Finite(rpy[:2], self._ops[4]):
                return None, [None, None]
            roll, pitch = rpy[0], rpy[1]  # yaw dropped (eq. 14)
            imu = (cos(roll), sin(roll), cos(pitch), sin(pitch))
            return imu, [FootInclination(*imu, q, self._ops) if Finite(q, self._ops[4])
                         else None for q in quaternions]

        def _Measure(self, context, s):
            """The tick's measurements and eqs. 14-18, as a :class:`TerrainTick`."""
            value_of = self._ops[4]
            rpy = ReadInput(self._imu_rpy, context).tolist()
            quaternions = [ReadInput(port, context).tolist() for port in self._foot_orientation]
            cops = [ReadInput(port, context).tolist() for port in self._cop]
            forces = [ReadInput(port, context).tolist()[0] for port in self._force_z]
            imu, alpha_f = self._FootInclinations(rpy, quaternions)
            contact = [self._ContactSets(cops[k], forces[k], value_of) for k in (0, 1)]
            logic = self._params.use_contact_logic
            probes = (contact[0][1], contact[1][1])
            alpha_t = [TakeOrHold(s.alpha_t_l, alpha_f[0], probes[0], logic),  # eq. 17
                       TakeOrHold(s.alpha_t_r, alpha_f[1], probes[1], logic)]
            return TerrainTick(ops=self._ops, one=self._one, zero=self._zero,
                               use_contact_logic=logic, cop_x_range_m=(self._x_lo, self._x_hi),
                               imu=imu, foot_orientation=quaternions, cop=cops,
                               alpha_f=alpha_f, loaded=(contact[0][0], contact[1][0]),
                               probes=probes, alpha_t=alpha_t, alpha_hat_prev=s.alpha_hat)

        def _CalcTick(self, context):
            s = self._state.Unpack(ReadState(context, self._state_index).tolist())
            tick = self._Measure(context, s)
            refreshed = False
            if self._probe is not None:  # a held foot refreshed another way (a strategy)
                refreshed = self._probe.Refresh(
                    tick, lambda name: ReadInput(self._probe_inputs[name], context).tolist())
            use_l, use_r, selection_state = self._selection.Select(tick, s)
            alpha_t_l, alpha_t_r = tick.alpha_t
            alpha_hat = SupportPhaseEstimate(alpha_t_l, alpha_t_r, use_l, use_r,
                                             s.alpha_hat)  # eq. 19
            if refreshed:
                alpha_hat = self._probe.AfterSupportPhase(tick, alpha_hat)
            filtered, filter_state = self._filter.Step(s.alpha_hat_filtered, alpha_hat, s)
            if self._params.adapt_equilibrium:
                equilibrium = [-filtered[0], -filtered[1]]  # eq. (20)
            else:
                equilibrium = [self._zero, self._zero]
            one, zero = self._one, self._zero
            values = self._tick_layout.Pack(
                alpha_t_l=alpha_t_l, alpha_t_r=alpha_t_r, alpha_hat=alpha_hat,
                alpha_hat_filtered=filtered, **selection_state, **filter_state,
                equilibrium=equilibrium,
                foot_inclination_l=tick.alpha_f[0] if tick.alpha_f[0] is not None else alpha_t_l,
                foot_inclination_r=tick.alpha_f[1] if tick.alpha_f[1] is not None else alpha_t_r,
                foot_valid=[one if tick.probes[0] else zero, one if tick.probes[1] else zero])
            return np.array(values) if T is float else np.array(values, dtype=object)

    return Impl


TerrainEstimator = TerrainEstimator_[None]

__all__ = ["FLOAT_OPS", "FirstOrderLowPass", "FootInclination", "GENERIC_OPS", "LoadedFeet",
           "SupportPhaseEstimate", "TakeOrHold", "TerrainEstimator", "TerrainEstimator_",
           "TerrainEstimatorParams", "TerrainTick", "UnitQuaternion"]
