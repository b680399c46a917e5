"""The robot's own sensors, computed from the simulated plant, plus ground truth for evaluation.

One block, :data:`ComanSensors`, turns the plant's outputs into exactly what the Fig. 7 blocks take
(DESIGN.md §3): IMU roll/pitch/yaw and angular velocity of the waist, joint encoders, both foot
F/T sensors — the reaction wrench of the weld between each ankle link and its sole plate at the
sensor frame ``l_ft``/``r_ft`` (a real measurement, not a sum of contact forces) — the COP and
normal force in each sole frame, the wrenches and sensor positions expressed in Σ_B, and the foot
orientations in the waist frame. Σ_B is computed from the kinematics as the robot does: origin at
the midpoint of the sole-frame origins (the ankles' projections on the sole plane), z along the
mean sole normal, x along the mean forward direction of the feet.

Ground-truth outputs (``true_*``) are for evaluation only; no controller block may read them.
"""

import numpy as np
from pydrake.autodiffutils import AutoDiffXd
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform_, RollPitchYaw_, RotationMatrix_
from pydrake.multibody.math import SpatialForce_, SpatialVelocity_
from pydrake.systems.framework import LeafSystem_, ValueProducer
from pydrake.systems.scalar_conversion import TemplateSystem

from coman_drake.model import ANKLE_TO_FT_M, ANKLE_TO_SOLE_M, LEG_JOINT_NAMES

SENSOR_TO_SOLE_M = ANKLE_TO_SOLE_M - ANKLE_TO_FT_M  # 0.025 m (coman_facts.md §1, §4)
#: Below this normal force (N) the COP is reported as [0, 0] (undefined).
COP_FORCE_MIN_N = 1.0

#: (name, size) of every output, in the order of the internal tick vector.
SENSOR_OUTPUTS = (
    ("imu_rpy", 3), ("imu_angular_velocity", 3), ("joint_state", 24),
    ("foot_orientation_l", 4), ("foot_orientation_r", 4),
    ("cop_l", 2), ("cop_r", 2), ("force_z_l", 1), ("force_z_r", 1),
    ("wrench_l", 6), ("wrench_r", 6), ("sensor_position_l", 3), ("sensor_position_r", 3),
    ("support_pose_in_waist", 7), ("com_B", 3),
    ("true_platform_angles", 2), ("true_com_W", 3), ("true_com_B", 3), ("true_torso_tilt", 1),
    ("true_sole_pose_l_W", 7), ("true_sole_pose_r_W", 7), ("true_foot_tilt", 2),
    ("true_platform_pose_W", 7),
)
#: Outputs expressed in Σ_B (they depend on how Σ_B is oriented, see ``support_from_estimate``).
SUPPORT_OUTPUTS = ("sensor_position_l", "sensor_position_r", "support_pose_in_waist", "com_B")
#: Outputs computed from the sampled F/T state (the rest come from the current kinematics).
FORCE_OUTPUTS = ("cop_l", "cop_r", "force_z_l", "force_z_r", "wrench_l", "wrench_r")
#: Ground-truth outputs, computed in their own cache entry (only when someone reads them).
TRUTH_OUTPUTS = ("true_platform_angles", "true_com_W", "true_com_B", "true_torso_tilt",
                 "true_sole_pose_l_W", "true_sole_pose_r_W", "true_foot_tilt",
                 "true_platform_pose_W")


class _PlantIndices:
    """What the sensor block needs to know about the plant (computed once, scalar-independent)."""

    def __init__(self, plant, robot_instance, platform_instance):
        self.waist = int(plant.GetBodyByName("waist", robot_instance).index())
        self.plate_l = int(plant.GetBodyByName("l_foot_plate", robot_instance).index())
        self.plate_r = int(plant.GetBodyByName("r_foot_plate", robot_instance).index())
        self.weld_l = int(plant.GetJointByName("l_ft_weld", robot_instance).index())
        self.weld_r = int(plant.GetJointByName("r_ft_weld", robot_instance).index())
        self.platform_plate = int(plant.GetBodyByName("platform_plate", platform_instance).index())
        joints = [plant.GetJointByName(n, robot_instance) for n in LEG_JOINT_NAMES]
        self.q_idx = np.array([j.position_start() for j in joints])
        self.v_idx = np.array([j.velocity_start() for j in joints]) + plant.num_positions()
        self.platform_q_idx = np.array([plant.GetJointByName(n, platform_instance).position_start()
                                        for n in ("platform_roll", "platform_pitch")])
        bodies = plant.GetBodyIndices(robot_instance)
        self.bodies = np.array([int(b) for b in bodies])
        self.masses = np.array([plant.get_body(b).default_mass() for b in bodies])
        self.coms = np.array([plant.get_body(b).default_com() for b in bodies])
        self.total_mass = float(self.masses.sum())


