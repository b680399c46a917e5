"""COM-based inverse kinematics of the COMAN lower body (Fig. 7 block, the paper's ref. [8]).

Given the COM position, the waist (torso) orientation and both sole poses, all in Σ_B, the block
returns the 12 leg-joint references. It owns a robot-only plant whose world frame *is* Σ_B, sets the
waist orientation directly to the commanded one, and solves the remaining square problem

    unknowns  x = [p_BWaist_B (3, m), q_legs (12, rad, actuator order)]          (15)
    tasks     e = [p_BCom_B error (3, m),
                   l_sole rotation error (3, rad), l_sole position error (3, m),
                   r_sole rotation error (3, rad), r_sole position error (3, m)]     (15)

by warm-started damped Newton (Levenberg–Marquardt) steps on Drake's own Jacobians
(``CalcJacobianCenterOfMassTranslationalVelocity``, ``CalcJacobianSpatialVelocity``).
``InverseKinematics`` with a solver is ~5 ms per call (DRAKE_NOTES.md), too slow for a 1 ms tick.
"""

from __future__ import annotations

import dataclasses
import math
import numbers

import numpy as np
import pydrake.math as pydrake_math
from pydrake.autodiffutils import AutoDiffXd, InitializeAutoDiff
from pydrake.math import RigidTransform
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import JacobianWrtVariable
from pydrake.systems.framework import LeafSystem_
from pydrake.systems.scalar_conversion import TemplateSystem

from coman_drake._systems import (
    CheckPeriod,
    DeclareTickCache,
    DeclareTickOutput,
    DeclareTickUpdate,
    ReadInput,
    ReadState,
)
from coman_drake.model import (
    LEG_JOINT_NAMES,
    NUM_LEG_JOINTS,
    LegJoints,
    MakeComanPlant,
    SetStandingState,
    StandingJointPositions,
)

#: ``ik_status`` values.
IK_STATUS_CONVERGED = 0
IK_STATUS_NOT_CONVERGED = 1
IK_STATUS_UNREACHABLE = 2

_NUM_UNKNOWNS = 3 + NUM_LEG_JOINTS  # waist position + leg joints
_NUM_TASKS = 15  # COM (3) + two sole poses (6 + 6)
# Tick vector layout: [new warm start (15) | ik_residual (1) | ik_status (1)]; the joint
# reference is the leg part of the new warm start.
_TICK_SIZE = _NUM_UNKNOWNS + 2
_RESIDUAL = _NUM_UNKNOWNS
_STATUS = _NUM_UNKNOWNS + 1
_AT_LIMIT_RAD = 1e-12  # a joint this close to a bound counts as "at the limit"
_MIN_QUATERNION_NORM = 1e-6


@dataclasses.dataclass
class ComInverseKinematicsParams:
    """Parameters of :class:`ComInverseKinematics` (units in each field's description).

    Attributes:
        max_newton_steps: most Newton steps per tick (count, 1..100).
        min_newton_steps: Newton steps taken every tick even when the warm start already meets the
            tolerance (count, 0..max_newton_steps). With 1 (the default) the update is a smooth
            function of inputs and state, so its linearisation (AutoDiff or finite differences of
            any size) is the solution's sensitivity; 0 skips the Jacobian when the target is still.
        tolerance_m: converged when the COM error and both sole position errors are at most this
            long, m.
        tolerance_rad: ... and both sole orientation errors at most this angle, rad.
        damping: Levenberg–Marquardt λ added to the diagonal of JᵀJ (J mixes m/m, m/rad, rad/m,
            rad/rad; λ in those squared units). Small: it only regularises singular poses.
        joint_limit_margin_rad: leg joints are kept this far inside the plant's position limits,
            rad (0..0.1).
        max_joint_step_rad: largest change of any leg joint in one Newton step, rad; a longer step
            is scaled down as a whole (keeps unreachable targets from throwing the solution around).
        max_waist_step_m: largest waist translation in one Newton step, m (scaled the same way).
    """

    max_newton_steps: int = 3
    min_newton_steps: int = 1
    tolerance_m: float = 1e-6
    tolerance_rad: float = 1e-5
    damping: float = 1e-6
    joint_limit_margin_rad: float = 0.0
    max_joint_step_rad: float = 0.3
    max_waist_step_m: float = 0.05

    def __post_init__(self):
        self.max_newton_steps = _CheckInt("max_newton_steps", self.max_newton_steps, 1, 100)
        self.min_newton_steps = _CheckInt("min_newton_steps", self.min_newton_steps, 0,
                                          self.max_newton_steps)
        self.tolerance_m = _CheckFloat("tolerance_m", self.tolerance_m, 0.0, 1e-2, "m")
        self.tolerance_rad = _CheckFloat("tolerance_rad", self.tolerance_rad, 0.0, 1e-1, "rad")
        self.damping = _CheckFloat("damping", self.damping, 0.0, 1.0, "")
        self.joint_limit_margin_rad = _CheckFloat(
            "joint_limit_margin_rad", self.joint_limit_margin_rad, 0.0, 0.1, "rad",
            include_low=True)
        self.max_joint_step_rad = _CheckFloat("max_joint_step_rad", self.max_joint_step_rad,
                                              0.0, np.pi, "rad")
        self.max_waist_step_m = _CheckFloat("max_waist_step_m", self.max_waist_step_m,
                                            0.0, 1.0, "m")


