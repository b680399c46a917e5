"""Static sag compensation of the compliant joints: joint-reference offsets that cancel the
deflection of the series-elastic joints under the robot's weight.

The COM IK (Fig. 7) plans a rigid posture — torso upright, COM over the support — but the
position-controlled SEA joints (servo in series with a spring, coman_facts §3) deflect under the
static load by τ/K_j. On flat ground that load is constant and a fixed offset cancels it
(:func:`SagCompensation`). On a slope it is not: with the torso upright and the COM over the
support, the legs lean by the slope angle, the ankle and knee torques change, and the uncompensated
deflections tilt the torso by about a quarter of the sagittal slope (2.2° on the −8° platform of
Experiment IV). :class:`SagCompensator` therefore adds the offset of the current equilibrium
q0 = −α̂ (eq. 20), read from a table computed here with the model's own statics
(:func:`coman_drake.robot.model.StaticStandingState`, gravity along the pendulum direction b of eq. 21).

While walking the load also moves between the legs: :func:`SupportSagTables` holds the offsets of
the robot on one sole (the stance leg carrying everything, the swing leg only itself), and the
block blends them with the double-support offset by the walking pattern's planned weight share.

This is a model-based feed-forward of this package, not a block of the paper (the
``sag_compensation`` extension): it shifts the joint references by a slowly varying offset (q0 is
filtered at the estimator's cut-off) and leaves the joints' dynamic compliance, which the
admittance controller relies on, unchanged. Why: without it the torso sags by about a quarter of
the sagittal slope on Experiment IV's platform, and quiet standing does not realise the IK's
pose (docs: extensions/sag-compensation). Where it acts: ``sag_offset`` + the COM IK's joint
references → the SEA.
"""

import bisect
import dataclasses

import numpy as np
from pydrake.autodiffutils import AutoDiffXd
from pydrake.multibody.tree import JacobianWrtVariable
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import BasicVector_, DiagramBuilder, LeafSystem_
from pydrake.systems.primitives import ConstantVectorSource
from pydrake.systems.scalar_conversion import TemplateSystem

from coman_drake._internal.config import Config, Field
from coman_drake._internal.systems import CheckNumber, ReadInput
from coman_drake.extensions.base import Extension
from coman_drake.robot.model import (
    NUM_LEG_JOINTS,
    LegJoints,
    MakeComanPlant,
    StandingFootPoses,
    StaticStandingState,
    WaistPoseForFlatSoles,
)
from coman_drake.stabilizer.attitude_compensation import AttitudeCompensation
from coman_drake.stabilizer.com_inverse_kinematics import ComInverseKinematics, ComInverseKinematicsParams


@dataclasses.dataclass
class SagCompensationParams(Config):
    """Settings of the sag compensation (``controller.sag_compensation``).

    Attributes:
        slope_range_deg: the offset follows the slope: tabulated over equilibria |q0| ≤ this
            range per axis and read at the estimator's q0 (0: the fixed flat-ground offset).
        follow_support: while walking (with a slope range > 0), the offset also follows the
            pattern's planned support: the stance leg's for the whole weight, the swing leg's
            for itself (:func:`SupportSagTables`), blended by the planned weight share.
    """

    slope_range_deg: float = Field(20.0, "deg", "[0, 30]")
    follow_support: bool = Field(True)


