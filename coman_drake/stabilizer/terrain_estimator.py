"""Terrain inclination estimation from IMU, leg kinematics and foot contact (paper eqs. 14-20).

The ``TerrainEstimator`` block of Fig. 7: each foot is a probe of the terrain while it is firmly
loaded (COP inside a central region of the sole, normal force above a threshold); the support
phase decides which feet the overall estimate comes from; a first-order low-pass filter smooths
the switching; the admittance controller's equilibrium is the opposite of the filtered estimate.
"""

import dataclasses
import math

import numpy as np
from pydrake.autodiffutils import AutoDiffXd
from pydrake.systems.framework import LeafSystem_
from pydrake.systems.scalar_conversion import TemplateSystem

from coman_drake._internal.systems import (
    BlockAccessors,
    CheckPair,
    CheckPeriod,
    DeclareTickCache,
    DeclareTickOutput,
    DeclareTickUpdate,
    ReadInput,
    ReadState,
)


def _CheckRange(name: str, value) -> list:
    """Validates a ``[lower, upper]`` COP range (m): two finite numbers with lower < upper."""
    accepted = "accepted: [lower, upper] in m, two finite numbers with lower < upper"
    try:
        lower, upper = CheckPair(name, value)
    except ValueError as error:
        raise ValueError(f"{error}; {accepted}") from None
    if not lower < upper:
        raise ValueError(f"{name} = {value!r}: empty or inverted range; {accepted}")
    return [lower, upper]


#: The estimator's filters on α̂ (``TerrainEstimatorParams.filter_type``).
FILTER_TYPES = ("first_order", "tracking")
#: ω/ω_c of the critically damped tracking filter whose −3 dB point is at ω_c:
#: |H(ju)|² = (4u² + 1)/(1 + u²)² = 1/2 at u² = 3 + √10.
_TRACKING_BANDWIDTH_RATIO = math.sqrt(3.0 + math.sqrt(10.0))


def _CheckFlag(name: str, value) -> bool:
    """Validates an on/off switch: a bool (numpy bools accepted)."""
    if not isinstance(value, (bool, np.bool_)):
        raise ValueError(f"{name} = {value!r}: must be a bool (True or False)")
    return bool(value)