def _CheckInt(name, value, low, high):
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise ValueError(f"ComInverseKinematicsParams.{name} = {value!r}: must be an integer "
                         f"in [{low}, {high}]")
    if not low <= value <= high:
        raise ValueError(f"ComInverseKinematicsParams.{name} = {value}: accepted range "
                         f"[{low}, {high}]")
    return int(value)


def _CheckFloat(name, value, low, high, unit, include_low=False):
    interval = f"{'[' if include_low else '('}{low:g}, {high:g}] {unit}".rstrip()
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"ComInverseKinematicsParams.{name} = {value!r}: must be a number in "
                         f"{interval}") from None
    ok = np.isfinite(number) and (low <= number if include_low else low < number) and \
        number <= high
    if not ok:
        raise ValueError(f"ComInverseKinematicsParams.{name} = {value!r}: accepted range "
                         f"{interval}")
    return number


def _QuaternionToRotation(q):
    """3×3 rotation matrix (numpy) of a unit quaternion [w, x, y, z] (float or AutoDiffXd)."""
    w, x, y, z = q
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


def _RotationLog(R, sqrt, atan2, value):
    """Rotation vector ω (|ω| = angle ≤ π) with R = exp([ω]×), smooth through the identity.

    Scalar-generic: ``sqrt``/``atan2`` are ``math``'s for floats and ``pydrake.math``'s for
    AutoDiffXd; ``value`` maps a scalar to its float value and is used for branch decisions only
    (the AutoDiffXd derivative is that of the branch taken). Returns a tuple of 3 scalars.
    """
    (r00, r01, r02), (r10, r11, r12), (r20, r21, r22) = R.tolist()
    wx, wy, wz = 0.5 * (r21 - r12), 0.5 * (r02 - r20), 0.5 * (r10 - r01)  # sinθ·axis
    c = 0.5 * (r00 + r11 + r22 - 1.0)  # cosθ
    s2 = wx * wx + wy * wy + wz * wz
    if value(s2) > 1e-14:
        s = sqrt(s2)
        f = atan2(s, c) / s
    elif value(c) > 0.0:
        f = 1.0 + s2 / 6.0  # θ/sinθ = 1 + θ²/6 + O(θ⁴)
    else:  # θ ≈ π: the axis from the symmetric part, (R + I)/2 = a·aᵀ (values only)
        B = np.array([[value(r) for r in row] for row in R.tolist()])
        B = 0.25 * (B + B.T) + 0.5 * np.eye(3)
        i = int(np.argmax(np.diag(B)))
        axis = B[:, i] / np.sqrt(max(B[i, i], 1e-300))
        if value(wx) * axis[0] + value(wy) * axis[1] + value(wz) * axis[2] < 0.0:
            axis = -axis
        return (np.pi * axis[0] + 0.0 * wx, np.pi * axis[1] + 0.0 * wy,
                np.pi * axis[2] + 0.0 * wz)
    return (f * wx, f * wy, f * wz)


def _AutoDiffValue(x):
    return x.value()


def _FloatValue(x):
    return x


def _SplitAutoDiff(a):
    """(values, gradients) of an AutoDiffXd array; gradients have shape a.shape + (k,)."""
    flat = np.asarray(a).reshape(-1)
    values = np.array([v.value() for v in flat])
    derivatives = [v.derivatives() for v in flat]
    k = max((d.size for d in derivatives), default=0)
    grad = np.zeros((flat.size, k))
    for i, d in enumerate(derivatives):
        if d.size:
            grad[i, :d.size] = d
    return values.reshape(np.shape(a)), grad.reshape(np.shape(a) + (k,))