@dataclasses.dataclass(frozen=True)
class SagTableSpec:
    """What the sag-compensation tables depend on (the builder fills it from the scenario).

    Attributes:
        joint_stiffness_Nm_per_rad: the 12 effective joint stiffnesses K_j, N·m/rad, actuator
            order (``robot.series_elastic_actuators.JointStiffness``).
        period_s: control period of the COM IK that solves the postures, s.
        ik: the COM IK's parameters (the postures are those it commands).
        pendulum_length_m: the admittance law's pendulum length l, m (COM at θ_d, eq. 25).
        slope_range_deg: the tables span q0 in [−range, +range] per axis, deg (steps ≤ 2.5°).
        sway_m: the walking pattern's sway amplitude, m (the COM over the stance foot in the
            single-support tables; unused by the double-support table).
        model: the robot model whose postures and joint torques the tables hold
            (``robot.model``).
    """

    joint_stiffness_Nm_per_rad: tuple
    period_s: float = 0.001
    ik: ComInverseKinematicsParams = dataclasses.field(default_factory=ComInverseKinematicsParams)
    pendulum_length_m: float = 0.35
    slope_range_deg: float = 20.0
    sway_m: float = 0.0
    model: str = "lower_body"

    def __post_init__(self):
        self.validate("SagTableSpec")

    def validate(self, prefix: str = "SagTableSpec"):
        """Raises ``ValueError`` naming ``prefix.<field>`` for a value out of range."""
        k = np.asarray(self.joint_stiffness_Nm_per_rad, dtype=float)
        if k.shape != (NUM_LEG_JOINTS,) or not np.all(np.isfinite(k)) or np.any(k <= 0):
            raise ValueError(f"{prefix}.joint_stiffness_Nm_per_rad = {self.joint_stiffness_Nm_per_rad!r}: "
                             "expected 12 finite stiffnesses > 0 N·m/rad")
        object.__setattr__(self, "joint_stiffness_Nm_per_rad", tuple(float(v) for v in k))
        CheckNumber(prefix, "period_s", self.period_s, 0.0, 1.0, lo_open=True)
        CheckNumber(prefix, "pendulum_length_m", self.pendulum_length_m, 0.0, 5.0, lo_open=True)
        CheckNumber(prefix, "slope_range_deg", self.slope_range_deg, 0.0, 45.0)
        CheckNumber(prefix, "sway_m", self.sway_m, 0.0, 0.2)
        if not isinstance(self.ik, ComInverseKinematicsParams):
            raise ValueError(f"{prefix}.ik: expected ComInverseKinematicsParams, got "
                             f"{type(self.ik).__name__}")

    def Key(self, standing_q) -> tuple:
        """A hashable key of everything a table depends on (the tables' cache)."""
        return (tuple(np.round(np.asarray(standing_q, dtype=float), 12)),
                self.joint_stiffness_Nm_per_rad, float(self.slope_range_deg),
                float(self.pendulum_length_m), float(self.period_s), repr(self.ik),
                float(self.sway_m), self.model)


def PendulumGravity(equilibrium_rad, gravity_mps2: float = 9.81) -> np.ndarray:
    """Gravity expressed in Σ_B (m/s²) when the pendulum's equilibrium q0 (2, rad) is vertical:
    −g·b with b = [b_z tan q0_y, −b_z tan q0_x, b_z], b_z = 1/sqrt(1 + tan² q0_x + tan² q0_y)
    (eq. 21; q0 = −α on a slope α, eq. 20).
    """
    tan_x, tan_y = np.tan(np.asarray(equilibrium_rad, dtype=float))
    b_z = 1.0 / np.sqrt(1.0 + tan_x * tan_x + tan_y * tan_y)  # eq. 21
    return -gravity_mps2 * np.array([b_z * tan_y, -b_z * tan_x, b_z])


def SlopePosture(standing_q, spec: SagTableSpec, equilibrium_rad, settle_ticks: int = 50,
                 com_shift_m=(0.0, 0.0, 0.0)) -> np.ndarray:
    """The joint references (12, rad, actuator order) the stabiliser commands at rest on a slope
    with equilibrium q0: COM at θ_d = q0 (eq. 25 with the admittance's pendulum length), torso
    from the attitude compensation (eqs. 21-23), the standing foot poses; solved by the
    package's ComInverseKinematics itself (so the offset matches what it will command).
    ``com_shift_m`` (3, m, Σ_B) is added to the COM target (the walking pattern's sway).
    None where the IK cannot reach that posture (residual > 1e-6).
    """
    q0 = np.asarray(equilibrium_rad, dtype=float)
    period = spec.period_s
    builder = DiagramBuilder()
    attitude = builder.AddSystem(AttitudeCompensation(period))
    ik = builder.AddSystem(ComInverseKinematics(MakeComanPlant(model=spec.model), period, spec.ik))
    tan_x, tan_y = np.tan(q0)
    z_d = spec.pendulum_length_m / np.sqrt(1.0 + tan_x ** 2 + tan_y ** 2)
    sources = {"equilibrium": (attitude, q0),
               "com_position": (ik, np.array([z_d * tan_y, -z_d * tan_x, z_d])  # eq. 25
                                + np.asarray(com_shift_m, dtype=float))}
    feet = StandingFootPoses(standing_q, spec.model)
    sources["foot_pose_l"], sources["foot_pose_r"] = (ik, feet[0]), (ik, feet[1])
    for port, (system, value) in sources.items():
        src = builder.AddSystem(ConstantVectorSource(np.asarray(value, dtype=float)))
        builder.Connect(src.get_output_port(), system.GetInputPort(port))
    builder.Connect(attitude.GetOutputPort("torso_orientation"),
                    ik.GetInputPort("torso_orientation"))
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    ik_context = ik.GetMyContextFromRoot(context)
    ik.SetWarmStart(ik_context, standing_q)
    Simulator(diagram, context).AdvanceTo(settle_ticks * period)
    if ik.GetOutputPort("ik_residual").Eval(ik_context)[0] > 1e-6:
        return None
    return np.array(ik.GetOutputPort("joint_position_reference").Eval(ik_context))