class _RobotKinematics:
    """A robot-only plant and context for the float sensor path (the platform pivots at the
    world origin, so robot poses in this plant equal those in the full plant).
    """

    def __init__(self):
        from coman_drake.model import MakeComanPlant
        self.plant = MakeComanPlant()
        self.context = self.plant.CreateDefaultContext()
        self.waist = self.plant.GetBodyByName("waist")
        self.plates = [self.plant.GetBodyByName("l_foot_plate"),
                       self.plant.GetBodyByName("r_foot_plate")]


def _rot(X):
    return X.rotation().matrix()


def _quat(R_matrix, T):
    """Quaternion [w, x, y, z] (w >= 0) of a rotation matrix."""
    if T is float:
        R = R_matrix
        tr = R[0, 0] + R[1, 1] + R[2, 2]
        if tr > 0.0:
            s = 2.0 * np.sqrt(tr + 1.0)
            return np.array([0.25 * s, (R[2, 1] - R[1, 2]) / s, (R[0, 2] - R[2, 0]) / s,
                             (R[1, 0] - R[0, 1]) / s])
    q = RotationMatrix_[T](R_matrix).ToQuaternion()
    return np.array([q.w(), q.x(), q.y(), q.z()])


def _cross(a, b):
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2],
                     a[0] * b[1] - a[1] * b[0]])


def _normalize(v):
    return v / np.sqrt(v @ v)


