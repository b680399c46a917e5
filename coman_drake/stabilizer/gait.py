"""The walking-in-place pattern of Experiment V (paper Section 3.5, Figs. 16-18).

In Experiment V COMAN walks on the spot: the feet only rise and fall and keep their horizontal
positions, so Σ_B (the midpoint of the ankles' sole projections) stays a fixed inertial frame and
the stabiliser of Fig. 7 runs unchanged. "The walking pattern generated desired COM and feet
trajectories"; the admittance controller's COM "was superimposed with the original COM
trajectory to form a new COM reference", and "the new COM reference and the original feet
trajectory were the inputs for the inverse kinematics" (Section 3.5).

The paper's pattern comes from its reference [10] (COM state regulation) and is not given. This
module generates a plausible stand-in with the same structure: a lateral COM sway that puts the
COM toward the stance foot, synchronised with vertical lifts of the other foot, with a smooth
start and stop. Everything is a closed-form function of time (:func:`WalkInPlaceSample`); the
:class:`WalkInPlacePattern` block samples it once per control tick.

Timing (all times in s; T = ``step_time_s``, D = ``double_support_fraction``·T, N = ``num_steps``,
t_w = ``start_time_s`` + ``start_ramp_s`` the start of walking)::

    [0, start_time_s)             standing still
    [start_time_s, t_w)           the sway amplitude ramps in; both feet down
    step k = 0 .. N−1             [t_w + kT, t_w + (k+1)T): D/2 double support,
                                  single support from lift-off t_w + kT + D/2
                                  to touch-down t_w + (k+1)T − D/2, D/2 double support
    [t_w + NT, + stop_ramp_s)     the sway amplitude ramps out; both feet down (another
                                  ``stop`` may take one more step in it, see below)
    afterwards                    standing still (total_duration_s())

Step k swings ``first_swing`` for even k and the other foot for odd k. The COM sway is
y(t) = σ·A·e(t)·sin(π (t − t_w)/T): a sinusoid with the period 2T of a step pair, zero at every
step boundary (mid double support) and at its extreme ±A in the middle of each single support,
where the lift peaks; σ = +1 when the right foot swings first (the COM goes first to the left
foot, at +y in Σ_B). The envelope e(t) rises from 0 to 1 over the start ramp and falls back over
the stop ramp by the quintic smoothstep, so the COM offset is C² everywhere. The swing foot rises
by h·64 s³(1 − s)³, s ∈ [0, 1] the fraction of single support elapsed: zero height, velocity and
acceleration at lift-off and touch-down, height h = ``lift_height_m`` at mid-swing.

How the sway stops: the sinusoid runs on past the last step under the envelope's ramp-out
(:class:`FadeStop`), so after the last landing the COM swings out once more (to about 0.8 A for
the default ramp) and back, with both feet down. A pattern may be given another stop (the
``stop`` strategy of :class:`WalkInPlacePattern` and the functions here), e.g. the stopping step
of ``coman_drake.extensions.stopping_step``.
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
    CheckNumber,
    CheckPeriod,
    DeclareTickCache,
    DeclareTickOutput,
    DeclareTickUpdate,
    ReadState,
)

#: ``support_phase`` encoding: both feet down (planned).
DOUBLE_SUPPORT = 0.0
#: ``support_phase`` encoding: standing on the left foot, the right foot swinging.
LEFT_SUPPORT = 1.0
#: ``support_phase`` encoding: standing on the right foot, the left foot swinging.
RIGHT_SUPPORT = 2.0
#: Accepted values of ``WalkInPlaceParams.first_swing``.
SWING_SIDES = ("left", "right")

#: A single support shorter than this many control ticks is refused (the lift would not be
#: sampled).
MIN_SINGLE_SUPPORT_TICKS = 4


@dataclasses.dataclass
class WalkInPlaceParams(Config):
    """Parameters of the walking-in-place pattern (Section 3.5; see the module docstring).

    The defaults are not from the paper (its pattern, ref. [10], is not given): 0.8 s steps
    (a 1.6 s step pair) with 30 % double support, 3 cm lifts, and a 5.8 cm sway. For the
    linear inverted pendulum of the lower body (COM 0.35 m above Σ_B) the sway's ZMP swings by
    ±0.090 m (:func:`LinearPendulumZmpAmplitude`): over the stance sole (ankle at ±0.0726 m, sole
    ±0.05 m about it) throughout single support, comparable with the COP of Fig. 18(b), which
    "varied between two feet approximately within ±0.1 m".

    Attributes:
        step_time_s: T, duration of one step = one single support + one double support, s
            (0, 10].
        double_support_fraction: D/T, the fraction of each step with both feet down, (0, 1).
        lift_height_m: h, peak height of the swing foot above its standing pose, m [0, 0.1].
        sway_amplitude_m: A, peak lateral COM offset (toward the stance foot), m [0, 0.15].
        start_time_s: standing still until this time, s [0, inf).
        start_ramp_s: duration over which the sway amplitude ramps in before the first lift
            (default 2T: one sway cycle), s (0, 60].
        stop_ramp_s: duration over which the sway ramps out after the last step (or holds a
            ``stop`` strategy's own ending), s (0, 60].
        num_steps: N, number of steps (lifts, alternating feet), an int [0, 100000].
        first_swing: ``"right"`` or ``"left"``: the foot lifted first (step 0).
    """

    step_time_s: float = Field(0.8, "s", "(0, 10]")
    double_support_fraction: float = Field(0.3, "", "(0, 1)")
    lift_height_m: float = Field(0.03, "m", "[0, 0.1]")
    sway_amplitude_m: float = Field(0.058, "m", "[0, 0.15]")
    start_time_s: float = Field(1.0, "s", "[0, inf)")
    start_ramp_s: float = Field(1.6, "s", "(0, 60]")
    stop_ramp_s: float = Field(1.6, "s", "(0, 60]")
    num_steps: int = Field(20, "", "[0, 100000]")
    first_swing: str = Field("right", choices=SWING_SIDES)

    def double_support_s(self) -> float:
        """D, the double-support time of one step, s (half before, half after the lift)."""
        return self.double_support_fraction * self.step_time_s

    def single_support_s(self) -> float:
        """T − D, the single-support (swing) time of one step, s."""
        return self.step_time_s - self.double_support_s()

    def walk_start_s(self) -> float:
        """t_w: end of the start ramp, start of step 0, s."""
        return self.start_time_s + self.start_ramp_s

    def walk_end_s(self) -> float:
        """End of step N − 1 and start of the stop ramp, s (the end of the measured walk)."""
        return self.walk_start_s() + self.num_steps * self.step_time_s

    def total_duration_s(self) -> float:
        """Time at which the stop ramp is complete and the robot stands still again, s."""
        return self.walk_end_s() + self.stop_ramp_s

    def lift_off_s(self, k: int) -> float:
        """Lift-off time of step k (0-based), s."""
        return self.walk_start_s() + k * self.step_time_s + 0.5 * self.double_support_s()

    def touch_down_s(self, k: int) -> float:
        """Touch-down time of step k (0-based), s; step k counts as completed from then on."""
        return self.walk_start_s() + (k + 1) * self.step_time_s - 0.5 * self.double_support_s()

    def swing_side(self, k: int) -> str:
        """``"left"`` or ``"right"``: the foot lifted in step k."""
        other = SWING_SIDES[1 - SWING_SIDES.index(self.first_swing)]
        return self.first_swing if k % 2 == 0 else other


def LinearPendulumZmpAmplitude(params: WalkInPlaceParams, com_height_m: float = 0.35,
                               gravity_mps2: float = 9.81) -> float:
    """Lateral ZMP amplitude (m) of the steady sway for a linear inverted pendulum.

    For y = A sin(Ωt), Ω = π/T, the pendulum's ZMP is y − ÿ/ω² = A (1 + Ω²/ω²) sin(Ωt) with
    ω² = g/z_com: the COP the sway asks of the stance foot at mid single support.
    """
    omega_sq = gravity_mps2 / com_height_m
    big_omega = math.pi / params.step_time_s
    return params.sway_amplitude_m * (1.0 + big_omega * big_omega / omega_sq)


def _SmoothStep(x: float) -> float:
    """Quintic smoothstep on [0, 1]: 0 → 1 with zero first and second derivatives at both ends."""
    if x <= 0.0:
        return 0.0
    if x >= 1.0:
        return 1.0
    return x * x * x * (10.0 + x * (-15.0 + 6.0 * x))


class FadeStop:
    """The pattern's stop: the sway ramps out after the last step (module docstring).

    The interface of a ``stop`` strategy: :meth:`ExtraSteps` (steps lifted after the N walked),
    :meth:`Settling` and :meth:`Sway` (the sway while the stop sets it), :meth:`Check`.
    """

    def ExtraSteps(self, p: WalkInPlaceParams) -> int:
        """Steps lifted after the ``num_steps`` walked: none."""
        return 0

    def Settling(self, p: WalkInPlaceParams, t: float) -> bool:
        """Whether the stop, not the sinusoid, sets the sway at time t (s): never."""
        return False

    def Sway(self, p: WalkInPlaceParams, t: float) -> float:
        """The sway the stop sets at time t (s), m (only where :meth:`Settling`)."""
        raise NotImplementedError("FadeStop never sets the sway")

    def Check(self, p: WalkInPlaceParams, prefix: str):
        """Raises ValueError where the pattern's timing cannot hold this stop (never)."""


#: The default stop.
FADE_STOP = FadeStop()


def StepsLifted(p: WalkInPlaceParams, stop=FADE_STOP) -> int:
    """Steps the pattern lifts: N and the stop's own (``stop.ExtraSteps``)."""
    return p.num_steps + stop.ExtraSteps(p)


def _SwingBump(s: float) -> float:
    """64 s³(1 − s)³ on [0, 1]: 0 at the ends (with zero velocity and acceleration), 1 at 0.5."""
    if s <= 0.0 or s >= 1.0:
        return 0.0
    u = s * (1.0 - s)
    return 64.0 * u * u * u


def _CheckFootPoses(standing_foot_poses) -> np.ndarray:
    """Validates the (2, 7) standing sole poses [qw, qx, qy, qz, x, y, z] (l_sole, r_sole)."""
    try:
        poses = np.array(standing_foot_poses, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"standing_foot_poses = {standing_foot_poses!r}: must be a (2, 7) array "
                         "of numbers") from None
    if poses.shape != (2, 7) or not np.all(np.isfinite(poses)):
        raise ValueError(f"standing_foot_poses of shape {poses.shape}: must be a finite (2, 7) "
                         "array, rows l_sole and r_sole as [qw, qx, qy, qz, x, y, z] in Σ_B")
    norms = np.linalg.norm(poses[:, :4], axis=1)
    if np.any(np.abs(norms - 1.0) > 1e-6):
        raise ValueError(f"standing_foot_poses: quaternion norms {norms}: must be unit "
                         "quaternions [qw, qx, qy, qz]")
    return poses


def _Sample(p: WalkInPlaceParams, t: float, stop=FADE_STOP):
    """The pattern at time t (s), unchecked: (sway y, lift l, lift r, phase, step count)."""
    t_walk = p.walk_start_s()
    t_end = p.walk_end_s()
    n_steps = StepsLifted(p, stop)
    t_steps_end = t_walk + n_steps * p.step_time_s
    if t <= p.start_time_s or t >= p.total_duration_s():
        envelope = 0.0
    elif t < t_walk:
        envelope = _SmoothStep((t - p.start_time_s) / p.start_ramp_s)
    elif t <= t_end or n_steps > p.num_steps:  # a stop with steps of its own: no fade
        envelope = 1.0
    else:
        envelope = 1.0 - _SmoothStep((t - t_end) / p.stop_ramp_s)
    sign = 1.0 if p.first_swing == "right" else -1.0  # COM toward the first stance foot
    if stop.Settling(p, t):
        sway = stop.Sway(p, t)
    else:
        sway = sign * p.sway_amplitude_m * envelope * math.sin(math.pi * (t - t_walk)
                                                               / p.step_time_s)
    lift_l = lift_r = 0.0
    phase = DOUBLE_SUPPORT
    if t < t_walk:
        count = 0
    elif t >= t_steps_end:
        count = n_steps
    else:
        k = min(int(math.floor((t - t_walk) / p.step_time_s)), n_steps - 1)
        since_off = t - p.lift_off_s(k)
        count = k + 1 if t >= p.touch_down_s(k) else k
        if since_off >= 0.0 and count == k:  # single support of step k
            height = p.lift_height_m * _SwingBump(since_off / p.single_support_s())
            if p.swing_side(k) == "right":
                phase, lift_r = LEFT_SUPPORT, height
            else:
                phase, lift_l = RIGHT_SUPPORT, height
    return sway, lift_l, lift_r, phase, count


def PlannedLeftSupportWeight(p: WalkInPlaceParams, t: float, stop=FADE_STOP) -> float:
    """The planned share of the robot's weight on the left sole at time t (s), in [0, 1].

    0.5 while standing (before walking and after the stop); 1 (left stance) or 0 (right stance)
    through each single support; between, the weight moves by the quintic smoothstep: over each
    double support from one stance foot to the next, over the first half double support from 0.5
    to the first stance foot, and over the last from the last stance foot back to 0.5 (with a
    ``stop`` that lifts steps of its own, from its last touch-down in proportion to the sway it
    sets, back to 0.5 at ``total_duration_s()``). It is a
    feed-forward schedule of the pattern (not measured): the support-aware sag compensation
    (``coman_drake.extensions.sag_compensation.SagCompensator``) blends its static offsets by it.
    """
    n = StepsLifted(p, stop)
    t_walk = p.walk_start_s()
    settling = n > p.num_steps  # a stop with steps of its own
    t_stop = p.total_duration_s() if settling else p.walk_end_s()
    if n == 0 or t < t_walk or t >= t_stop:
        return 0.5

    def stance(k):  # the left sole's weight share while step k swings
        return 1.0 if p.swing_side(k) == "right" else 0.0

    k = min(int(math.floor((t - t_walk) / p.step_time_s)), n - 1)
    if t < p.lift_off_s(k):  # the double support before step k's lift-off
        if k == 0:
            start, end, t0, span = 0.5, stance(0), t_walk, 0.5 * p.double_support_s()
        else:
            start, end = stance(k - 1), stance(k)
            t0, span = p.touch_down_s(k - 1), p.double_support_s()
    elif t < p.touch_down_s(k):
        return stance(k)
    elif k == n - 1 and settling:  # after the stop's last touch-down, following its sway
        return 0.5 + (stance(k) - 0.5) * stop.Sway(p, t) / stop.Sway(p, p.touch_down_s(k))
    elif k == n - 1:  # after the last touch-down
        start, end, t0, span = stance(k), 0.5, p.touch_down_s(k), 0.5 * p.double_support_s()
    else:
        start, end, t0, span = stance(k), stance(k + 1), p.touch_down_s(k), p.double_support_s()
    return start + (end - start) * _SmoothStep((t - t0) / span)


def PlannedSwingWeights(p: WalkInPlaceParams, t: float, stop=FADE_STOP) -> tuple:
    """How far each sole's swing-levelling is switched in at time t (s): (w_l, w_r) in [0, 1].

    Read by the swing-sole levelling (``coman_drake.extensions.swing_levelling``). For the foot that swings
    in step k the weight rises from 0 at its lift-off to 1 at mid-swing (quintic smoothstep over
    the first half of single support, while the foot is still high), stays 1 until the planned
    touch-down, so the sole comes down levelled, and falls back to 0 over the double support
    that follows (smoothstep over D), as the foot takes the weight and before the other foot
    lifts. The stance foot's weight is 0: its orientation is never corrected (an ankle command
    that followed the measured torso would cancel the leg's stiffness). 0 for both while
    standing.
    """
    weights = [0.0, 0.0]
    n = StepsLifted(p, stop)
    t_walk = p.walk_start_s()
    if n == 0 or t < t_walk:
        return tuple(weights)
    k_now = min(int(math.floor((t - t_walk) / p.step_time_s)), n - 1)
    half_swing = 0.5 * p.single_support_s()
    for k in (k_now - 1, k_now):  # this step's swing and the previous step's ramp-out
        if k < 0:
            continue
        side = 0 if p.swing_side(k) == "left" else 1
        t_off, t_down = p.lift_off_s(k), p.touch_down_s(k)
        if t_off <= t < t_down:
            weights[side] = _SmoothStep((t - t_off) / half_swing)
        elif t_down <= t < t_down + p.double_support_s():
            weights[side] = 1.0 - _SmoothStep((t - t_down) / p.double_support_s())
    return tuple(weights)


def WalkInPlaceSample(params: WalkInPlaceParams, standing_foot_poses, t_s: float,
                      stop=FADE_STOP) -> dict:
    """The walking-in-place pattern at time ``t_s`` (s), without a diagram.

    Args:
        params: the pattern's parameters (validated here).
        standing_foot_poses: (2, 7) standing poses of l_sole, r_sole in Σ_B,
            [qw, qx, qy, qz, x, y, z] (as ``coman_drake.diagram.StandingFootPoses`` returns).
        t_s: time, s (any finite value; before 0 and after the stop the robot stands).
        stop: how the pattern stops (default :class:`FadeStop`).

    Returns:
        A dict with the block's output values: ``com_offset`` (3, m, Σ_B: [0, sway, 0]),
        ``foot_pose_l`` and ``foot_pose_r`` (7: the standing pose with z raised during that
        foot's swing), ``support_phase`` (float: DOUBLE_SUPPORT, LEFT_SUPPORT or RIGHT_SUPPORT),
        ``step_count`` (int: steps whose touch-down has passed), ``support_weight_l``
        (float: :func:`PlannedLeftSupportWeight`) and ``swing_weights`` (2:
        :func:`PlannedSwingWeights`).
    """
    params.validate()
    stop.Check(params, "WalkInPlaceParams")
    return _SampleDict(params, _CheckFootPoses(standing_foot_poses), t_s, stop)


def _SampleDict(p: WalkInPlaceParams, feet: np.ndarray, t_s, stop) -> dict:
    """:func:`WalkInPlaceSample` for checked parameters and foot poses."""
    t = CheckNumber("", "t_s", t_s, unit="s")
    sway, lift_l, lift_r, phase, count = _Sample(p, t, stop)
    foot_l, foot_r = feet[0].copy(), feet[1].copy()
    foot_l[6] += lift_l
    foot_r[6] += lift_r
    return {"com_offset": np.array([0.0, sway, 0.0]), "foot_pose_l": foot_l,
            "foot_pose_r": foot_r, "support_phase": phase, "step_count": count,
            "support_weight_l": PlannedLeftSupportWeight(p, t, stop),
            "swing_weights": np.array(PlannedSwingWeights(p, t, stop))}


def WalkInPlaceTrajectory(params: WalkInPlaceParams, standing_foot_poses, times_s,
                          stop=FADE_STOP) -> dict:
    """:func:`WalkInPlaceSample` at every time of ``times_s`` (s), stacked for plotting.

    Returns:
        A dict with ``t_s`` (n,), ``com_offset`` (n, 3), ``foot_pose_l`` and ``foot_pose_r``
        (n, 7), ``support_phase``, ``step_count`` and ``support_weight_l`` (n,) arrays, and
        ``swing_weights`` (n, 2).
    """
    params.validate()
    stop.Check(params, "WalkInPlaceParams")
    feet = _CheckFootPoses(standing_foot_poses)
    samples = [_SampleDict(params, feet, t, stop) for t in np.ravel(times_s)]
    keys = ("com_offset", "foot_pose_l", "foot_pose_r", "support_phase", "step_count",
            "support_weight_l", "swing_weights")
    result = {key: np.array([s[key] for s in samples]) for key in keys}
    result["t_s"] = np.array(np.ravel(times_s), dtype=float)
    return result


#: The tick vector: the next tick index n + 1 (the new state), then the outputs.
_TICK = Layout(("next_tick", 1), ("com_offset", 3), ("foot_pose_l", 7), ("foot_pose_r", 7),
               ("support_phase", 1), ("step_count", 1), ("equilibrium_offset", 2),
               ("support_weight_l", 1), ("swing_weights", 2))


@TemplateSystem.define("WalkInPlacePattern_", T_list=[float, AutoDiffXd])
def WalkInPlacePattern_(T):
    """The walking-in-place pattern, templated on the scalar type T (float, AutoDiffXd)."""

    class Impl(BlockAccessors, LeafSystem_[T]):
        """COM and feet references for walking in place (Section 3.5, Fig. 16).

        A source: no input ports. Its clock is its own tick counter n (the discrete state), so
        the block is a difference equation like the other blocks (DESIGN.md §3): the outputs of
        tick n are :func:`WalkInPlaceSample` at t = n·``period_s`` — the context time itself is
        never read, so a simulation starting at t = 0 sees the pattern at the simulator's time.

        Output ports (values of the current tick):
            com_offset (3): COM displacement from the standing COM in Σ_B, m: [0, sway, 0], to be
                added to the admittance controller's ``com_position``.
            foot_pose_l (7): l_sole pose in Σ_B, [qw, qx, qy, qz, x, y, z] (m): the standing pose
                with z raised while the left foot swings; orientation and x, y unchanged.
            foot_pose_r (7): the same for r_sole.
            support_phase (1): the planned support: 0 = DOUBLE_SUPPORT, 1 = LEFT_SUPPORT (right
                foot swinging), 2 = RIGHT_SUPPORT (left foot swinging).
            step_count (1): steps completed (touch-down passed) so far, 0 … num_steps (and the
                steps of the ``stop``, if it lifts any).
            equilibrium_offset (2): the pendulum angles [about x, about y] (rad) that place the
                COM of a pendulum of length ``pendulum_length_m`` at ``com_offset`` (eq. 25
                inverted: tan θx = −y/z, tan θy = x/z, z = sqrt(l² − x² − y²)). The diagram
                adds it to the admittance controller's equilibrium q0, so the controller's
                spring–damper (eq. 5) acts about the pattern's COM and its COM output is the
                pattern's trajectory with the admittance offset superimposed (§3.5).
            support_weight_l (1): the planned share of the weight on the left sole, [0, 1]
                (:func:`PlannedLeftSupportWeight`).
            swing_weights (2): [w_l, w_r], how far each sole's swing-levelling is switched in,
                [0, 1] (:func:`PlannedSwingWeights`; read by the swing-sole levelling, an
                extension).

        Discrete state (one group of 1, updated every ``period_s``): n, the number of ticks
        already taken (initially 0); each update stores n + 1. The outputs do not depend on
        the state's derivatives (they are constants under AutoDiffXd), so a linearisation
        sees the counter as one decoupled eigenvalue 1.

        Args:
            params: WalkInPlaceParams (validated again here).
            period_s: the control period, s (the one periodic discrete update, offset 0).
            standing_foot_poses: (2, 7) standing poses of l_sole, r_sole in Σ_B (as
                ``coman_drake.diagram.StandingFootPoses`` returns).
            pendulum_length_m: l of the admittance controller's pendulum, m (> the sway).
            stop: how the pattern stops (default :class:`FadeStop`; the stopping step of
                ``coman_drake.extensions`` is another).
        """

        def _construct(self, params: WalkInPlaceParams, period_s: float, standing_foot_poses,
                       pendulum_length_m: float = 0.35, stop=None, converter=None):
            LeafSystem_[T].__init__(self, converter)
            if not isinstance(params, WalkInPlaceParams):
                raise ValueError(f"WalkInPlacePattern: params = {params!r}: must be a "
                                 "WalkInPlaceParams")
            self._params = dataclasses.replace(params)  # a validated private copy
            self._params.validate()
            self._stop = FADE_STOP if stop is None else stop
            self._stop.Check(self._params, "WalkInPlaceParams")
            self._period_s = CheckPeriod(period_s)
            self._feet = _CheckFootPoses(standing_foot_poses)
            self._length_m = CheckNumber("WalkInPlacePattern", "pendulum_length_m",
                                         pendulum_length_m, 2.0 * self._params.sway_amplitude_m,
                                         lo_open=True, unit="m")
            single_support_s = self._params.single_support_s()
            if single_support_s < MIN_SINGLE_SUPPORT_TICKS * self._period_s:
                raise ValueError(
                    f"WalkInPlaceParams: single support (1 − double_support_fraction)·step_time_s"
                    f" = {single_support_s:g} s: must last at least {MIN_SINGLE_SUPPORT_TICKS} "
                    f"control periods ({MIN_SINGLE_SUPPORT_TICKS * self._period_s:g} s)")
            self._state_index = self.DeclareDiscreteState(1)
            self._tick = DeclareTickCache(self, "tick", _TICK.size, self._CalcTick, T)
            for name in _TICK.names()[1:]:
                DeclareTickOutput(self, name, self._tick, *_TICK.Slice(name))
            DeclareTickUpdate(self, self._period_s, self._tick, self._state_index,
                              *_TICK.Slice("next_tick"))

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other._params, other._period_s, other._feet,
                            other._length_m, other._stop, converter=converter)

        def state_names(self) -> tuple:
            """Names of the discrete state entries: the next tick's index n + 1."""
            return ("next_tick",)

        def standing_foot_poses(self) -> np.ndarray:
            """A copy of the (2, 7) standing sole poses in Σ_B."""
            return self._feet.copy()

        def total_duration_s(self) -> float:
            """Time at which the pattern has stopped and the robot stands still again, s."""
            return self._params.total_duration_s()

        def Sample(self, t_s: float) -> dict:
            """:func:`WalkInPlaceSample` with this block's parameters at ``t_s`` (s)."""
            return WalkInPlaceSample(self._params, self._feet, t_s, self._stop)

        def _CalcTick(self, context):
            n = ReadState(context, self._state_index)[0]
            n_value = n if T is float else n.value()
            if not math.isfinite(n_value):
                n_value = 0.0  # a corrupted counter: stand (outputs stay finite, DESIGN.md §7)
            t = round(n_value) * self._period_s
            sway, lift_l, lift_r, phase, count = _Sample(self._params, t, self._stop)
            foot_l, foot_r = self._feet[0].tolist(), self._feet[1].tolist()
            foot_l[6] += lift_l
            foot_r[6] += lift_r
            z = math.sqrt(self._length_m ** 2 - sway ** 2)
            angles = [math.atan2(-sway, z), 0.0]  # eq. 25 inverted, with x = 0
            values = _TICK.Pack(
                next_tick=0.0, com_offset=[0.0, sway, 0.0], foot_pose_l=foot_l,
                foot_pose_r=foot_r, support_phase=phase, step_count=float(count),
                equilibrium_offset=angles,
                support_weight_l=PlannedLeftSupportWeight(self._params, t, self._stop),
                swing_weights=list(PlannedSwingWeights(self._params, t, self._stop)))
            if T is float:
                return np.array([n + 1.0] + values[1:])
            return np.array([n + 1.0] + [T(v) for v in values[1:]], dtype=object)

    return Impl


WalkInPlacePattern = WalkInPlacePattern_[None]

__all__ = ["DOUBLE_SUPPORT", "LEFT_SUPPORT",
           "LinearPendulumZmpAmplitude", "MIN_SINGLE_SUPPORT_TICKS", "PlannedLeftSupportWeight",
           "PlannedSwingWeights", "RIGHT_SUPPORT", "SWING_SIDES", "FADE_STOP", "FadeStop",
           "StepsLifted",
           "WalkInPlacePattern", "WalkInPlacePattern_", "WalkInPlaceParams", "WalkInPlaceSample",
           "WalkInPlaceTrajectory"]
