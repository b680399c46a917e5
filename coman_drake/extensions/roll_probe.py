"""The double-support roll probe and the edge pitch: a held foot's α_t refreshed from what still
lies in the plate (ours).

What it changes. Eq. 17 holds a foot's α_t while its COP is outside the X∩Y band of eq. 18 —
right for a foot rotating about its edge for a moment on still ground. On a plate that keeps
turning, both soles sit on a lateral edge in double support, no foot passes eq. 18, and α̂ about
x stops while the plate rolls on. With both feet loaded, both COPs are contact points and so lie
in the plate, even on a sole's edge. With the plate normal n ∝ [tan α_y, −tan α_x, 1] (eq. 16
inverted) and Δ = c_l − c_r the left COP less the right one in the yaw-free IMU frame (IMU, joint
kinematics and the F/T COPs: the paper's own sensors), n·Δ = 0 gives

    α_x = atan2(Δ_z + tan(α̂_y)·Δ_x, Δ_y),                                            (P1)

α̂_y the held estimate (:func:`LineRoll`). While both feet are loaded (F) and eq. 17 holds a foot
(the contact logic on), that foot's α_t about x takes P1, and eq. 19's α̂ about x is the mean of
both feet's. P1 is used only where the COPs lie at least ``MIN_COP_SPACING_M`` apart across the
feet and their line runs at most ``MAX_SLANT`` along x.

The edge pitch (``edge_pitch``): where the probe acts, a held foot whose COP lies within the X
band also refreshes its α_t about y from its own α_f: its COP is off the Y band, so the sole
rests on a lateral edge, a line along the sole's x that lies in the plate, and the sole's pitch
is the plate's.

Why. On a rolling plate both soles sat on a lateral edge in ~40 % of their loaded samples of the
walking runs, and eq. 18 as written froze the roll estimate (docs: extensions/roll-probe and
extensions/edge-pitch).

Where it acts: inside the terrain estimator, as its ``held_foot_probe`` strategy; it adds the
input ports ``sole_position_l``/``_r`` (each sole frame's origin in the waist frame, m).
"""


from coman_drake.extensions.base import Extension
from coman_drake.stabilizer.terrain_estimator import Finite, UnitQuaternion

#: m: the two COPs must lie at least this far apart across the feet (half a sole's width,
#: coman_facts.md §1) for the double-support roll probe; nearer, a 1 mm height error is > 1.1°.
MIN_COP_SPACING_M = 0.05
#: The probe's largest |Δ_x|/Δ_y: the held α̂_y enters its roll as Δ_x·(tan α_y − tan α̂_y)/Δ_y,
#: so an error of 5° in the held pitch (the size seen on the training sinusoids) costs at most
#: 1° of roll; a heel-to-toe COP line (|Δ_x|/Δ_y ~1.3 at a landing) would cost ~5°.
MAX_SLANT = 0.2


def CopInWaist(q, p, cop, ops):
    """The COP ``[x, y]`` of one sole frame (quaternion ``q`` ``[w, x, y, z]`` and origin ``p``
    in the waist frame) as a point of the waist frame, m; None when ``q`` is unusable.
    """
    unit = UnitQuaternion(q, ops)
    if unit is None:
        return None
    w, x, y, z = unit
    # p + R·[c_x, c_y, 0], with R's first two columns from the unit quaternion.
    col0 = (1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y + w * z), 2.0 * (x * z - w * y))
    col1 = (2.0 * (x * y - w * z), 1.0 - 2.0 * (x * x + z * z), 2.0 * (y * z + w * x))
    return [p[i] + cop[0] * col0[i] + cop[1] * col1[i] for i in range(3)]