#: Accepted ``support`` of :func:`SagOffset`: both soles (wrenches split at minimum norm), or
#: the whole robot on one sole (the other foot in the air).
SUPPORTS = ("double", "left", "right")


def SagOffset(q_ref, joint_stiffness_Nm_per_rad, equilibrium_rad=(0.0, 0.0), plant=None,
              support: str = "double"):
    """The offset Δ (12, rad) such that references q_ref + Δ hold the joints statically at q_ref
    on a slope of equilibrium q0 (gravity :func:`PendulumGravity` (q0)).

    At the static equilibrium K_j (q_ref + Δ − q) = τ_j(q) (:func:`StaticStandingState`); for it
    to lie at q = q_ref, Δ = τ_j(q_ref) / K_j: the joint torques that hold the posture q_ref,
    divided by the joints' stiffness — one evaluation, no iteration. ``support`` (one of
    :data:`SUPPORTS`) says which soles carry the robot: ``"double"`` splits the ground wrenches
    between both at minimum norm (:func:`StaticStandingState`); ``"left"`` / ``"right"`` put the
    whole weight on that sole, so the other leg carries only itself (single support).
    """
    if support not in SUPPORTS:
        raise ValueError(f"SagOffset: support = {support!r}: accepted values {list(SUPPORTS)}")
    plant = MakeComanPlant() if plant is None else plant
    q_ref = np.asarray(q_ref, dtype=float)
    k = np.asarray(joint_stiffness_Nm_per_rad, dtype=float)
    if support == "double":
        # One step of StaticStandingState evaluates τ_j at its starting point, q = q_ref.
        _, _, tau = StaticStandingState(q_ref, k, PendulumGravity(equilibrium_rad),
                                        iterations=1, plant=plant)
    else:
        tau = _SingleSupportTorques(plant, q_ref, PendulumGravity(equilibrium_rad),
                                    0 if support == "left" else 1)
    return tau / k


def _SingleSupportTorques(plant, q, gravity_B_mps2, stance: int) -> np.ndarray:
    """Joint torques (12, N·m) holding posture q statically with the robot on one sole only
    (``stance`` 0 = l_sole, 1 = r_sole; soles parallel to Σ_B, gravity ``gravity_B_mps2``).
    """
    gravity_before = plant.gravity_field().gravity_vector().copy()
    try:
        plant.mutable_gravity_field().set_gravity_vector(np.asarray(gravity_B_mps2, dtype=float))
        context = plant.CreateDefaultContext()
        joints = LegJoints(plant)
        soles = [plant.GetFrameByName("l_sole"), plant.GetFrameByName("r_sole")]
        waist = plant.GetBodyByName("waist")
        plant.SetFreeBodyPose(context, waist,
                              WaistPoseForFlatSoles(plant, context, q, waist, joints, soles))
        tau_g = plant.CalcGravityGeneralizedForces(context)
        J = plant.CalcJacobianSpatialVelocity(context, JacobianWrtVariable.kV, soles[stance],
                                              np.zeros(3), plant.world_frame(),
                                              plant.world_frame())  # 6 × nv, at the sole origin
        # The floating base's 6 equations fix the stance sole's wrench uniquely.
        wrench = -np.linalg.solve(J[:, :6].T, tau_g[:6])
        return -(tau_g + J.T @ wrench)[[j.velocity_start() for j in joints]]
    finally:
        plant.mutable_gravity_field().set_gravity_vector(gravity_before)