@TemplateSystem.define("ComanSensors_")
def ComanSensors_(T):
    """Scalar-templated ComanSensors (see :data:`ComanSensors`)."""

    class Impl(LeafSystem_[T]):
        """IMU, joint encoders, foot F/T sensors and COP of the simulated COMAN; ground truth.

        Inputs (from the MultibodyPlant): ``plant_state`` (full plant state vector),
        ``body_poses`` and ``body_spatial_velocities`` (abstract, per body, in W),
        ``reaction_forces`` (abstract, per joint).

        Outputs (angles rad, lengths m, forces N, torques N·m; wrenches [τx, τy, τz, fx, fy, fz]):
            ``imu_rpy`` (3): waist roll, pitch, yaw in W (the IMU's axes are the waist's).
            ``imu_angular_velocity`` (3): waist angular velocity in the waist frame (rad/s).
            ``joint_state`` (24): encoder angles then velocities of the 12 leg joints (actuator
                order).
            ``foot_orientation_l``/``_r`` (4): sole frame in the waist frame, quaternion [w,x,y,z].
            ``cop_l``/``_r`` (2): COP in the sole frame from the F/T wrench ([0, 0] when the
                normal force is below COP_FORCE_MIN_N).
            ``force_z_l``/``_r`` (1): normal force in the sole frame, positive when loaded.
            ``wrench_l``/``_r`` (6): wrench the ground exerts on the robot through each foot,
                measured at the F/T sensor, about the sensor origin, expressed in Σ_B.
            ``sensor_position_l``/``_r`` (3): F/T sensor origins in Σ_B.
            ``support_pose_in_waist`` (7): Σ_B in the waist frame [qw, qx, qy, qz, x, y, z].
            ``com_B`` (3): the COM in Σ_B from the kinematics (IMU and link-side encoders).
            ``true_platform_angles`` (2): platform roll and pitch joint angles.
            ``true_com_W`` (3), ``true_com_B`` (3): the robot's COM in W and in Σ_B.
            ``true_torso_tilt`` (1): angle between the waist z axis and the world vertical.
            ``true_sole_pose_l_W``/``_r_W`` (7): sole frames in W.
            ``true_foot_tilt`` (2): angle between each sole normal and the plate normal.
            ``true_platform_pose_W`` (7): platform top frame in W.
        """

        def _construct(self, plant, robot_instance, platform_instance, period_s=0.001,
                       support_from_estimate=False, converter=None):
            LeafSystem_[T].__init__(self, converter)
            self._plant_args = (plant, robot_instance, platform_instance, period_s,
                                support_from_estimate)
            self._support_from_estimate = support_from_estimate
            self._ix = _PlantIndices(plant, robot_instance, platform_instance)
            if T is float:
                self._fast = _RobotKinematics()
            nx = plant.num_multibody_states()
            self._state = self.DeclareVectorInputPort("plant_state", nx)
            self._poses = self.DeclareAbstractInputPort(
                "body_poses", AbstractValue.Make([RigidTransform_[T]()]))
            self._velocities = self.DeclareAbstractInputPort(
                "body_spatial_velocities", AbstractValue.Make([SpatialVelocity_[T]()]))
            self._reactions = self.DeclareAbstractInputPort(
                "reaction_forces", AbstractValue.Make([SpatialForce_[T]()]))
            # The F/T sensors are sampled once per control tick: the state holds both sensor
            # wrenches [τ, f] in their own frames, as measured over the last plant step.
            self._ft = self.DeclareDiscreteState(12)
            self.DeclarePeriodicDiscreteUpdateEvent(period_s, 0.0, self._sample_ft)
            self.DeclareInitializationDiscreteUpdateEvent(self._sample_ft)
            kin_tickets = {self.input_port_ticket(p.get_index())
                           for p in (self._state, self._poses, self._velocities)}
            self._kin = self.DeclareCacheEntry(
                "kinematics", ValueProducer(allocate=lambda: AbstractValue.Make(dict()),
                                            calc=self._calc_kinematics),
                prerequisites_of_calc=kin_tickets)
            support_tickets = {self._kin.ticket()}
            if support_from_estimate:
                # Σ_B tilted as the estimated terrain (TerrainEstimator.terrain_inclination).
                self._inclination = self.DeclareVectorInputPort("support_inclination", 2)
                support_tickets.add(self.input_port_ticket(self._inclination.get_index()))
            self._support = self.DeclareCacheEntry(
                "support", ValueProducer(allocate=lambda: AbstractValue.Make(dict()),
                                         calc=self._calc_support),
                prerequisites_of_calc=support_tickets)
            dtype = float if T is float else object
            self._sole_forces = self.DeclareCacheEntry(
                "sole_forces", ValueProducer(
                    allocate=lambda: AbstractValue.Make(np.zeros(6, dtype=dtype)),
                    calc=self._calc_sole_forces),
                prerequisites_of_calc={self.xd_ticket()})
            self._wrenches = self.DeclareCacheEntry(
                "wrenches", ValueProducer(
                    allocate=lambda: AbstractValue.Make(np.zeros(12, dtype=dtype)),
                    calc=self._calc_wrenches),
                prerequisites_of_calc={self._support.ticket(), self._kin.ticket(),
                                       self.xd_ticket()})
            self._truth = self.DeclareCacheEntry(
                "truth", ValueProducer(
                    allocate=lambda: AbstractValue.Make(np.zeros(1, dtype=dtype)),
                    calc=self._calc_truth),
                prerequisites_of_calc={self._support.ticket()})
            start_k, start_f, start_t, start_s, start_w = 0, 0, 0, 0, 0
            for name, n in SENSOR_OUTPUTS:
                if name in SUPPORT_OUTPUTS:
                    calc, ticket = self._make_calc(self._support, start_s, n, "vector"), \
                        self._support.ticket()
                    start_s += n
                elif name in TRUTH_OUTPUTS:
                    calc, ticket = self._make_calc(self._truth, start_t, n, None), \
                        self._truth.ticket()
                    start_t += n
                elif name in ("wrench_l", "wrench_r"):
                    calc, ticket = self._make_calc(self._wrenches, start_w, n, None), \
                        self._wrenches.ticket()
                    start_w += n
                elif name in FORCE_OUTPUTS:
                    calc, ticket = self._make_calc(self._sole_forces, start_f, n, None), \
                        self._sole_forces.ticket()
                    start_f += n
                else:
                    calc, ticket = self._make_calc(self._kin, start_k, n, "vector"), \
                        self._kin.ticket()
                    start_k += n
                self.DeclareVectorOutputPort(name, n, calc, prerequisites_of_calc={ticket})

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, *other._plant_args, converter=converter)

        def _make_calc(self, cache, a, n, key):
            b = a + n
            if key is None:
                def calc(context, output):
                    output.SetFromVector(cache.Eval(context)[a:b])
            else:
                def calc(context, output):
                    output.SetFromVector(cache.Eval(context)[key][a:b])
            return calc

        def _sample_ft(self, context, discrete_state):
            ix = self._ix
            reactions = self._reactions.Eval(context)
            values = []
            for weld in (ix.weld_l, ix.weld_r):
                F = reactions[weld]  # on the sole plate (child) from the ankle link, at *_ft
                values.append(-F.rotational())  # the plate pushes on the robot: −F
                values.append(-F.translational())
            discrete_state.get_mutable_vector(self._ft).SetFromVector(np.concatenate(values))

        def _calc_kinematics(self, context, value):
            if T is float:
                return self._calc_kinematics_fast(context, value)
            ix = self._ix
            x = np.array(self._state.Eval(context), copy=True).reshape(-1)
            poses = self._poses.Eval(context)
            vels = self._velocities.Eval(context)
            X_WWaist = poses[ix.waist]
            R_WWaist = _rot(X_WWaist)
            rpy = RollPitchYaw_[T](RotationMatrix_[T](R_WWaist)).vector()
            w_Waist = R_WWaist.T @ vels[ix.waist].rotational()
            joint_state = np.concatenate([x[ix.q_idx], x[ix.v_idx]])
            out = [rpy, w_Waist, joint_state]
            # Feet: the plate body frame is the F/T sensor frame; the sole frame is 0.025 m below.
            R_ft, p_ft, p_sole = [], [], []
            for plate in (ix.plate_l, ix.plate_r):
                X = poses[plate]
                R = _rot(X)
                R_ft.append(R)
                p_ft.append(X.translation())
                p_sole.append(X.translation() - SENSOR_TO_SOLE_M * R[:, 2])
            for R in R_ft:
                out.append(_quat(R_WWaist.T @ R, T))
            # COM from the kinematics (IMU + link-side encoders; exact in simulation).
            com = np.zeros(3) * x[0]
            for b, m, c in zip(ix.bodies, ix.masses, ix.coms):
                Xb = poses[b]
                com = com + m * (Xb.translation() + _rot(Xb) @ c)
            com = com / ix.total_mass
            value.set_value({"vector": np.concatenate(out), "R_ft": R_ft, "p_ft": p_ft,
                             "R_WWaist": R_WWaist, "p_WWaist": X_WWaist.translation(),
                             "p_sole": p_sole, "x": x, "com_W": com, "rpy": rpy,
                             "X_WP": poses[ix.platform_plate]})

        def _calc_kinematics_fast(self, context, value):
            """The same quantities for T = float from a robot-only plant (C++ kinematics, no
            per-body Python objects): the robot's positions and velocities from the state.
            """
            ix, fk = self._ix, self._fast
            x = np.array(self._state.Eval(context), copy=True).reshape(-1)
            full = self._plant_args[0]
            nq = full.num_positions()
            q_robot = full.GetPositionsFromArray(self._plant_args[1], x[:nq])
            v_robot = full.GetVelocitiesFromArray(self._plant_args[1], x[nq:])
            fk.plant.SetPositions(fk.context, q_robot)
            X_WWaist = fk.plant.EvalBodyPoseInWorld(fk.context, fk.waist)
            R_WWaist = X_WWaist.rotation().matrix()
            rpy = RollPitchYaw_[T](RotationMatrix_[T](R_WWaist)).vector()
            w_Waist = R_WWaist.T @ v_robot[:3]  # floating base: ω_WB in W first
            out = [rpy, w_Waist, np.concatenate([x[ix.q_idx], x[ix.v_idx]])]
            R_ft, p_ft, p_sole = [], [], []
            for plate in fk.plates:
                X = fk.plant.EvalBodyPoseInWorld(fk.context, plate)
                R = X.rotation().matrix()
                p = X.translation()
                R_ft.append(R)
                p_ft.append(p)
                p_sole.append(p - SENSOR_TO_SOLE_M * R[:, 2])
            for R in R_ft:
                out.append(_quat(R_WWaist.T @ R, T))
            com = fk.plant.CalcCenterOfMassPositionInWorld(fk.context)
            roll, pitch = x[ix.platform_q_idx]
            X_WP = RigidTransform_[T](RotationMatrix_[T].MakeXRotation(roll)
                                      @ RotationMatrix_[T].MakeYRotation(pitch))
            value.set_value({"vector": np.concatenate(out), "R_ft": R_ft, "p_ft": p_ft,
                             "R_WWaist": R_WWaist, "p_WWaist": X_WWaist.translation(),
                             "p_sole": p_sole, "x": x, "com_W": com, "rpy": rpy, "X_WP": X_WP})

        def _calc_support(self, context, value):
            """Σ_B: origin at the midpoint of the sole origins; z along the mean sole normal, or
            (support_from_estimate) along the estimated terrain normal; x along the feet.
            """
            kin = self._kin.Eval(context)
            R_ft, p_ft, p_sole = kin["R_ft"], kin["p_ft"], kin["p_sole"]
            R_WWaist, com = kin["R_WWaist"], kin["com_W"]
            if self._support_from_estimate:
                a = np.array(self._inclination.Eval(context), copy=True).reshape(-1)
                # Normal of the estimated terrain in the yaw-free IMU frame (eq. 16 inverted):
                # k_x/k_z = tan α_y, k_y/k_z = −tan α_x; then rotated by the waist yaw into W.
                k = _normalize(np.array([np.tan(a[1]), -np.tan(a[0]), 1.0 + 0.0 * a[0]]))
                yaw = kin["rpy"][2]
                cy, sy = np.cos(yaw), np.sin(yaw)
                z_B = np.array([cy * k[0] - sy * k[1], sy * k[0] + cy * k[1], k[2]])
            else:
                z_B = _normalize(R_ft[0][:, 2] + R_ft[1][:, 2])
            x_m = R_ft[0][:, 0] + R_ft[1][:, 0]
            x_B = _normalize(x_m - z_B * (z_B @ x_m))
            y_B = _cross(z_B, x_B)
            R_WB = np.array([x_B, y_B, z_B]).T
            p_WB = 0.5 * (p_sole[0] + p_sole[1])
            out = [R_WB.T @ (p_ft[k] - p_WB) for k in range(2)]
            R_WaistB = R_WWaist.T @ R_WB
            p_WaistB = R_WWaist.T @ (p_WB - kin["p_WWaist"])
            out.append(np.concatenate([_quat(R_WaistB, T), p_WaistB]))
            out.append(R_WB.T @ (com - p_WB))
            value.set_value({"vector": np.concatenate(out), "R_WB": R_WB, "p_WB": p_WB})

        def _calc_truth(self, context, value):
            ix = self._ix
            kin = self._kin.Eval(context)
            support = self._support.Eval(context)
            x, R_WB, p_WB = kin["x"], support["R_WB"], support["p_WB"]
            R_WWaist, R_ft, p_sole = kin["R_WWaist"], kin["R_ft"], kin["p_sole"]
            out = []
            out.append(x[ix.platform_q_idx])
            com = kin["com_W"]
            out.append(com)
            out.append(R_WB.T @ (com - p_WB))
            cos_tilt = min(1.0, max(-1.0, R_WWaist[2, 2])) if T is float else R_WWaist[2, 2]
            out.append(np.array([np.arccos(cos_tilt)]))
            for k in range(2):
                out.append(np.concatenate([_quat(R_ft[k], T), p_sole[k]]))
            X_P = kin["X_WP"]
            n_P = _rot(X_P)[:, 2]
            tilts = []
            for R in R_ft:
                c = R[:, 2] @ n_P
                c = min(1.0, max(-1.0, c)) if T is float else c
                tilts.append(np.arccos(c))
            out.append(np.array(tilts))
            out.append(np.concatenate([_quat(_rot(X_P), T), X_P.translation()]))
            value.set_value(np.concatenate(out))

        def _calc_sole_forces(self, context, value):
            ft = context.get_discrete_state(self._ft).CopyToVector()
            cops, fzs = [], []
            d = SENSOR_TO_SOLE_M
            for k in range(2):
                tau, f = ft[6 * k:6 * k + 3], ft[6 * k + 3:6 * k + 6]
                fz = f[2]
                fz_v = fz.value() if isinstance(fz, AutoDiffXd) else fz
                if fz_v > COP_FORCE_MIN_N:
                    # Ground force at the sole point (x, y, −d) of the sensor frame: τ = p × f.
                    cop = np.array([(-tau[1] - d * f[0]) / fz, (tau[0] - d * f[1]) / fz])
                else:
                    cop = np.zeros(2) * fz  # undefined: reported as [0, 0]
                cops.append(cop)
                fzs.append(np.array([fz]))
            value.set_value(np.concatenate(cops + fzs))

        def _calc_wrenches(self, context, value):
            ft = context.get_discrete_state(self._ft).CopyToVector()
            R_WB, R_ft = self._support.Eval(context)["R_WB"], self._kin.Eval(context)["R_ft"]
            wrenches_B = []
            for k in range(2):
                R_B_ft = R_WB.T @ R_ft[k]
                wrenches_B.append(np.concatenate([R_B_ft @ ft[6 * k:6 * k + 3],
                                                  R_B_ft @ ft[6 * k + 3:6 * k + 6]]))
            value.set_value(np.concatenate(wrenches_B))

    return Impl


#: Float instantiation: ``ComanSensors(plant, robot_instance, platform_instance)``.
ComanSensors = ComanSensors_[None]

__all__ = ["COP_FORCE_MIN_N", "ComanSensors", "ComanSensors_", "SENSOR_OUTPUTS",
           "SENSOR_TO_SOLE_M"]
