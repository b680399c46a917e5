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

import dataclasses

import numpy as np
from pydrake.autodiffutils import AutoDiffXd
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import LeafSystem_
from pydrake.systems.scalar_conversion import TemplateSystem

from coman_drake._internal.config import Config, Field
from coman_drake._internal.systems import (
    BlockAccessors,
    CheckPeriod,
    DeclareTickCache,
    DeclareTickOutput,
    DeclareTickUpdate,
    ReadInput,
    ReadState,
)
from coman_drake.robot.model import (
    LEG_JOINT_NAMES,
    NUM_LEG_JOINTS,
    MakeComanPlant,
    RobotModelOf,
    StandingStartOf,
)
from coman_drake.stabilizer.com_ik_solver import (
    IK_STATUS_CONVERGED,
    IK_STATUS_NOT_CONVERGED,
    IK_STATUS_UNREACHABLE,
    NUM_UNKNOWNS,
    ComIkSolver,
)

# State layout: [warm start (15) | held-tick count (1)]. Tick vector layout: [new state (16) |
# ik_residual (1) | ik_status (1)]; the joint reference is the leg part of the new warm start.
_HELD = NUM_UNKNOWNS
_STATE_SIZE = NUM_UNKNOWNS + 1
_TICK_SIZE = _STATE_SIZE + 2
_RESIDUAL = _STATE_SIZE
_STATUS = _STATE_SIZE + 1