@dataclasses.dataclass
class TerrainEstimatorParams:
    """Parameters of the terrain inclination estimator (defaults: the paper, Sections 2.2 and 3).

    Attributes:
        cop_x_range_m: ``[x−, x+]``, m: the COP band along the sole's x axis (sole frame) inside
            which a loaded foot is a valid probe of the terrain (set X of eq. 18).
        cop_y_range_m: ``[y−, y+]``, m: the same along the sole's y axis (set Y of eq. 18).
        force_z_min_N: F_z^min, N: a foot is loaded when its normal force exceeds this (set F of
            eq. 18, support phases of eq. 19).
        cutoff_hz: ``[about x, about y]`` cut-off frequencies, Hz, of the first-order low-pass
            filters on α̂ (Section 3: 5 Hz standing; 2 Hz about x for walking); with
            ``filter_type`` "tracking" the −3 dB points of the tracking filters.
        use_contact_logic: ``False`` is the paper's naive baseline α_t = α_f (no X∩Y∩F test in
            eq. 17; eq. 19 still selects feet by their normal force).
        adapt_equilibrium: ``False`` outputs a zero equilibrium instead of eq. (20) (the
            inclination is still estimated).
        fresh_feet_only: ``True`` (ours, for walking; default ``False``, the paper): eq. 19
            combines only the loaded feet whose α_t has been refreshed (X∩Y∩F held) since they
            last touched down. A swing foot lands with the α_t it had when it lifted off, one
            step earlier; on a slope changing at 3.3°/s that value is ~3° stale, and averaging it
            in at heel strike stepped α̂ by ~1.6° (README, "Walking in place").
        edge_hold_max_s: s, (0, inf] (ours; default inf, the paper): how long eq. 17 may hold a
            loaded foot's α_t while its COP is outside the X∩Y band. A foot loaded (F) but out
            of the band for longer than this counts as a probe again (α_t = α_f) until it
            passes eq. 18 or unloads. The paper holds as long as it takes, which is right for a
            foot rotating about its edge for a moment on still ground; on a plate that keeps
            turning, both soles can sit on an edge for a second while the plate turns by 10°
            and α̂ stays where it was (README, issue 16 C). Tried at 0.1 s on the walking
            training family and rejected: a foot on its edge is tilted against the plate, and
            taking its α_f closes a loop through q0 (the baseline fell on 7 of the 16 constant
            and ramp cases it walks without); no scenario sets it.
        per_axis_bands: ``True`` (ours; default ``False``, the paper): eq. 17 refreshes each
            axis of α_t on its own band: the inclination about x (roll) where Y∩F holds, the
            inclination about y (pitch) where X∩F holds. A sole turning about one of its edges
            turns about that edge's line, which lies in the plate: about a lateral edge (a line
            along the sole's x) it rolls and keeps the plate's pitch, about the heel or the toe
            it pitches and keeps the plate's roll. With ``fresh_feet_only`` the freshness and
            eq. 19's choice of feet are per axis as well. Not with a finite
            ``edge_hold_max_s``. Why: on a turning plate the soles sit on a lateral edge in
            ~40 % of their loaded samples (README, issue 16 G), and eq. 18 as written then holds
            the pitch too. Run on the walking training family against a rule written before
            (README, issue 16 H): the sinusoids' walked cases pitch 5.9° at most instead of
            10.4°, but one baseline's pitch rose from 7.1° to 7.4°, over the rule's bound, so no
            scenario sets it. With ``double_support_roll_probe`` as well (README, issue 16 J) the
            same baseline rose from 7.16° to 7.48°, and it stays off.
        double_support_roll_probe: ``True`` (ours; default ``False``, the paper): while both
            feet are loaded (F) and eq. 18 holds a foot's α_t, that foot's inclination about x
            is refreshed from the line between the two COPs instead: both COPs are contact
            points, so both lie in the plate, even on a sole's edge. With the plate normal
            n ∝ [tan α_y, −tan α_x, 1] (eq. 16 inverted) and Δ = c_l − c_r the left COP less the
            right one in the yaw-free IMU frame (IMU, joint kinematics and the F/T COPs: the
            paper's sensors), n·Δ = 0 gives α_x = atan2(Δ_z + tan(α̂_y)·Δ_x, Δ_y), with α̂_y the
            held estimate. Eq. 19's α̂ about x is then the mean of the two feet's. Needs the
            input ports ``sole_position_l``/``_r`` (declared only with this option); not with a
            finite ``edge_hold_max_s``. With ``per_axis_bands`` it acts where a loaded foot
            fails Y (the roll's band), at this tick's α̂_y. Why: on a rolling plate both
            soles sit on a lateral edge in double support, no foot passes eq. 18 and α̂ about x
            stops while the plate rolls on (README, issue 16 C and G). On in exp5,
            exp5-sagittal and exp5-lateral (README, issue 16 I: the training family and its
            rule).
        double_support_edge_pitch: ``True`` (ours; default ``False``, the paper; needs
            ``double_support_roll_probe`` and not ``per_axis_bands``): where the roll probe acts
            (both feet loaded, the COP line well conditioned), a held foot whose COP lies within
            the X band of eq. 18 also refreshes its inclination about y from its own α_f. Its
            COP is off the Y band, so the sole rests on a lateral edge, a line along the sole's
            x that lies in the plate, and the sole's pitch is the plate's (``per_axis_bands``'
            argument, here only in double support, where both soles are loaded). With
            ``fresh_feet_only`` the refresh does not make a stale foot fresh. Why: with the
            probe the roll follows a turning plate in double support while the pitch is still
            held (README, issue 16 I and K). On in exp5, exp5-sagittal and exp5-lateral (README,
            issue 16 K: the training family and its rule).
        filter_type: ``"first_order"`` (the paper: the first-order low-pass of Section 2.2 at
            ``cutoff_hz``) or ``"tracking"`` (ours): a second-order tracking filter per axis
            with the same −3 dB bandwidth, y' = v + 2ω(α̂ − y), v' = ω²(α̂ − y) (critically
            damped, ω = 2π·cutoff_hz/√(3 + √10), at which |H| = 1/√2 at the cut-off). It
            follows a ramp of α̂ without lag, where the first-order filter lags by
            1/(2π·cutoff_hz) (32 ms at 5 Hz), and overshoots a step by 13.5 %. Why: on a
            turning plate the first-order filter's lag is most of the estimate's (README,
            issue 16 K). Adds the rate v (rad/s, 2) to the state. On in exp5, exp5-sagittal and
            exp5-lateral (README, issue 16 L: the training family and its rule).
    """

    cop_x_range_m: list[float] = dataclasses.field(default_factory=lambda: [-0.03, 0.10])
    cop_y_range_m: list[float] = dataclasses.field(default_factory=lambda: [-0.04, 0.04])
    force_z_min_N: float = 10.0
    cutoff_hz: list[float] = dataclasses.field(default_factory=lambda: [5.0, 5.0])
    use_contact_logic: bool = True
    adapt_equilibrium: bool = True
    fresh_feet_only: bool = False
    edge_hold_max_s: float = math.inf
    per_axis_bands: bool = False
    double_support_roll_probe: bool = False
    double_support_edge_pitch: bool = False
    filter_type: str = "first_order"

    def __post_init__(self):
        self.validate()

    def validate(self, prefix: str = "TerrainEstimatorParams"):
        """Checks every field (raises ValueError naming ``<prefix>.<field>`` and its range);
        returns self. Called by ``__post_init__``, by the estimator and by the scenario.
        """
        prefix = prefix + "."
        self.cop_x_range_m = _CheckRange(prefix + "cop_x_range_m", self.cop_x_range_m)
        self.cop_y_range_m = _CheckRange(prefix + "cop_y_range_m", self.cop_y_range_m)
        force = self.force_z_min_N
        if isinstance(force, (bool, np.bool_)) or not isinstance(force, (int, float, np.number)):
            raise ValueError(f"{prefix}force_z_min_N = {force!r}: must be a number of newtons; "
                             "accepted range [0, inf) N")
        if not (np.isfinite(force) and force >= 0.0):
            raise ValueError(f"{prefix}force_z_min_N = {force!r}: accepted range [0, inf) N")
        self.force_z_min_N = float(force)
        try:
            self.cutoff_hz = CheckPair(prefix + "cutoff_hz", self.cutoff_hz, positive=True)
        except ValueError as error:
            if "accepted range" in str(error):
                raise
            raise ValueError(f"{error}; accepted range (0, inf) Hz for each axis") from None
        self.use_contact_logic = _CheckFlag(prefix + "use_contact_logic",
                                            self.use_contact_logic)
        self.adapt_equilibrium = _CheckFlag(prefix + "adapt_equilibrium",
                                            self.adapt_equilibrium)
        self.fresh_feet_only = _CheckFlag(prefix + "fresh_feet_only", self.fresh_feet_only)
        hold = self.edge_hold_max_s
        if isinstance(hold, (bool, np.bool_)) or not isinstance(hold, (int, float, np.number)) \
                or math.isnan(hold) or hold <= 0.0:
            raise ValueError(f"{prefix}edge_hold_max_s = {hold!r}: must be a number of seconds; "
                             "accepted range (0, inf] s (inf: the paper's eq. 17)")
        self.edge_hold_max_s = float(hold)
        self.per_axis_bands = _CheckFlag(prefix + "per_axis_bands", self.per_axis_bands)
        if self.per_axis_bands and math.isfinite(self.edge_hold_max_s):
            raise ValueError(f"{prefix}per_axis_bands = true with edge_hold_max_s = "
                             f"{self.edge_hold_max_s}: use one of the two (edge_hold_max_s: inf "
                             "with per_axis_bands)")
        self.double_support_roll_probe = _CheckFlag(prefix + "double_support_roll_probe",
                                                    self.double_support_roll_probe)
        if self.double_support_roll_probe and math.isfinite(self.edge_hold_max_s):
            raise ValueError(f"{prefix}double_support_roll_probe = true with edge_hold_max_s = "
                             f"{self.edge_hold_max_s}: it needs edge_hold_max_s: inf")
        self.double_support_edge_pitch = _CheckFlag(prefix + "double_support_edge_pitch",
                                                    self.double_support_edge_pitch)
        if self.double_support_edge_pitch and (self.per_axis_bands
                                               or not self.double_support_roll_probe):
            raise ValueError(f"{prefix}double_support_edge_pitch = true needs "
                             "double_support_roll_probe: true and per_axis_bands: false (they "
                             f"are {self.double_support_roll_probe} and {self.per_axis_bands})")
        if self.filter_type not in FILTER_TYPES:
            raise ValueError(f"{prefix}filter_type = {self.filter_type!r}: accepted values "
                             f"{list(FILTER_TYPES)}")
        return self