def SagCompensation(standing_q, spec: SagTableSpec) -> np.ndarray:
    """The fixed flat-ground offset (12, rad): references standing_q + Δ give the static
    equilibrium standing_q under the robot's weight (``controller.sag_compensation``).
    """
    return SagOffset(standing_q, spec.joint_stiffness_Nm_per_rad)


def SagCompensationTable(standing_q, spec: SagTableSpec):
    """Offsets (rad) tabulated over the equilibrium, one axis at a time.

    Returns:
        (grid_rad, offsets): ``grid_rad`` (n,) equilibria from −range to +range
        (``spec.slope_range_deg``, steps of at most 2.5°), ``offsets`` (2, n, 12): row 0 along
        q0_x (q0_y = 0), row 1 along q0_y (q0_x = 0). Beyond the postures the COM IK can reach
        (or where no static equilibrium exists), the last reachable offset is held. Cached per
        configuration (``spec.sway_m`` does not enter).
    """
    spec = dataclasses.replace(spec, sway_m=0.0)
    key = spec.Key(standing_q)
    if key not in _TABLES:
        _TABLES[key] = _Table(standing_q, spec)
    return _TABLES[key]


def SupportSagTables(standing_q, spec: SagTableSpec):
    """Single-support offsets (rad) for walking, tabulated over the equilibrium like
    :func:`SagCompensationTable`.

    In single support the stance leg carries the whole robot — about twice its double-support
    knee torque — while the swing leg carries only itself: the double-support offset, kept on
    the swing leg, would press the lifted foot back onto the plate (on the 0.8 rad knee posture
    of Experiment V by 3.7° at the swing knee), and the stance leg would sag by as much.

    Returns:
        (grid_rad, offsets): the grid of :func:`SagCompensationTable` and ``offsets``
        (2, 2, n, 12): [stance l_sole, stance r_sole] × [along q0_x, along q0_y]. Each entry is
        :func:`SagOffset` with that ``support`` for the posture the COM IK commands with the COM
        shifted over the stance foot by the pattern's sway amplitude (``spec.sway_m``, +y for
        the left foot). Held beyond the reachable postures; cached.
    """
    key = spec.Key(standing_q)
    sway_m = float(spec.sway_m)
    if key not in _SUPPORT_TABLES:
        tables = [_Table(standing_q, spec, support, (0.0, sign * sway_m, 0.0))
                  for support, sign in (("left", 1.0), ("right", -1.0))]
        offsets = np.stack([table for _, table in tables])
        offsets.setflags(write=False)
        _SUPPORT_TABLES[key] = (tables[0][0], offsets)
    return _SUPPORT_TABLES[key]


_TABLES = {}  # SagCompensationTable's cache: configuration key -> (grid_rad, offsets)
_SUPPORT_TABLES = {}  # SupportSagTables' cache


def _Table(standing_q, spec: SagTableSpec, support="double", com_shift_m=(0.0, 0.0, 0.0)):
    standing_q = np.round(np.asarray(standing_q, dtype=float), 12)  # as in the cache key
    stiffness, range_deg = np.array(spec.joint_stiffness_Nm_per_rad), float(spec.slope_range_deg)
    n = 2 * int(np.ceil(range_deg / 2.5)) + 1
    grid = np.radians(np.linspace(-range_deg, range_deg, n))
    plant = MakeComanPlant(model=spec.model)
    offsets = np.zeros((2, n, 12))
    centre = n // 2
    for axis in range(2):
        for direction in (1, -1):  # outward from q0 = 0; beyond the reachable postures, hold
            reachable, last = True, None
            for i in range(centre, n if direction > 0 else -1, direction):
                if reachable:
                    q0 = np.zeros(2)
                    q0[axis] = grid[i]
                    posture = SlopePosture(standing_q, spec, q0, com_shift_m=com_shift_m)
                    reachable = posture is not None
                    if reachable:
                        last = SagOffset(posture, stiffness, q0, plant, support)
                if last is None:
                    raise RuntimeError("SagCompensationTable: the COM IK cannot reach the "
                                       f"standing posture (COM shifted by {com_shift_m} m)")
                offsets[axis, i] = last
    grid.setflags(write=False)
    offsets.setflags(write=False)
    return grid, offsets