def _CheckPlant(plant):
    if plant is None:
        return MakeComanPlant()
    if not isinstance(plant, MultibodyPlant):
        raise ValueError(f"ComInverseKinematics: plant must be a float MultibodyPlant (the "
                         f"robot-only plant of MakeComanPlant()), got {type(plant).__name__}")
    if not plant.is_finalized():
        raise ValueError("ComInverseKinematics: the plant must be finalised")
    for name in ("l_sole", "r_sole"):
        if not plant.HasFrameNamed(name):
            raise ValueError(f"ComInverseKinematics: the plant has no frame {name!r}")
    for name in LEG_JOINT_NAMES:
        if not plant.HasJointNamed(name):
            raise ValueError(f"ComInverseKinematics: the plant has no joint {name!r}")
    if not plant.HasBodyNamed("waist"):
        raise ValueError("ComInverseKinematics: the plant has no body 'waist'")
    waist = plant.GetBodyByName("waist")
    if not (waist.is_floating_base_body() and waist.has_quaternion_dofs()):
        raise ValueError("ComInverseKinematics: 'waist' must be a quaternion floating base")
    if plant.num_positions() != 7 + NUM_LEG_JOINTS or \
            plant.num_velocities() != 6 + NUM_LEG_JOINTS:
        raise ValueError(f"ComInverseKinematics: expected the robot-only plant (19 positions, 18 "
                         f"velocities), got {plant.num_positions()} and {plant.num_velocities()}")
    return plant