def _val(x):
    """The value of a scalar: ``x.value()`` for AutoDiffXd, ``x`` itself for a float."""
    return x.value() if isinstance(x, AutoDiffXd) else x


def _identity(x):
    return x


#: Elementary functions per scalar type: (sin, cos, atan2, sqrt, value-of). The float tick works
#: on plain Python floats with the C library's functions (the same ones AutoDiffXd calls, so both
#: scalar types give bit-identical values); AutoDiffXd goes through numpy's object dispatch.
_FLOAT_OPS = (math.sin, math.cos, math.atan2, math.sqrt, _identity)
_GENERIC_OPS = (np.sin, np.cos, np.arctan2, np.sqrt, _val)

# Layout of the discrete state (one group of 8, plus 2 freshness flags with ``fresh_feet_only``
# and then 2 edge timers with a finite ``edge_hold_max_s``) and of the per-tick vector (state
# then outputs; the outputs' offsets below follow the 8-entry state and shift by the 2 or 4
# extra entries).
_ALPHA_T_L = 0  # α_t^l (2), rad
_ALPHA_T_R = 2  # α_t^r (2), rad
_ALPHA_HAT = 4  # α̂_t (2), rad
_FILTERED = 6  # α̂_t^filter (2), rad
_NUM_STATES = 8
_FRESH = 8  # with fresh_feet_only: α_t^l, α_t^r refreshed since touch-down, 0/1 (2)
# then, with a finite edge_hold_max_s: the time each foot has been loaded outside the band, s (2)
_EQUILIBRIUM = 8  # q0 (2), rad
_ALPHA_F_L = 10  # α_f^l (2), rad
_ALPHA_F_R = 12  # α_f^r (2), rad
_VALID = 14  # X∩Y∩F for left, right (2)
_TICK_SIZE = 16
#: m: the two COPs must lie at least this far apart across the feet (half a sole's width,
#: coman_facts.md §1) for the double-support roll probe; nearer, a 1 mm height error is > 1.1°.
_LINE_MIN_DY_M = 0.05
#: The probe's largest |Δ_x|/Δ_y: the held α̂_y enters its roll as Δ_x·(tan α_y − tan α̂_y)/Δ_y,
#: so an error of 5° in the held pitch (the size seen on the training sinusoids) costs at most
#: 1° of roll; a heel-to-toe COP line (|Δ_x|/Δ_y ~1.3 at a landing) would cost ~5°.
_LINE_MAX_SLANT = 0.2