@TemplateSystem.define("SagCompensator_", T_list=[float, AutoDiffXd])
def SagCompensator_(T):

    class Impl(LeafSystem_[T]):
        """Joint-reference offset for the current equilibrium (no state, direct feedthrough).

        Input ports:
            equilibrium (2): q0 [about x, about y] in Σ_B, rad (eq. 20).
            support_weight_l (1), only with ``support_offsets``: the planned share w of the
                weight on the left sole, [0, 1] (``WalkInPlacePattern.support_weight_l``).
        Output port:
            joint_offset (12): Δ(q0), rad, actuator order, added to the COM IK's references.
            Δ(q0) = Δ_x(q0_x) + Δ_y(q0_y) − Δ(0): the per-axis tables interpolated linearly
            (held at the ends of the tabulated range), the two axes superposed. The table
            holds, per q0, :func:`SagOffset` of the posture the IK commands there
            (:func:`SlopePosture`), so references IK + Δ hold that posture statically.
            With ``support_offsets`` (walking), Δ = Δ_D + a_l (Δ_L − Δ_D) + a_r (Δ_R − Δ_D),
            a_l = max(0, 2w − 1), a_r = max(0, 1 − 2w): double support at w = ½, single
            support on the left / right sole at w = 1 / 0. Each blend is the offset of a
            statically admissible split of the ground wrenches (a convex combination of two).

        Args:
            grid_rad: (n,) strictly increasing equilibria of the tables, rad.
            offsets: (2, n, 12) double-support offsets (:func:`SagCompensationTable`), rad.
            support_offsets: None, or (2, 2, n, 12) single-support offsets on the left and the
                right sole (:func:`SupportSagTables`), rad.
        """

        def _construct(self, grid_rad=None, offsets=None, support_offsets=None,
                       converter=None):
            LeafSystem_[T].__init__(self, converter)
            grid = np.asarray(grid_rad, dtype=float).reshape(-1)
            table = np.asarray(offsets, dtype=float)
            if grid.size < 2 or np.any(np.diff(grid) <= 0):
                raise ValueError("grid_rad: expected at least 2 strictly increasing angles")
            if table.shape != (2, grid.size, 12) or not np.all(np.isfinite(table)):
                raise ValueError(f"offsets: expected a finite (2, {grid.size}, 12) array, got "
                                 f"shape {table.shape}")
            tables = [table]
            if support_offsets is not None:
                support = np.asarray(support_offsets, dtype=float)
                if support.shape != (2, 2, grid.size, 12) or not np.all(np.isfinite(support)):
                    raise ValueError(f"support_offsets: expected a finite (2, 2, {grid.size}, "
                                     f"12) array, got shape {support.shape}")
                tables += [support[0], support[1]]
            self._grid, self._tables = grid, tables
            # For T = float: the grid as Python floats (bisect instead of np.searchsorted) and
            # each segment's slope computed once, by the same expression as _Interpolate's.
            self._grid_f = grid.tolist()
            self._slopes = [[(t[a][1:] - t[a][:-1]) / (grid[1:] - grid[:-1])[:, None]
                             for a in range(2)] for t in tables]
            self._zero = [0.5 * (self._Interpolate(t, 0, 0.0) + self._Interpolate(t, 1, 0.0))
                          for t in tables]
            self._equilibrium = self.DeclareVectorInputPort("equilibrium", 2)
            self._weight = None if support_offsets is None else \
                self.DeclareVectorInputPort("support_weight_l", 1)
            self.DeclareVectorOutputPort("joint_offset", BasicVector_[T](12), self._Calc)

        def _construct_copy(self, other, converter=None):
            support = None if len(other._tables) == 1 else np.stack(other._tables[1:])
            Impl._construct(self, other._grid, other._tables[0], support, converter=converter)

        def _Interpolate(self, table, axis, q):
            value = float(q.value()) if hasattr(q, "value") else float(q)
            grid, table = self._grid, table[axis]
            if value <= grid[0]:
                return table[0] + 0.0 * q
            if value >= grid[-1]:
                return table[-1] + 0.0 * q
            i = min(int(np.searchsorted(grid, value, side="right")) - 1, grid.size - 2)
            slope = (table[i + 1] - table[i]) / (grid[i + 1] - grid[i])
            return table[i] + slope * (q - grid[i])

        def _InterpolateFloat(self, k, axis, q):
            """``_Interpolate`` for a float ``q``: the same values, the segment found by bisect
            and its slope precomputed (this runs every control tick).
            """
            grid, table = self._grid_f, self._tables[k][axis]
            if q <= grid[0]:
                return table[0] + 0.0 * q
            if q >= grid[-1]:
                return table[-1] + 0.0 * q
            i = min(bisect.bisect_right(grid, q) - 1, len(grid) - 2)
            return table[i] + self._slopes[k][axis][i] * (q - grid[i])

        def _Offset(self, k, q0):
            if T is float:
                q_x, q_y = float(q0[0]), float(q0[1])
                if q_x == q_x and q_y == q_y:  # (NaN: the generic path's NaN semantics)
                    return self._InterpolateFloat(k, 0, q_x) + \
                        self._InterpolateFloat(k, 1, q_y) - self._zero[k]
            table = self._tables[k]
            return self._Interpolate(table, 0, q0[0]) + self._Interpolate(table, 1, q0[1]) \
                - self._zero[k]

        def _Calc(self, context, output):
            q0 = ReadInput(self._equilibrium, context)
            delta = self._Offset(0, q0)
            if self._weight is not None:
                w = ReadInput(self._weight, context)[0]
                w_value = float(w.value()) if hasattr(w, "value") else float(w)
                if not np.isfinite(w_value):
                    w, w_value = 0.5 + 0.0 * w, 0.5  # a corrupt weight: double support
                if w_value > 0.5:
                    delta = delta + min(2.0 * w - 1.0, 1.0) * (self._Offset(1, q0) - delta)
                elif w_value < 0.5:
                    delta = delta + min(1.0 - 2.0 * w, 1.0) * (self._Offset(2, q0) - delta)
            output.SetFromVector(delta)

    return Impl