@dataclasses.dataclass
class ComInverseKinematicsParams(Config):
    """Parameters of :class:`ComInverseKinematics` (units in each field's description).

    Attributes:
        max_newton_steps: most Newton steps per tick (count, 1..100).
        min_newton_steps: Newton steps taken every tick even when the warm start already meets the
            tolerance (count, 0..max_newton_steps). With 1 (the default) the update stays a
            smooth function of inputs and state at a converged point, so its linearisation
            (AutoDiff, or finite differences smaller than the tolerance) is the solution's
            sensitivity; with 0 a still target costs no Jacobian, but the update is then locally
            constant in the targets.
        tolerance_m: converged when the COM error and both sole position errors are at most this
            long, m.
        tolerance_rad: ... and both sole orientation errors at most this angle, rad.
        damping: Levenberg–Marquardt λ added to the diagonal of JᵀJ (J mixes m/m, m/rad, rad/m,
            rad/rad; λ in those squared units). Small: it only regularises singular poses.
        error_damping_gain: μ in λ = damping + μ·max(0, ‖W e‖ − r0)², where W e is the
            weighted task error (see ``foot_weight``; m and rad counted alike), [0, 1000]. Far
            from a solution (an unreachable target) the step turns towards steepest descent and
            the iteration settles at the best compromise instead of wandering.
        error_damping_threshold: r0, the weighted error norm (m/rad mixed, as ``ik_residual``)
            below which λ = damping exactly, so near a solution the steps are plain Newton
            steps and the update is smooth, [0, 1].
        joint_limit_margin_rad: leg joints are kept this far inside the plant's position limits,
            rad (0..0.1).
        knee_min_rad: lower bound of both knees in the solution, rad, [-0.2, 1.0]. The model lets
            the knees hyperextend to −0.1745 rad; a target beyond reach would otherwise drive
            the solution through the straight-leg singularity onto the hyperextended branch,
            where it stays. The effective bound is the larger of this and the model's limit
            plus ``joint_limit_margin_rad``.
        max_joint_step_rad: largest change of any leg joint in one Newton step, rad; a longer step
            is scaled down as a whole (keeps unreachable targets from throwing the solution around).
        max_waist_step_m: largest waist translation in one Newton step, m (scaled the same way).
        foot_weight: weight of the sole pose errors (m and rad) against the COM error (m) in the
            least-squares step, dimensionless (0, 1000]. Reachable targets are met exactly
            whatever it is; for unreachable ones the soles stay near their targets and the COM
            gives.
    """

    max_newton_steps: int = Field(3, "", "[1, 100]")
    min_newton_steps: int = Field(1, "", "[0, 100]")
    tolerance_m: float = Field(1e-6, "m", "(0, 0.01]")
    tolerance_rad: float = Field(1e-5, "rad", "(0, 0.1]")
    damping: float = Field(1e-6, "", "(0, 1]")
    error_damping_gain: float = Field(1.0, "", "[0, 1000]")
    error_damping_threshold: float = Field(0.01, "", "[0, 1]")
    joint_limit_margin_rad: float = Field(0.0, "rad", "[0, 0.1]")
    knee_min_rad: float = Field(0.05, "rad", "[-0.2, 1.0]")
    max_joint_step_rad: float = Field(0.3, "rad", "(0, 3.141592653589793]")
    max_waist_step_m: float = Field(0.05, "m", "(0, 1]")
    foot_weight: float = Field(10.0, "", "(0, 1000]")

    def _CheckConsistency(self, prefix: str):
        """At most ``max_newton_steps`` forced steps."""
        if self.min_newton_steps > self.max_newton_steps:
            raise ValueError(f"{prefix}.min_newton_steps = {self.min_newton_steps}: accepted "
                             f"range [0, max_newton_steps = {self.max_newton_steps}]")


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

    class Impl(BlockAccessors, LeafSystem_[T]):
        """COM-based inverse kinematics: COM, torso and sole targets in Σ_B → 12 joint references.

        Every tick starts from the stored solution (the warm start), takes damped Newton steps
        toward this tick's targets, clamps the joints to their limits, outputs the joints and
        stores the new solution (DESIGN.md §3 tick-cache pattern: outputs carry this tick's
        value, no delay).

        Method: the robot-only plant's world frame is Σ_B. The waist orientation is set to
        ``torso_orientation`` (normalised) exactly. The 15 unknowns x = [p_BWaist_B, q_legs]
        are solved against the 15 task errors e = [COM; l_sole (rotation, position); r_sole
        (rotation, position)] with damped, weighted Newton steps
        Δx = (JᵀW²J + λI)⁻¹ JᵀW² e, W = diag(1 (COM), ``foot_weight`` (soles)),
        λ = ``damping`` + ``error_damping_gain``·max(0, ‖W e‖ − ``error_damping_threshold``)².
        J holds the columns of Drake's kV-Jacobians for the waist translation (velocities 3..5
        of the floating base: its velocities are [ω_WB, v_WB] and its positions [quaternion,
        p_WB], so these columns are ∂/∂p_BWaist_B) and the 12 leg joints. Orientation errors
        are log(R_target·R_currentᵀ) expressed in Σ_B. A joint whose step would cross a limit
        (± ``joint_limit_margin_rad``; knees ≥ ``knee_min_rad``) is fixed to land on it and the
        other unknowns are re-solved; the step is then scaled so that no joint moves more than
        ``max_joint_step_rad`` and the waist no more than ``max_waist_step_m``. Steps stop when
        the tolerances are met (after at least ``min_newton_steps``) or after
        ``max_newton_steps``. A reachable target is met exactly (W and λ only shape the path);
        an unreachable one settles at the weighted least-squares compromise within the limits,
        soles first.

        Input ports:
            com_position (3): desired COM p_BCom_B, m.
            torso_orientation (4): desired waist orientation in Σ_B, quaternion [w, x, y, z]
                (need not be normalised).
            foot_pose_l (7): desired l_sole pose X_BLsole, [qw, qx, qy, qz, x, y, z] (m).
            foot_pose_r (7): desired r_sole pose X_BRsole, same layout.

        Output ports:
            joint_position_reference (12): leg-joint angles, rad, the plant's actuator order
                (``LEG_JOINT_NAMES``), always finite and within the limits (model limits ±
                ``joint_limit_margin_rad``, knees ≥ ``knee_min_rad``).
            ik_residual (1): Euclidean norm of the 15-vector task error after this tick's
                steps, mixing m (COM and sole positions) and rad (sole orientations) with
                1 rad counted as 1 m; +inf when the inputs are invalid.
            ik_status (1): 0 = converged (every position error ≤ ``tolerance_m``, every
                orientation error ≤ ``tolerance_rad``); 1 = not converged within this tick's
                steps, still progressing; 2 = unreachable: not converged with a joint at a
                limit, or stalled (the last step removed < 1 % of the weighted error: the best
                compromise of an out-of-reach target), or invalid inputs (non-finite, or a zero
                quaternion) — then the previous solution is held.

        State:
            One periodic discrete group (16): the warm start [p_BWaist_B (3, m), q_legs (12,
            rad)], then the held-tick count. Default: the named standing pose
            (``StandingJointPositions``) with the soles flat at their default poses (y = ±0.0726
            m, z = 0 in Σ_B), as ``SetStandingState`` with X_WB = identity places it, and a
            count of 0. ``SetWarmStart`` sets the warm start in a context. The held-tick count:
            ticks so far with ``ik_status`` = 2, whose previous solution was held
            (:meth:`HeldTicks`; a diagnostic counter: its update carries no derivatives and is
            rounded, so it adds a zero row to a linearisation, not a mode at 1).

        Parameters:
            plant: the float robot-only plant (``MakeComanPlant()``; None builds one). The block
                keeps it and, for T = AutoDiffXd, its ``ToAutoDiffXd()`` conversion.
            period_s: control period, s (default 1 ms).
            params: :class:`ComInverseKinematicsParams`.

        Scalar types: float and AutoDiffXd. The AutoDiffXd version takes the same steps on the
        converted plant (same values) and differentiates them exactly — the linear solve as
        d(Δx) = A⁻¹(d(b) − dA·Δx), the step-limit scale and λ included; branch decisions
        (tolerance, which joints are fixed at a limit, which step limit binds) use the values.
        At a converged point with ``min_newton_steps`` ≥ 1 the derivative of the update with
        respect to the targets is the solution's sensitivity J⁻¹ ∂(target) up to the damping
        (relative error ~λ/σ_min(WJ)², ~1e-3 here), and with respect to the warm start it is
        of that small size (the block is a fast, almost dead-beat filter). ``ik_residual`` and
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
            self._params = dataclasses.replace(params).validate()
            self._solver = ComIkSolver(plant, self._params, T is AutoDiffXd)
            self._is_autodiff = T is AutoDiffXd

            # The named standing pose of the plant's model (computed once per process and
            # model: StandingStartOf's cache).
            self._default_warm_start = self._StandingWarmStart(
                StandingStartOf(model=RobotModelOf(plant)).standing_q)
            self._state_index = self.DeclareDiscreteState(
                np.concatenate([self._default_warm_start, [0.0]]))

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
                              _STATE_SIZE)

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other._plant, other._period_s, other._params,
                            converter=converter)

        def state_names(self) -> tuple:
            """Names of the discrete state entries: the warm start p_BWaist_B (m) and the 12 leg
            angles (rad, actuator order).
            """
            return tuple(["waist_x", "waist_y", "waist_z"] + [f"{j}_q" for j in LEG_JOINT_NAMES]
                         + ["held_ticks"])

        def HeldTicks(self, context) -> int:
            """Ticks so far (in this system's ``context``) whose solution was held: ``ik_status``
            2, an unreachable target or invalid inputs.
            """
            value = context.get_discrete_state(self._state_index).GetAtIndex(_HELD)
            return int(round(value.value() if self._is_autodiff else value))

        # ---- public helpers -------------------------------------------------------------------
        def plant(self) -> MultibodyPlant:
            """The float robot-only plant the block solves on (its world frame is Σ_B)."""
            return self._plant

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
            state = context.get_mutable_discrete_state(self._state_index)
            for i, v in enumerate(x):  # the held-tick count is kept
                state.SetAtIndex(i, v)

        def _StandingWarmStart(self, q_legs):
            return self._solver.StandingWarmStart(q_legs)

        # ---- the tick --------------------------------------------------------------------------
        def _CalcTick(self, context):
            state = ReadState(context, self._state_index)
            x_prev, held = state[:NUM_UNKNOWNS], state[_HELD]
            # The count is an integer: rounded (a perturbation of it has no effect, so finite
            # differences see a zero row) and, for AutoDiffXd, a value without derivatives.
            held = float(round(held.value() if self._is_autodiff else held))
            targets = self._solver.Targets(*(ReadInput(port, context) for port in self._inputs))
            if targets is None:  # invalid inputs: hold the previous solution
                return self._Tick(self._solver.Clamp(x_prev), np.inf, IK_STATUS_UNREACHABLE,
                                  held)
            return self._Tick(*self._solver.Solve(x_prev, targets), held)

        def _Tick(self, x, residual, status, held):
            held += 1.0 if status == IK_STATUS_UNREACHABLE else 0.0
            if self._is_autodiff:
                tick = np.empty(_TICK_SIZE, dtype=object)
                tick[:NUM_UNKNOWNS] = x
                tick[_HELD] = AutoDiffXd(held)
                tick[_RESIDUAL] = AutoDiffXd(float(residual))
                tick[_STATUS] = AutoDiffXd(float(status))
                return tick
            return np.concatenate((x, (held, residual, status)))  # [x | held | residual | status]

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