@TemplateSystem.define("ComInverseKinematics_", T_list=[float, AutoDiffXd])
def ComInverseKinematics_(T):
    """Scalar-type template of :class:`ComInverseKinematics` (float and AutoDiffXd)."""

    class Impl(LeafSystem_[T]):
        """COM-based inverse kinematics: COM, torso and sole targets in Σ_B → 12 joint references.

        Every tick starts from the stored solution (the warm start), takes damped Newton steps
        toward this tick's targets, clamps the joints to their limits, outputs the joints and
        stores the new solution (DESIGN.md §3 tick-cache pattern: outputs carry this tick's
        value, no delay).

        Method: the robot-only plant's world frame is Σ_B. The waist orientation is set to
        ``torso_orientation`` (normalised) exactly. The 15 unknowns [p_BWaist_B, q_legs] are
        solved against the 15 task errors [COM; l_sole (rotation, position); r_sole (rotation,
        position)] with steps Δx = (JᵀJ + λI)⁻¹ Jᵀ e, where J holds the columns of Drake's
        kV-Jacobians for the waist translation (velocities 3..5 of the floating base — its
        velocities are [ω_WB, v_WB] and its positions [quaternion, p_WB], so these columns are
        ∂/∂p_BWaist_B) and the 12 leg joints. Orientation errors are log(R_target·R_currentᵀ)
        expressed in Σ_B. The step is scaled so that no joint moves more than
        ``max_joint_step_rad`` and the waist no more than ``max_waist_step_m``; a joint at a
        limit whose step points outward is frozen (its column removed) and the step recomputed;
        joints are then clamped to the limits (± ``joint_limit_margin_rad``). Steps stop when
        the tolerances are met (after at least ``min_newton_steps``) or after
        ``max_newton_steps``.

        Input ports:
            com_position (3): desired COM p_BCom_B, m.
            torso_orientation (4): desired waist orientation in Σ_B, quaternion [w, x, y, z]
                (need not be normalised).
            foot_pose_l (7): desired l_sole pose X_BLsole, [qw, qx, qy, qz, x, y, z] (m).
            foot_pose_r (7): desired r_sole pose X_BRsole, same layout.

        Output ports:
            joint_position_reference (12): leg-joint angles, rad, the plant's actuator order
                (``LEG_JOINT_NAMES``), always finite and within the joint limits.
            ik_residual (1): Euclidean norm of the 15-vector task error after this tick's
                steps, mixing m (COM and sole positions) and rad (sole orientations) with
                1 rad counted as 1 m; +inf when the inputs are invalid.
            ik_status (1): 0 = converged (every position error ≤ ``tolerance_m``, every
                orientation error ≤ ``tolerance_rad``); 1 = not converged within this tick's
                steps; 2 = unreachable: not converged with a joint clamped at a limit, or
                invalid inputs (non-finite, or a zero quaternion) — then the previous solution
                is held.

        State:
            One periodic discrete group (15): the warm start [p_BWaist_B (3, m), q_legs (12,
            rad)]. Default: the named standing pose (``StandingJointPositions``) with the soles
            flat at their default poses (y = ±0.0726 m, z = 0 in Σ_B), as ``SetStandingState``
            with X_WB = identity places it. ``SetWarmStart`` sets it in a context.

        Parameters:
            plant: the float robot-only plant (``MakeComanPlant()``; None builds one). The block
                keeps it and, for T = AutoDiffXd, its ``ToAutoDiffXd()`` conversion.
            period_s: control period, s (default 1 ms).
            params: :class:`ComInverseKinematicsParams`.

        Scalar types: float and AutoDiffXd. The AutoDiffXd version takes the same steps on the
        converted plant (same values) and differentiates them exactly: the linear solve is
        differentiated as d(Δx) = A⁻¹(d(Jᵀe) − dA·Δx); branch decisions (tolerance, step scaling,
        freezing, clamping) use the values. At a converged point with ``min_newton_steps`` ≥ 1
        this is the implicit-function-theorem sensitivity −J⁻¹ ∂e/∂u. ``ik_residual`` and
        ``ik_status`` carry no derivatives.

        Note: the block holds one plant context per system (not per Context) for speed. Each
        calculation sets all plant positions first, so results never depend on history, but two
        threads must not evaluate the same system at once.
        """

        def _construct(self, plant=None, period_s=0.001, params=None, converter=None):
            LeafSystem_[T].__init__(self, converter)
            plant = _CheckPlant(plant)
            if params is None:
                params = ComInverseKinematicsParams()
            if not isinstance(params, ComInverseKinematicsParams):
                raise ValueError(f"ComInverseKinematics: params must be ComInverseKinematicsParams"
                                 f", got {type(params).__name__}")
            self._plant = plant
            self._period_s = CheckPeriod(period_s)
            self._params = dataclasses.replace(params)
            self._is_autodiff = T is AutoDiffXd
            self._value = _AutoDiffValue if self._is_autodiff else _FloatValue
            self._sqrt = pydrake_math.sqrt if self._is_autodiff else math.sqrt
            self._atan2 = pydrake_math.atan2 if self._is_autodiff else math.atan2
            self._dtype = object if self._is_autodiff else float
            self._plant_T = plant.ToAutoDiffXd() if self._is_autodiff else plant
            self._context_T = self._plant_T.CreateDefaultContext()
            self._world_T = self._plant_T.world_frame()
            self._sole_l_T = self._plant_T.GetFrameByName("l_sole")
            self._sole_r_T = self._plant_T.GetFrameByName("r_sole")
            zero = AutoDiffXd(0.0) if self._is_autodiff else 0.0
            self._p_zero = np.array([zero, zero, zero], dtype=object if self._is_autodiff
                                    else float)

            # Index maps (positions [quaternion, p_WB, legs]; velocities [ω, v, legs]).
            waist = plant.GetBodyByName("waist")
            q0, v0 = waist.floating_positions_start(), waist.floating_velocities_start_in_v()
            joints = LegJoints(plant)
            self._q_quaternion = np.arange(q0, q0 + 4)
            self._q_waist = np.arange(q0 + 4, q0 + 7)
            self._q_legs = np.array([j.position_start() for j in joints])
            v_columns = np.concatenate([np.arange(v0 + 3, v0 + 6),
                                        [j.velocity_start() for j in joints]]).astype(int)
            contiguous = np.array_equal(v_columns, np.arange(v_columns[0], v_columns[-1] + 1))
            self._v_columns = slice(v_columns[0], v_columns[-1] + 1) if contiguous else v_columns
            self._q_x = np.concatenate([self._q_waist, self._q_legs])
            self._q_template = np.zeros(plant.num_positions(), dtype=self._dtype)

            margin = self._params.joint_limit_margin_rad
            lower = plant.GetPositionLowerLimits()[self._q_legs] + margin
            upper = plant.GetPositionUpperLimits()[self._q_legs] - margin
            if np.any(lower >= upper):
                name = LEG_JOINT_NAMES[int(np.argmax(lower >= upper))]
                raise ValueError(f"ComInverseKinematicsParams.joint_limit_margin_rad = {margin}: "
                                 f"leaves no range for joint {name}")
            self._lower, self._upper = lower, upper
            self._lower_at, self._upper_at = lower + _AT_LIMIT_RAD, upper - _AT_LIMIT_RAD
            self._damping_eye = self._params.damping * np.eye(_NUM_UNKNOWNS)
            self._tolerance2 = np.array([self._params.tolerance_m, self._params.tolerance_rad,
                                         self._params.tolerance_m, self._params.tolerance_rad,
                                         self._params.tolerance_m]) ** 2
            self._kV = JacobianWrtVariable.kV

            self._default_warm_start = self._StandingWarmStart(StandingJointPositions(plant))
            self._state_index = self.DeclareDiscreteState(self._default_warm_start.copy())

            self._com_position = self.DeclareVectorInputPort("com_position", 3)
            self._torso_orientation = self.DeclareVectorInputPort("torso_orientation", 4)
            self._foot_pose_l = self.DeclareVectorInputPort("foot_pose_l", 7)
            self._foot_pose_r = self.DeclareVectorInputPort("foot_pose_r", 7)
            self._inputs = (self._com_position, self._torso_orientation, self._foot_pose_l,
                            self._foot_pose_r)

            self._tick = DeclareTickCache(self, "ik_tick", _TICK_SIZE, self._CalcTick, T)
            DeclareTickOutput(self, "joint_position_reference", self._tick, 3, NUM_LEG_JOINTS)
            DeclareTickOutput(self, "ik_residual", self._tick, _RESIDUAL, 1)
            DeclareTickOutput(self, "ik_status", self._tick, _STATUS, 1)
            DeclareTickUpdate(self, self._period_s, self._tick, self._state_index, 0,
                              _NUM_UNKNOWNS)

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other._plant, other._period_s, other._params,
                            converter=converter)

        # ---- public helpers -------------------------------------------------------------------
        def params(self) -> ComInverseKinematicsParams:
            """A copy of the parameters."""
            return dataclasses.replace(self._params)

        def plant(self) -> MultibodyPlant:
            """The float robot-only plant the block solves on (its world frame is Σ_B)."""
            return self._plant

        def period_s(self) -> float:
            """The control period, s."""
            return self._period_s

        def DefaultWarmStart(self) -> np.ndarray:
            """The default state: [p_BWaist_B (3, m), q_legs (12, rad)] of the standing pose."""
            return self._default_warm_start.copy()

        def SetWarmStart(self, context, leg_positions_rad, waist_position_B_m=None):
            """Sets the stored solution in ``context``.

            Args:
                context: this system's context.
                leg_positions_rad: 12 leg angles, rad, actuator order.
                waist_position_B_m: p_BWaist_B, m; None places the waist (oriented like Σ_B) so
                    that the soles' midpoint is at the Σ_B origin (``SetStandingState``).
            """
            q_legs = np.asarray(leg_positions_rad, dtype=float).reshape(-1)
            if q_legs.shape != (NUM_LEG_JOINTS,) or not np.all(np.isfinite(q_legs)):
                raise ValueError(f"leg_positions_rad: expected 12 finite angles, got {q_legs}")
            if waist_position_B_m is None:
                x = self._StandingWarmStart(q_legs)
            else:
                p = np.asarray(waist_position_B_m, dtype=float).reshape(-1)
                if p.shape != (3,) or not np.all(np.isfinite(p)):
                    raise ValueError(f"waist_position_B_m: expected 3 finite numbers, got {p}")
                x = np.concatenate([p, q_legs])
            context.get_mutable_discrete_state(self._state_index).SetFromVector(x)

        def _StandingWarmStart(self, q_legs):
            context = self._plant.CreateDefaultContext()
            SetStandingState(self._plant, context, q_legs, RigidTransform())
            q = self._plant.GetPositions(context)
            return np.concatenate([q[self._q_waist], q[self._q_legs]])

        # ---- the tick --------------------------------------------------------------------------
        def _CalcTick(self, context):
            x_prev = ReadState(context, self._state_index)
            targets = self._Targets(*(ReadInput(port, context) for port in self._inputs))
            if targets is None:  # invalid inputs: hold the previous solution
                return self._Tick(x_prev, np.inf, IK_STATUS_UNREACHABLE)
            return self._Tick(*self._Solve(x_prev, targets))

        def _Tick(self, x, residual, status):
            if self._is_autodiff:
                tick = np.empty(_TICK_SIZE, dtype=object)
                tick[:_NUM_UNKNOWNS] = x
                tick[_RESIDUAL] = AutoDiffXd(float(residual))
                tick[_STATUS] = AutoDiffXd(float(status))
                return tick
            tick = np.empty(_TICK_SIZE)
            tick[:_NUM_UNKNOWNS] = x
            tick[_RESIDUAL] = residual
            tick[_STATUS] = status
            return tick

        def _Targets(self, com, torso, pose_l, pose_r):
            """Normalised targets, or None when an input is non-finite or a quaternion is ~0.

            Returns (p_BCom_B, unit torso quaternion, R_BLsole, p_BLsole_B, R_BRsole, p_BRsole_B).
            """
            value = self._value
            raw = np.concatenate([com, torso, pose_l, pose_r])
            if self._is_autodiff:
                raw = np.array([v.value() for v in raw])
            if not np.all(np.isfinite(raw)):
                return None
            units = []
            for q in (torso, pose_l[:4], pose_r[:4]):
                w, x, y, z = q.tolist()
                norm2 = w * w + x * x + y * y + z * z
                if not value(norm2) > _MIN_QUATERNION_NORM ** 2:
                    return None
                inverse = 1.0 / self._sqrt(norm2)
                units.append((w * inverse, x * inverse, y * inverse, z * inverse))
            return (com, np.array(units[0], dtype=self._dtype),
                    _QuaternionToRotation(units[1]), pose_l[4:],
                    _QuaternionToRotation(units[2]), pose_r[4:])

        def _Solve(self, x_prev, targets):
            """Newton steps from ``x_prev``; returns (x, residual, status)."""
            p = self._params
            value = self._value
            q_full = self._q_template.copy()
            q_full[self._q_quaternion] = targets[1]
            x = x_prev
            e = self._TaskError(q_full, x, targets)
            steps = 0
            while True:
                e_value = np.array([v.value() for v in e]) if self._is_autodiff else e
                converged = self._Converged(e_value)
                if steps >= p.max_newton_steps or (converged and steps >= p.min_newton_steps):
                    break
                J = self._TaskJacobian()
                x = self._Step(x, J, e)
                e = self._TaskError(q_full, x, targets)
                steps += 1
            residual = float(np.sqrt(e_value @ e_value))
            if not np.isfinite(residual):  # a numerical failure: hold the previous solution
                return x_prev, np.inf, IK_STATUS_UNREACHABLE
            if converged:
                return x, residual, IK_STATUS_CONVERGED
            legs = np.array([value(v) for v in x[3:]]) if self._is_autodiff else x[3:]
            at_limit = np.any(legs <= self._lower_at) or np.any(legs >= self._upper_at)
            return x, residual, IK_STATUS_UNREACHABLE if at_limit else IK_STATUS_NOT_CONVERGED

        def _Converged(self, e):
            # Squared norms of [COM, l rotation, l position, r rotation, r position] errors.
            return bool((np.square(e).reshape(5, 3).sum(axis=1) <= self._tolerance2).all())

        def _TaskError(self, q_full, x, targets):
            """Sets the plant positions to (torso, x); returns the 15 task errors."""
            com, _, R_l, p_l, R_r, p_r = targets
            plant, context = self._plant_T, self._context_T
            q_full[self._q_x] = x
            plant.SetPositions(context, q_full)
            p_com = plant.CalcCenterOfMassPositionInWorld(context)
            X_l = self._sole_l_T.CalcPoseInWorld(context).GetAsMatrix34()
            X_r = self._sole_r_T.CalcPoseInWorld(context).GetAsMatrix34()
            e = np.empty(_NUM_TASKS, dtype=self._dtype)
            e[0:3] = com - p_com
            e[3:6] = _RotationLog(R_l @ X_l[:, :3].T, self._sqrt, self._atan2, self._value)
            e[6:9] = p_l - X_l[:, 3]
            e[9:12] = _RotationLog(R_r @ X_r[:, :3].T, self._sqrt, self._atan2, self._value)
            e[12:15] = p_r - X_r[:, 3]
            return e

        def _TaskJacobian(self):
            """15×15 ∂(task)/∂x at the positions set by the last ``_TaskError``."""
            plant, context, world, kV = self._plant_T, self._context_T, self._world_T, self._kV
            J = np.empty((_NUM_TASKS, self._plant_T.num_velocities()), dtype=self._dtype)
            J[0:3] = plant.CalcJacobianCenterOfMassTranslationalVelocity(context, kV, world,
                                                                         world)
            J[3:9] = plant.CalcJacobianSpatialVelocity(context, kV, self._sole_l_T,
                                                       self._p_zero, world, world)
            J[9:15] = plant.CalcJacobianSpatialVelocity(context, kV, self._sole_r_T,
                                                        self._p_zero, world, world)
            return J[:, self._v_columns]

        def _Direction(self, x0, J0, e0):
            """The damped Newton step on values: returns (Δx, scale, Jf, A).

            Δx = A⁻¹ Jfᵀ e with A = JfᵀJf + λI, where Jf is J with the columns of the joints
            frozen at a limit (step pointing outward) zeroed; ``scale`` ≤ 1 limits the step.
            """
            p = self._params
            legs = x0[3:]
            at_lower = legs <= self._lower_at
            at_upper = legs >= self._upper_at
            limited = bool(at_lower.any() or at_upper.any())
            Jf = J0
            while True:
                Jft = Jf.T
                A = Jft @ Jf + self._damping_eye
                dx = np.linalg.solve(A, Jft @ e0)
                if not limited:
                    break
                pushing = (at_lower & (dx[3:] < 0.0)) | (at_upper & (dx[3:] > 0.0))
                if not pushing.any():
                    break
                at_lower = at_lower & ~pushing
                at_upper = at_upper & ~pushing
                free = np.ones(_NUM_UNKNOWNS)
                free[3:][pushing] = 0.0
                Jf = Jf * free  # frozen joints: zero column, so their Δx is exactly 0
            largest_joint = float(np.abs(dx[3:]).max())
            waist_step = float(np.sqrt(dx[:3] @ dx[:3]))
            scale = 1.0
            if largest_joint > p.max_joint_step_rad:
                scale = p.max_joint_step_rad / largest_joint
            if waist_step * scale > p.max_waist_step_m:
                scale = p.max_waist_step_m / waist_step
            return dx, scale, Jf, A

        def _Step(self, x, J, e):
            """One damped Newton step from x: frozen joints at limits, step limit, clamping."""
            if not self._is_autodiff:
                dx, scale, _, _ = self._Direction(x, J, e)
                x_new = x + scale * dx
                x_new[3:] = np.minimum(np.maximum(x_new[3:], self._lower), self._upper)
                return x_new
            J0, dJ = _SplitAutoDiff(J)
            e0, de = _SplitAutoDiff(e)
            x0 = np.array([v.value() for v in x])
            dx, scale, Jf, A = self._Direction(x0, J0, e0)
            # Exact derivative of the solve: d(Δx) = A⁻¹ (d(Jfᵀ e) − dA·Δx), with
            # dA = dJfᵀ Jf + Jfᵀ dJf and dJf = dJ on the free columns.
            k = max(dJ.shape[-1], de.shape[-1])
            dJ = np.pad(dJ, ((0, 0), (0, 0), (0, k - dJ.shape[-1])))
            de = np.pad(de, ((0, 0), (0, k - de.shape[-1])))
            free = np.any(Jf != 0.0, axis=0) | np.all(J0 == 0.0, axis=0)
            dJf = dJ * free[None, :, None]
            dA_dx = np.einsum("jin,jk,k->in", dJf, Jf, dx) + \
                np.einsum("ji,jkn,k->in", Jf, dJf, dx)
            db = np.einsum("jin,j->in", dJf, e0) + Jf.T @ de
            grad = np.linalg.solve(A, db - dA_dx) * scale
            x_new = x + InitializeAutoDiff(dx * scale, grad).reshape(-1)
            for i in range(3, _NUM_UNKNOWNS):
                v = x_new[i].value()
                if v < self._lower[i - 3]:
                    x_new[i] = AutoDiffXd(self._lower[i - 3])
                elif v > self._upper[i - 3]:
                    x_new[i] = AutoDiffXd(self._upper[i - 3])
            return x_new

    return Impl


ComInverseKinematics = ComInverseKinematics_[None]
ComInverseKinematics.__doc__ = ComInverseKinematics_[float].__doc__

__all__ = [
    "ComInverseKinematics",
    "ComInverseKinematicsParams",
    "ComInverseKinematics_",
    "IK_STATUS_CONVERGED",
    "IK_STATUS_NOT_CONVERGED",
    "IK_STATUS_UNREACHABLE",
]