def _Finite(values, value_of) -> bool:
    """True when every scalar in ``values`` has a finite value."""
    for x in values:
        if not math.isfinite(value_of(x)):
            return False
    return True


def _UnitQuaternion(q, ops):
    """``q`` ``[w, x, y, z]`` divided by its norm, or None when the norm is not finite or ~0."""
    sqrt, value_of = ops[3], ops[4]
    w, x, y, z = q
    norm_sq = w * w + x * x + y * y + z * z
    n2 = value_of(norm_sq)
    if not (math.isfinite(n2) and n2 > 1e-12):
        return None
    norm = sqrt(norm_sq)
    return w / norm, x / norm, y / norm, z / norm


def _FootInclination(c_r, s_r, c_p, s_p, q, ops):
    """α_f = [about x, about y] (rad) of one sole, or None when the quaternion is unusable.

    Args:
        c_r: cos(roll) of the IMU.
        s_r: sin(roll) of the IMU.
        c_p: cos(pitch) of the IMU.
        s_p: sin(pitch) of the IMU.
        q: ``[w, x, y, z]`` orientation of the sole frame in the waist frame (any norm > 0).
        ops: the elementary functions of the scalar type.
    """
    atan2 = ops[2]
    unit = _UnitQuaternion(q, ops)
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


def _CopInWaist(q, p, cop, ops):
    """The COP ``[x, y]`` of one sole frame (quaternion ``q`` ``[w, x, y, z]`` and origin ``p``
    in the waist frame) as a point of the waist frame, m; None when ``q`` is unusable.
    """
    unit = _UnitQuaternion(q, ops)
    if unit is None:
        return None
    w, x, y, z = unit
    # p + R·[c_x, c_y, 0], with R's first two columns from the unit quaternion.
    col0 = (1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y + w * z), 2.0 * (x * z - w * y))
    col1 = (2.0 * (x * y - w * z), 1.0 - 2.0 * (x * x + z * z), 2.0 * (y * z + w * x))
    return [p[i] + cop[0] * col0[i] + cop[1] * col1[i] for i in range(3)]