def LineRoll(cos_roll, sin_roll, cos_pitch, sin_pitch, cop_l_waist, cop_r_waist, alpha_hat_y,
             ops):
    """α_x (rad) of the plane through both COPs at the pitch ``alpha_hat_y`` (eq. P1), or None
    when the COPs are too close across the feet or their line runs too far along x.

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
    if not (value_of(d_y) >= MIN_COP_SPACING_M and abs(value_of(d_x)) <= MAX_SLANT
            * value_of(d_y)):
        return None
    # n·Δ = 0, n ∝ [tan α_y, −tan α_x, 1] (eq. 16 inverted): tan α_x = (Δ_z + tan α_y·Δ_x)/Δ_y
    return atan2(d_z * cos(alpha_hat_y) + sin(alpha_hat_y) * d_x, d_y * cos(alpha_hat_y))


class DoubleSupportRollProbe:
    """The ``held_foot_probe`` strategy of the terrain estimator: eq. P1 for a held foot's roll
    in double support, and with ``edge_pitch`` its own α_f for its pitch on a lateral edge.

    Args:
        edge_pitch: also refresh the pitch of a held foot whose COP is within the X band.
    """

    INPUTS = (("sole_position_l", 3), ("sole_position_r", 3))

    def __init__(self, edge_pitch: bool = False):
        self.edge_pitch = bool(edge_pitch)

    def Refresh(self, tick, read) -> bool:
        """Replaces the held feet's α_t in ``tick`` where P1 applies; returns whether it did.

        Args:
            tick: the estimator's :class:`~coman_drake.stabilizer.terrain_estimator.TerrainTick`.
            read: ``read(port name)`` → the value of one of ``INPUTS`` this tick (a list).
        """
        probes = tick.probes
        if not (tick.use_contact_logic and tick.loaded[0] and tick.loaded[1]
                and not (probes[0] and probes[1])):
            return False
        roll = self._LineRollOf(tick, read)
        if roll is None:
            return False
        for k in (0, 1):
            if not probes[k]:  # a held foot: its roll from the COP line
                tick.alpha_t[k] = [roll, self._HeldPitch(tick, k)]
        return True

    def AfterSupportPhase(self, tick, alpha_hat):
        """Eq. 19's α̂ about x where P1 refreshed the feet: the mean of both feet's α_t."""
        alpha_t_l, alpha_t_r = tick.alpha_t
        return [0.5 * (alpha_t_l[0] + alpha_t_r[0]), alpha_hat[1]]

    def _HeldPitch(self, tick, k):
        """A held foot's α_t about y: held (eq. 17), or with ``edge_pitch`` its own α_f about y
        where its COP lies within the X band (the sole on a lateral edge).
        """
        alpha_f = tick.alpha_f[k]
        x_lo, x_hi = tick.cop_x_range_m
        if self.edge_pitch and alpha_f is not None and \
                x_lo <= tick.ops[4](tick.cop[k][0]) <= x_hi:
            return alpha_f[1]
        return tick.alpha_t[k][1]

    def _LineRollOf(self, tick, read):
        """Eq. P1 from this tick's inputs, rad, or None when a measurement it needs is not
        finite or the COPs' line is ill-conditioned.
        """
        ops = tick.ops
        q_l, q_r = tick.foot_orientation
        p_l, p_r = read("sole_position_l"), read("sole_position_r")
        if tick.imu is None or not Finite(q_l + q_r + p_l + p_r, ops[4]):
            return None
        c_l = CopInWaist(q_l, p_l, tick.cop[0], ops)
        c_r = CopInWaist(q_r, p_r, tick.cop[1], ops)
        if c_l is None or c_r is None:
            return None
        return LineRoll(*tick.imu, c_l, c_r, tick.alpha_hat_prev[1], ops)


class RollProbeExtension(Extension):
    """The double-support roll probe as an extension: the estimator's ``held_foot_probe``
    (with the edge pitch when that extension is on too).
    """

    NAME = "roll_probe"

    def TerrainStrategies(self, loop) -> dict:
        """The held-foot probe of eq. P1."""
        return {"held_foot_probe": DoubleSupportRollProbe(edge_pitch="edge_pitch" in loop.active)}


class EdgePitchExtension(Extension):
    """The edge pitch as an extension: switches on the roll probe's refresh of a held foot's
    pitch on a lateral edge (it acts only through the roll probe, which it needs).
    """

    NAME = "edge_pitch"
    REQUIRES = ("roll_probe",)


__all__ = ["CopInWaist", "DoubleSupportRollProbe", "EdgePitchExtension", "LineRoll", "MAX_SLANT",
           "MIN_COP_SPACING_M", "RollProbeExtension"]