SagCompensator = SagCompensator_[None]

def SagTableSpecOf(loop) -> SagTableSpec:
    """The tables' configuration in a stabiliser under construction (its scenario, standing
    start and resolved admittance parameters; the SEA's joint stiffnesses).
    """
    scenario, settings = loop.scenario, loop.scenario.controller.sag_compensation
    return SagTableSpec(
        joint_stiffness_Nm_per_rad=tuple(loop.joint_stiffness_Nm_per_rad),
        period_s=loop.period_s, ik=scenario.controller.ik,
        pendulum_length_m=loop.admittance_params.length_m,
        slope_range_deg=settings.slope_range_deg,
        sway_m=scenario.walking.pattern.sway_amplitude_m, model=scenario.robot.model)


class SagCompensationExtension(Extension):
    """The sag compensation as an extension: the offset source ``sag_offset`` whose output is
    added to the COM IK's joint references.
    """

    NAME = "sag_compensation"
    SETTINGS = SagCompensationParams

    def OffsetReferences(self, loop):
        """A ``SagCompensator`` reading the equilibrium (and while walking the planned support),
        or the fixed flat-ground offset.
        """
        standing_q = loop.start.standing_q
        spec = SagTableSpecOf(loop)
        if self.settings.slope_range_deg > 0:
            grid, table = SagCompensationTable(standing_q, spec)
            support = None
            if loop.scenario.walking.enabled and self.settings.follow_support:
                support = SupportSagTables(standing_q, spec)[1]
            sag = loop.AddSystem("sag_offset", SagCompensator(grid, table, support))
            loop.builder.Connect(loop.signals["equilibrium"], sag.GetInputPort("equilibrium"))
            if support is not None:
                loop.builder.Connect(loop.signals["support_weight_l"],
                                     sag.GetInputPort("support_weight_l"))
        else:
            sag = loop.AddSystem("sag_offset", ConstantVectorSource(SagCompensation(standing_q,
                                                                                   spec)))
        return sag.get_output_port()

    def OffsetAtRest(self, sag) -> np.ndarray:
        """The offset (12, rad) at rest: q0 = 0 and, while walking, half the weight on each
        foot.
        """
        context = sag.CreateDefaultContext()
        if sag.HasInputPort("equilibrium"):
            sag.GetInputPort("equilibrium").FixValue(context, np.zeros(2))
        if sag.HasInputPort("support_weight_l"):
            sag.GetInputPort("support_weight_l").FixValue(context, [0.5])
        return np.array(sag.get_output_port().Eval(context))


__all__ = ["PendulumGravity", "SUPPORTS", "SagCompensation", "SagCompensationExtension",
           "SagCompensationParams", "SagCompensationTable", "SagCompensator", "SagOffset",
           "SagTableSpec", "SagTableSpecOf", "SlopePosture", "SupportSagTables"]