def _LineRoll(cos_roll, sin_roll, cos_pitch, sin_pitch, cop_l_waist, cop_r_waist, alpha_hat_y,
              ops):
    """α_x (rad) of the plane through both COPs at the pitch ``alpha_hat_y`` (the double-support
    roll probe, ours), or None when the COPs are too close across the feet or their line
    runs too far along x (``_LINE_MIN_DY_M``, ``_LINE_MAX_SLANT``).

    Args:
        cos_roll: cos of the IMU's roll.
        sin_roll: sin of the IMU's roll.
        cos_pitch: cos of the IMU's pitch.
        sin_pitch: sin of the IMU's pitch.
        cop_l_waist: the left COP in the waist frame, m.
        cop_r_waist: the right COP in the waist frame, m.
        alpha_hat_y: the held estimate about y, rad.
        ops: the elementary functions of the scalar type.
    """
    sin, cos, atan2, _, value_of = ops
    d = [cop_l_waist[i] - cop_r_waist[i] for i in range(3)]
    # Δ = R_IMU·(c_l − c_r), R_IMU = R_y(pitch)·R_x(roll) (eqs. 14, 15).
    d_y = cos_roll * d[1] - sin_roll * d[2]
    d_z1 = sin_roll * d[1] + cos_roll * d[2]
    d_x = cos_pitch * d[0] + sin_pitch * d_z1
    d_z = -sin_pitch * d[0] + cos_pitch * d_z1
    if not (value_of(d_y) >= _LINE_MIN_DY_M and abs(value_of(d_x)) <= _LINE_MAX_SLANT
            * value_of(d_y)):
        return None
    # n·Δ = 0, n ∝ [tan α_y, −tan α_x, 1] (eq. 16 inverted): tan α_x = (Δ_z + tan α_y·Δ_x)/Δ_y
    return atan2(d_z * cos(alpha_hat_y) + sin(alpha_hat_y) * d_x, d_y * cos(alpha_hat_y))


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
            sole_position_l (3), sole_position_r (3): each sole frame's origin in the waist
                frame, m (forward kinematics); only with ``double_support_roll_probe``.

        Output ports:
            terrain_inclination (2): α̂_t^filter, the low-pass filtered estimate, rad.
            equilibrium (2): q0 = −α̂_t^filter (eq. 20), rad; zeros when
                ``adapt_equilibrium`` is False.
            terrain_inclination_raw (2): α̂_t before filtering (eq. 19), rad.
            foot_inclination_l (2): α_f^l, the left sole's inclination (eq. 16), rad; while
                the IMU or that foot's quaternion is not finite it repeats α_t^l.
            foot_inclination_r (2): α_f^r, the same for the right foot, rad.
            foot_valid (2): 1.0 where X∩Y∩F (eq. 18) holds for the left, right foot, else 0.0.

        State (one discrete group of 8, initial zeros: flat ground assumed):
            ``[α_t^l (2), α_t^r (2), α̂_t (2), α̂_t^filter (2)]``, rad.

        Parameters:
            params: a ``TerrainEstimatorParams`` (COP ranges in m, F_z^min in N, cut-offs in Hz,
                the two switches).
            period_s: the control period T, s (the periodic update's period, offset 0).

        Faults: a non-finite normal force or COP means "no reliable contact" for that foot (F
        fails, in eq. 18 and in eq. 19); a non-finite IMU roll/pitch or quaternion (or a zero
        quaternion) means no reliable orientation, and the affected feet hold α_t. Outputs
        stay finite. Logic is decided on values, so AutoDiffXd derivatives flow through the
        branch taken.
        """

        def _construct(self, params: TerrainEstimatorParams, period_s: float = 0.001,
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
            # Discrete first-order low-pass gain per axis: a = 1 − exp(−2π f_c T).
            self._gain = tuple(float(1.0 - np.exp(-2.0 * np.pi * f * self._period_s))
                               for f in p.cutoff_hz)
            self._ops = _FLOAT_OPS if T is float else _GENERIC_OPS
            self._one = 1.0 if T is float else T(1.0)
            self._zero = 0.0 if T is float else T(0.0)

            self._imu_rpy = self.DeclareVectorInputPort("imu_rpy", 3)
            self._foot_orientation_l = self.DeclareVectorInputPort("foot_orientation_l", 4)
            self._foot_orientation_r = self.DeclareVectorInputPort("foot_orientation_r", 4)
            self._cop_l = self.DeclareVectorInputPort("cop_l", 2)
            self._cop_r = self.DeclareVectorInputPort("cop_r", 2)
            self._force_z_l = self.DeclareVectorInputPort("force_z_l", 1)
            self._force_z_r = self.DeclareVectorInputPort("force_z_r", 1)
            self._line = p.double_support_roll_probe
            if self._line:  # the double-support roll probe's sole origins (ours)
                self._sole_position = [self.DeclareVectorInputPort(f"sole_position_{side}", 3)
                                       for side in "lr"]

            self._fresh = p.fresh_feet_only
            self._edge_hold = math.isfinite(p.edge_hold_max_s)
            self._per_axis = p.per_axis_bands
            # The freshness flags (per foot, or per foot and axis with per_axis_bands) and the
            # edge timers extend the state.
            n_fresh = (4 if self._per_axis else 2) if self._fresh else 0
            self._tracking = p.filter_type == "tracking"
            # ... and, with the tracking filter (ours), its rate per axis.
            shift = n_fresh + (2 if self._edge_hold else 0) + (2 if self._tracking else 0)
            self._timers = _NUM_STATES + n_fresh
            self._rates = self._timers + (2 if self._edge_hold else 0)
            self._omega = tuple(2.0 * math.pi * f / _TRACKING_BANDWIDTH_RATIO
                                for f in p.cutoff_hz)
            n_states = _NUM_STATES + shift
            self._state_index = self.DeclareDiscreteState(n_states)
            self._tick = DeclareTickCache(self, "tick", _TICK_SIZE + shift, self._CalcTick, T)

            self._terrain_inclination = DeclareTickOutput(
                self, "terrain_inclination", self._tick, _FILTERED, 2)
            self._equilibrium = DeclareTickOutput(
                self, "equilibrium", self._tick, _EQUILIBRIUM + shift, 2)
            self._terrain_inclination_raw = DeclareTickOutput(
                self, "terrain_inclination_raw", self._tick, _ALPHA_HAT, 2)
            self._foot_inclination_l = DeclareTickOutput(
                self, "foot_inclination_l", self._tick, _ALPHA_F_L + shift, 2)
            self._foot_inclination_r = DeclareTickOutput(
                self, "foot_inclination_r", self._tick, _ALPHA_F_R + shift, 2)
            self._foot_valid = DeclareTickOutput(self, "foot_valid", self._tick,
                                                 _VALID + shift, 2)
            DeclareTickUpdate(self, self._period_s, self._tick, self._state_index, 0, n_states)

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other._params, other._period_s, converter=converter)

        def state_names(self) -> tuple:
            """Names of the discrete state entries: α_t per foot, α̂ and α̂ filtered (rad, per
            axis), then with ``fresh_feet_only`` the freshness flags of the left and right foot,
            then with a finite ``edge_hold_max_s`` the time each foot has been loaded outside the
            X∩Y band, s. With ``per_axis_bands`` the freshness flags are per foot and axis
            (``fresh_l_x``, ``fresh_l_y``, ``fresh_r_x``, ``fresh_r_y``). With ``filter_type``
            "tracking", last, the tracking filter's rate per axis, rad/s.
            """
            names = [f"{name}_{a}" for name in ("alpha_t_l", "alpha_t_r", "alpha_hat",
                                                "alpha_hat_filtered") for a in "xy"]
            if self._fresh and self._per_axis:
                names += ["fresh_l_x", "fresh_l_y", "fresh_r_x", "fresh_r_y"]
            elif self._fresh:
                names += ["fresh_l", "fresh_r"]
            if self._edge_hold:
                names += ["edge_time_l", "edge_time_r"]
            if self._tracking:
                names += ["alpha_hat_rate_x", "alpha_hat_rate_y"]
            return tuple(names)

        def _Contact(self, cop, force, value_of):
            """(loaded, valid): F of eq. (18) and X∩Y∩F; non-finite F/T or COP fails F."""
            f = value_of(force)
            x = value_of(cop[0])
            y = value_of(cop[1])
            if not (math.isfinite(f) and math.isfinite(x) and math.isfinite(y)):
                return False, False
            loaded = f > self._f_min  # F (eq. 18)
            valid = (loaded and self._x_lo <= x <= self._x_hi  # X (eq. 18)
                     and self._y_lo <= y <= self._y_hi)  # Y (eq. 18)
            return loaded, valid

        def _AxisProbes(self, cop, loaded, value_of) -> list:
            """[about x, about y]: Y∩F and X∩F of eq. 18, the per-axis bands (per_axis_bands)."""
            if not loaded:
                return [False, False]
            x, y = value_of(cop[0]), value_of(cop[1])
            return [self._y_lo <= y <= self._y_hi, self._x_lo <= x <= self._x_hi]

        def _CalcTickPerAxis(self, s, alpha_f_l, alpha_f_r, cop_l, cop_r, loaded_l, loaded_r,
                             alpha_t_l, alpha_t_r, alpha_hat, value_of, line_roll_of=None):
            """Eqs. 17 and 19 with per-axis bands (``per_axis_bands``, ours): returns α_t^l,
            α_t^r, α̂ and the freshness flags (4, with ``fresh_feet_only``; else empty).
            ``line_roll_of(alpha_hat_y)``, with ``double_support_roll_probe``: the probe's roll
            at this tick's pitch estimate, rad, or None.
            """
            logic = self._params.use_contact_logic
            probes = (self._AxisProbes(cop_l, loaded_l, value_of),
                      self._AxisProbes(cop_r, loaded_r, value_of))
            alpha_t = [list(alpha_t_l), list(alpha_t_r)]
            for k, alpha_f in enumerate((alpha_f_l, alpha_f_r)):
                if alpha_f is not None:  # eq. 17, each axis on its own band
                    for a in (0, 1):
                        if probes[k][a] or not logic:
                            alpha_t[k][a] = alpha_f[a]
            use = [[loaded_l, loaded_l], [loaded_r, loaded_r]]
            fresh = []
            if self._fresh:  # a loaded foot counts in an axis of eq. 19 once it was refreshed
                for k, loaded in enumerate((loaded_l, loaded_r)):
                    for a in (0, 1):
                        use[k][a] = loaded and (value_of(s[_FRESH + 2 * k + a]) > 0.5
                                                or probes[k][a])
                        fresh.append(self._one if use[k][a] else self._zero)
            alpha_hat = list(alpha_hat)
            for a in (0, 1):  # eq. 19 per axis; no foot for an axis: hold
                if use[0][a] and use[1][a]:
                    alpha_hat[a] = 0.5 * (alpha_t[0][a] + alpha_t[1][a])
                elif use[0][a]:
                    alpha_hat[a] = alpha_t[0][a]
                elif use[1][a]:
                    alpha_hat[a] = alpha_t[1][a]
            if line_roll_of is not None and logic and loaded_l and loaded_r and not (
                    probes[0][0] and probes[1][0]):
                roll = line_roll_of(alpha_hat[1])  # at this tick's pitch, refreshed or held
                if roll is not None:  # a foot outside Y takes the COP line's roll (ours)
                    for k in (0, 1):
                        if not probes[k][0]:
                            alpha_t[k][0] = roll
                    alpha_hat[0] = 0.5 * (alpha_t[0][0] + alpha_t[1][0])  # eq. 19 about x
            return alpha_t[0], alpha_t[1], alpha_hat, fresh

        def _CalcTick(self, context):
            ops = self._ops
            sin, cos, _, _, value_of = ops
            s = ReadState(context, self._state_index).tolist()
            rpy = ReadInput(self._imu_rpy, context).tolist()
            q_l = ReadInput(self._foot_orientation_l, context).tolist()
            q_r = ReadInput(self._foot_orientation_r, context).tolist()
            cop_l = ReadInput(self._cop_l, context).tolist()
            cop_r = ReadInput(self._cop_r, context).tolist()
            f_l = ReadInput(self._force_z_l, context).tolist()[0]
            f_r = ReadInput(self._force_z_r, context).tolist()[0]

            alpha_t_l = s[_ALPHA_T_L:_ALPHA_T_L + 2]
            alpha_t_r = s[_ALPHA_T_R:_ALPHA_T_R + 2]
            alpha_hat = s[_ALPHA_HAT:_ALPHA_HAT + 2]
            filtered = s[_FILTERED:_FILTERED + 2]
            # The tracking filter's rate (ours), rad/s; none with the paper's filter.
            rates = s[self._rates:self._rates + 2] if self._tracking else []

            # α_f per foot (eqs. 14-16); None when the orientation measurement is unusable.
            alpha_f_l = alpha_f_r = None
            imu = None  # (cos, sin) of the IMU's roll and pitch, when finite
            if _Finite(rpy[:2], value_of):
                roll, pitch = rpy[0], rpy[1]  # yaw dropped (eq. 14)
                c_r, s_r, c_p, s_p = imu = cos(roll), sin(roll), cos(pitch), sin(pitch)
                if _Finite(q_l, value_of):
                    alpha_f_l = _FootInclination(c_r, s_r, c_p, s_p, q_l, ops)
                if _Finite(q_r, value_of):
                    alpha_f_r = _FootInclination(c_r, s_r, c_p, s_p, q_r, ops)

            loaded_l, valid_l = self._Contact(cop_l, f_l, value_of)
            loaded_r, valid_r = self._Contact(cop_r, f_r, value_of)
            if self._per_axis:
                line_roll_of = None
                if self._line:
                    def line_roll_of(alpha_hat_y):
                        return self._LineRollOf(context, imu, q_l, q_r, cop_l, cop_r,
                                                alpha_hat_y)
                alpha_t_l, alpha_t_r, alpha_hat, fresh = self._CalcTickPerAxis(
                    s, alpha_f_l, alpha_f_r, cop_l, cop_r, loaded_l, loaded_r, alpha_t_l,
                    alpha_t_r, alpha_hat, value_of, line_roll_of)
                return self._Outputs(alpha_t_l, alpha_t_r, alpha_hat, filtered, rates, fresh, [],
                                     alpha_f_l, alpha_f_r, valid_l, valid_r)
            logic = self._params.use_contact_logic
            probe_l, probe_r = valid_l, valid_r
            timers = []
            if self._edge_hold:  # ours: a loaded foot held outside the band too long probes
                edge = []
                for k, (loaded, valid) in enumerate(((loaded_l, valid_l), (loaded_r, valid_r))):
                    held = s[self._timers + k] + self._period_s if loaded and not valid \
                        else self._zero
                    # Half a tick of margin: the summed periods carry rounding.
                    edge.append(value_of(held) > self._params.edge_hold_max_s
                                + 0.5 * self._period_s)
                    timers.append(held)
                probe_l, probe_r = valid_l or edge[0], valid_r or edge[1]
            # α_t = α_f if X∩Y∩F (or always, without the contact logic), else hold (eq. 17).
            if alpha_f_l is not None and (probe_l or not logic):
                alpha_t_l = alpha_f_l
            if alpha_f_r is not None and (probe_r or not logic):
                alpha_t_r = alpha_f_r
            line = False
            if self._line and logic and loaded_l and loaded_r and not (probe_l and probe_r):
                line_roll = self._LineRollOf(context, imu, q_l, q_r, cop_l, cop_r, alpha_hat[1])
                if line_roll is not None:  # ours: the roll of a held foot from the COP line
                    line = True
                    if not probe_l:
                        alpha_t_l = [line_roll, self._HeldPitch(alpha_t_l, alpha_f_l, cop_l)]
                    if not probe_r:
                        alpha_t_r = [line_roll, self._HeldPitch(alpha_t_r, alpha_f_r, cop_r)]

            fresh = []
            if self._fresh:  # a loaded foot counts in eq. 19 once α_t was refreshed
                fresh_l = loaded_l and (value_of(s[_FRESH]) > 0.5 or probe_l)
                fresh_r = loaded_r and (value_of(s[_FRESH + 1]) > 0.5 or probe_r)
                loaded_l, loaded_r = fresh_l, fresh_r
                one, zero = self._one, self._zero
                fresh = [one if fresh_l else zero, one if fresh_r else zero]

            # α̂ by support phase (eq. 19); neither foot loaded: hold.
            if loaded_l and loaded_r:
                alpha_hat = [0.5 * (alpha_t_l[0] + alpha_t_r[0]),
                             0.5 * (alpha_t_l[1] + alpha_t_r[1])]
            elif loaded_l:
                alpha_hat = alpha_t_l
            elif loaded_r:
                alpha_hat = alpha_t_r
            if line:  # both feet carry this tick's roll: eq. 19's double-support mean about x
                alpha_hat = [0.5 * (alpha_t_l[0] + alpha_t_r[0]), alpha_hat[1]]

            return self._Outputs(alpha_t_l, alpha_t_r, alpha_hat, filtered, rates, fresh, timers,
                                 alpha_f_l, alpha_f_r, valid_l, valid_r)

        def _HeldPitch(self, alpha_t, alpha_f, cop):
            """A held foot's α_t about y under the roll probe: held (eq. 17), or with
            ``double_support_edge_pitch`` (ours) its own α_f about y where its COP lies within
            the X band (the sole on a lateral edge, whose line lies in the plate).
            """
            if (self._params.double_support_edge_pitch and alpha_f is not None
                    and self._x_lo <= self._ops[4](cop[0]) <= self._x_hi):
                return alpha_f[1]
            return alpha_t[1]

        def _LineRollOf(self, context, imu, q_l, q_r, cop_l, cop_r, alpha_hat_y):
            """The double-support roll probe (ours) from this tick's inputs, rad, or None when
            a measurement it needs is not finite or the COPs' line is ill-conditioned. ``imu``:
            (cos, sin) of the IMU's roll and pitch as ``_CalcTick`` computed them, or None.
            """
            ops = self._ops
            p_l, p_r = (ReadInput(port, context).tolist() for port in self._sole_position)
            if imu is None or not _Finite(q_l + q_r + p_l + p_r, ops[4]):
                return None
            c_l = _CopInWaist(q_l, p_l, cop_l, ops)
            c_r = _CopInWaist(q_r, p_r, cop_r, ops)
            if c_l is None or c_r is None:
                return None
            return _LineRoll(*imu, c_l, c_r, alpha_hat_y, ops)

        def _Outputs(self, alpha_t_l, alpha_t_r, alpha_hat, filtered, rates, fresh, timers,
                     alpha_f_l, alpha_f_r, valid_l, valid_r):
            """The tick vector: the filter (eq. 20's input), q0 and the outputs. ``filtered``:
            the last filtered α̂ (2); ``rates``: the tracking filter's last rate (2), or [].
            """
            if self._tracking:  # ours: critically damped, semi-implicit Euler at the period
                dt = self._period_s
                out, new_rates = [], []
                for a in (0, 1):
                    w, e = self._omega[a], alpha_hat[a] - filtered[a]
                    rate = rates[a] + dt * w * w * e  # v' = ω²(α̂ − y)
                    out.append(filtered[a] + dt * (rate + 2.0 * w * e))  # y' = v + 2ω(α̂ − y)
                    new_rates.append(rate)
                filtered, rates = out, new_rates
            else:  # the paper's first-order low-pass per axis: y ← y + a·(α̂ − y)
                a_x, a_y = self._gain
                filtered = [filtered[0] + a_x * (alpha_hat[0] - filtered[0]),
                            filtered[1] + a_y * (alpha_hat[1] - filtered[1])]
            if self._params.adapt_equilibrium:
                equilibrium = [-filtered[0], -filtered[1]]  # eq. (20)
            else:
                equilibrium = [self._zero, self._zero]
            if alpha_f_l is None:
                alpha_f_l = alpha_t_l
            if alpha_f_r is None:
                alpha_f_r = alpha_t_r
            one, zero = self._one, self._zero
            return (alpha_t_l + alpha_t_r + alpha_hat + filtered + fresh + timers + rates
                    + equilibrium
                    + alpha_f_l + alpha_f_r
                    + [one if valid_l else zero, one if valid_r else zero])

    return Impl


TerrainEstimator = TerrainEstimator_[None]
