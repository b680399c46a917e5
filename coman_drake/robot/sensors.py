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

import math

import numpy as np
from pydrake.autodiffutils import AutoDiffXd
from pydrake.common.eigen_geometry import Quaternion
from pydrake.common.value import AbstractValue
from pydrake.math import (
    RigidTransform_,
    RollPitchYaw,
    RollPitchYaw_,
    RotationMatrix,
    RotationMatrix_,
)
from pydrake.multibody.math import SpatialForce_, SpatialVelocity_
from pydrake.systems.framework import LeafSystem_, ValueProducer
from pydrake.systems.scalar_conversion import TemplateSystem

from coman_drake._internal import rows as _rows
from coman_drake.robot import _sensor_float
from coman_drake.robot._sensor_float import COP_FORCE_MIN_N, SENSOR_TO_SOLE_M
from coman_drake.robot._sensor_kinematics import (
    _cross,
    _normalize,
    _PlantIndices,
    _quat,
    _quat_float,
    _RobotKinematics,
    _rot,
)
from coman_drake.robot.sensor_faults import MAX_DELAY_TICKS, RAW_SIZE, RAW_SLICES
from coman_drake.robot.sensor_ports import (  # noqa: F401 (the sensors' port tables, re-exported)
    _ON_DEMAND_OUTPUTS,
    FORCE_OUTPUTS,
    SENSOR_GROUPS,
    SENSOR_OUTPUTS,
    SUPPORT_OUTPUTS,
    TRUTH_OUTPUTS,
    _Group,
)


@TemplateSystem.define("ComanSensors_")
def ComanSensors_(T):
    """Scalar-templated ComanSensors (see :data:`ComanSensors`)."""

    class Impl(LeafSystem_[T]):
        """IMU, joint encoders, foot F/T sensors and COP of the simulated COMAN; ground truth.

        Inputs (from the MultibodyPlant): ``plant_state`` (full plant state vector),
        ``body_poses`` and ``body_spatial_velocities`` (abstract, per body, in W),
        ``reaction_forces`` (abstract, per joint).

        Outputs (angles rad, lengths m, forces N, torques N·m; wrenches [τx, τy, τz, fx, fy, fz]):
            ``imu_rpy`` (3): waist roll, pitch, yaw in W (the IMU's axes are the waist's). With
                ``imu_latency`` (realistic sensing only; a strategy, the IMU latency
                compensation of ``coman_drake.extensions``): the IMU's reading, n ticks old,
                brought up to date by leg odometry from each foot's orientation in the waist
                frame now and n ticks ago, and every kinematic output derived from that
                attitude.
            ``imu_angular_velocity`` (3): waist angular velocity in the waist frame (rad/s).
            ``joint_state`` (24): encoder angles then velocities of the 12 leg joints (actuator
                order).
            ``foot_orientation_l``/``_r`` (4): sole frame in the waist frame, quaternion [w,x,y,z].
            ``sole_position_l``/``_r`` (3): sole frame origin in the waist frame, m (the same
                kinematics as the orientation).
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
            ``group_kin``, ``group_support``, ``group_forces``, ``group_wrenches``,
                ``group_truth``: the outputs computed together, stacked in the order of
                ``SENSOR_GROUPS`` (the same values as the single ports). The closed loop reads
                these through C++ Demultiplexers (``ComanOnPlatformParts.sensor``), so a tick
                calls into Python once per group instead of once per output.

        Caches (AutoDiffXd): ``kinematics`` (from the plant state), ``support`` (Σ_B, from the
        kinematics and, with ``support_from_estimate``, the estimated inclination),
        ``sole_forces`` (COP and normal forces, from the sampled F/T state), ``wrenches`` (F/T
        wrenches in Σ_B) and ``truth``. For T = float, fewer entries to evaluate per tick:
        ``measurements`` holds the kinematics and the COP/normal forces (plant state and F/T
        state change together, once per tick, so nothing is computed more often) and also Σ_B
        and the wrenches unless ``support_from_estimate``, where those stay in ``support`` (they
        depend on the estimator, which reads the COP: one entry would be an algebraic loop).
        Each output port copies its slice of an entry; for T = float ``imu_angular_velocity``
        and ``support_pose_in_waist`` (read by no controller block) are computed by their ports,
        only when read.
        """

        def _construct(self, plant, robot_instance, platform_instance, period_s=0.001,
                       support_from_estimate=False, measured_raw=False, imu_latency=None,
                       converter=None):
            LeafSystem_[T].__init__(self, converter)
            self._plant_args = (plant, robot_instance, platform_instance, period_s,
                                support_from_estimate, measured_raw, imu_latency)
            self._support_from_estimate = support_from_estimate
            if measured_raw and T is not float:
                raise ValueError(
                    "ComanSensors(measured_raw=True) is float-only: the sensor faults block is "
                    "left out of the diagram that is linearised (build it with sensing: ideal)")
            self._measured = bool(measured_raw)
            if imu_latency is not None and not self._measured:
                raise ValueError("ComanSensors(imu_latency=...) needs measured_raw=True (the "
                                 "latency is the raw IMU channel's)")
            self._imu_latency = imu_latency
            self._latency = 0 if imu_latency is None else int(imu_latency.ticks)
            if not 0 <= self._latency <= MAX_DELAY_TICKS:
                raise ValueError(f"ComanSensors: imu_latency.ticks = {self._latency}: accepted "
                                 f"an integer in [0, {MAX_DELAY_TICKS}]")
            self._ix = _PlantIndices(plant, robot_instance, platform_instance)
            if T is float:
                self._fast = _RobotKinematics(plant, robot_instance, self._ix)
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
            if self._latency:
                # The IMU latency compensation's history: each foot's orientation in the waist
                # frame from the encoders (rows of R_WaistFt, 9 per foot), newest first.
                self._history = self.DeclareDiscreteState(18 * self._latency)
                self.DeclarePeriodicDiscreteUpdateEvent(period_s, 0.0, self._shift_history)
                self.DeclareInitializationDiscreteUpdateEvent(self._fill_history)
            kin_tickets = {self.input_port_ticket(p.get_index())
                           for p in (self._state, self._poses, self._velocities)}
            if support_from_estimate:
                # Σ_B tilted as the estimated terrain (TerrainEstimator.terrain_inclination).
                self._inclination = self.DeclareVectorInputPort("support_inclination", 2)
            if self._measured:
                # Realistic sensing (robot/sensor_faults.py): the ideal raw measurements go out,
                # the corrupted ones come back, and the controller's outputs derive from those.
                self._raw = self.DeclareVectorInputPort("raw_measured", RAW_SIZE)
                self.DeclareVectorOutputPort("raw_truth", RAW_SIZE, self._calc_raw_truth,
                                             prerequisites_of_calc=kin_tickets
                                             | {self.xd_ticket()})
            dtype = float if T is float else object
            if T is float:
                # Kinematics and the COP/normal forces: from the plant state and the F/T state.
                measured_tickets = {self.input_port_ticket(self._raw.get_index())} \
                    if self._measured else set()
                merged = self.DeclareCacheEntry(
                    "measurements", ValueProducer(allocate=lambda: AbstractValue.Make(dict()),
                                                  calc=self._calc_measurements),
                    prerequisites_of_calc=kin_tickets | {self.xd_ticket()} | measured_tickets)
                self._kin = self._sole_forces = merged
                if support_from_estimate:  # Σ_B and the wrenches also need the estimate
                    self._support = self._wrenches = self.DeclareCacheEntry(
                        "support", ValueProducer(allocate=lambda: AbstractValue.Make(dict()),
                                                 calc=self._calc_support),
                        prerequisites_of_calc={merged.ticket(), self.input_port_ticket(
                            self._inclination.get_index())})
                else:
                    self._support = self._wrenches = merged
                # (entry, key of the entry's dict or None for a plain vector) per output group
                layout = {"kin": (merged, "vector"), "support": (self._support, "support_vector"),
                          "forces": (merged, "forces"), "wrenches": (self._wrenches, "wrenches")}
            else:
                self._kin = self.DeclareCacheEntry(
                    "kinematics", ValueProducer(allocate=lambda: AbstractValue.Make(dict()),
                                                calc=self._calc_kinematics),
                    prerequisites_of_calc=kin_tickets)
                support_tickets = {self._kin.ticket()}
                if support_from_estimate:
                    support_tickets.add(self.input_port_ticket(self._inclination.get_index()))
                self._support = self.DeclareCacheEntry(
                    "support", ValueProducer(allocate=lambda: AbstractValue.Make(dict()),
                                             calc=self._calc_support),
                    prerequisites_of_calc=support_tickets)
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
                layout = {"kin": (self._kin, "vector"),
                          "support": (self._support, "support_vector"),
                          "forces": (self._sole_forces, None),
                          "wrenches": (self._wrenches, None)}
            truth_tickets = {self._support.ticket()}
            if self._measured:  # the truth from the true state (the support only for Σ_B's z)
                truth_tickets |= kin_tickets
            self._truth = self.DeclareCacheEntry(
                "truth", ValueProducer(
                    allocate=lambda: AbstractValue.Make(np.zeros(1, dtype=dtype)),
                    calc=self._calc_truth),
                prerequisites_of_calc=truth_tickets)
            layout["truth"] = (self._truth, None)
            start = dict.fromkeys(layout, 0)
            slices = {}  # output name -> its [a, b) in its group's entry vector
            for name, n in SENSOR_OUTPUTS:
                group = _Group(name)
                cache, key = layout[group]
                if T is float and name in _ON_DEMAND_OUTPUTS:
                    # Not in the entry's vector: computed by the port itself, only when read.
                    calc = getattr(self, "_calc_" + name)
                else:
                    calc = self._make_calc(cache, start[group], n, key)
                    slices[name] = (start[group], start[group] + n)
                    start[group] += n
                self.DeclareVectorOutputPort(name, n, calc,
                                             prerequisites_of_calc={cache.ticket()})
            for group, members in SENSOR_GROUPS.items():
                cache, key = layout[group]
                parts = [slices[name] for name, _ in members]
                self.DeclareVectorOutputPort(
                    f"group_{group}", sum(n for _, n in members),
                    self._make_group_calc(cache, key, parts),
                    prerequisites_of_calc={cache.ticket()})

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, *other._plant_args, converter=converter)

        def state_names(self) -> tuple:
            """Names of the discrete state entries: both F/T wrenches [τ (N·m), f (N)] in their
            sensor frames, as sampled on the last tick.
            """
            names = [f"ft_{side}_{c}" for side in "lr" for c in ("tx", "ty", "tz", "fx", "fy", "fz")]
            for k in range(self._latency):  # the IMU latency compensation's history
                names += [f"R_waist_ft_{side}_{k + 1}_{i}{j}" for side in "lr" for i in range(3)
                          for j in range(3)]
            return tuple(names)

        def _make_calc(self, cache, a, n, key):
            b = a + n
            if key is None:
                def calc(context, output):
                    output.SetFromVector(cache.Eval(context)[a:b])
            else:
                def calc(context, output):
                    output.SetFromVector(cache.Eval(context)[key][a:b])
            return calc

        def _make_group_calc(self, cache, key, parts):
            contiguous = all(parts[i][1] == parts[i + 1][0] for i in range(len(parts) - 1))
            a, b = parts[0][0], parts[-1][1]

            def vector(context):
                value = cache.Eval(context)
                return value if key is None else value[key]
            if contiguous:  # the float layout: one slice
                def calc(context, output):
                    output.SetFromVector(vector(context)[a:b])
            else:  # AutoDiffXd: the on-demand outputs sit between the members
                def calc(context, output):
                    v = vector(context)
                    output.SetFromVector(np.concatenate([v[i:j] for i, j in parts]))
            return calc

        def _feet_in_waist(self, context):
            """Rows of R_WaistFt for both feet (18), from the measured encoders."""
            return np.array(self._kin.Eval(context)["R_WaistFt"]).reshape(-1)

        def _shift_history(self, context, discrete_state):
            """Once per tick: this tick's foot orientations enter the history (newest first)."""
            history = context.get_discrete_state(self._history).get_value()
            new = np.concatenate([self._feet_in_waist(context), history[:-18]])
            discrete_state.set_value(self._history, np.where(np.isfinite(new), new, history))

        def _fill_history(self, context, discrete_state):
            feet = self._feet_in_waist(context)
            discrete_state.set_value(self._history, np.tile(
                np.where(np.isfinite(feet), feet, np.eye(3).reshape(-1).tolist() * 2),
                self._latency))

        def _sample_ft(self, context, discrete_state):
            ix = self._ix
            reactions = self._reactions.Eval(context)
            # On each sole plate (child) from the ankle link, at *_ft; the plate pushes on the
            # robot with −F. A SpatialForce's coefficients are [τ, f], the layout of the state.
            F_l, F_r = reactions[ix.weld_l], reactions[ix.weld_r]
            discrete_state.set_value(self._ft, -np.concatenate([F_l.get_coeffs(),
                                                                 F_r.get_coeffs()]))

        # ---- scalar-generic path (AutoDiffXd; the float path below gives the same values) -----
        # (For T = float only ``_calc_support``, with ``support_from_estimate``, and
        # ``_calc_truth`` are used, and they dispatch to the float functions.)
        def _calc_kinematics(self, context, value):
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
            for p in p_sole:
                out.append(R_WWaist.T @ (p - X_WWaist.translation()))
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

        def _support_z(self, context, kin):
            """Σ_B's z axis in W: the estimated terrain normal (support_from_estimate) or the
            mean sole normal.
            """
            if self._support_from_estimate:
                a = np.array(self._inclination.Eval(context), copy=True).reshape(-1)
                # Normal of the estimated terrain in the yaw-free IMU frame (eq. 16 inverted):
                # k_x/k_z = tan α_y, k_y/k_z = −tan α_x; then rotated by the waist yaw into W.
                k = _normalize(np.array([np.tan(a[1]), -np.tan(a[0]), 1.0 + 0.0 * a[0]]))
                yaw = kin["rpy"][2]
                cy, sy = np.cos(yaw), np.sin(yaw)
                return np.array([cy * k[0] - sy * k[1], sy * k[0] + cy * k[1], k[2]])
            R_ft = kin["R_ft"]
            return _normalize(R_ft[0][:, 2] + R_ft[1][:, 2])

        def _calc_support(self, context, value):
            """Σ_B: origin at the midpoint of the sole origins; z along the mean sole normal, or
            (support_from_estimate) along the estimated terrain normal; x along the feet.
            """
            kin = self._kin.Eval(context)
            if T is float:  # with support_from_estimate: Σ_B and the wrenches
                support = self._support_float(context, kin)
                support["wrenches"] = _sensor_float.WrenchesInSupport(kin["ft"], support["R_BW"],
                                                           kin["M_WFt"])
                value.set_value(support)
                return
            R_ft, p_ft, p_sole = kin["R_ft"], kin["p_ft"], kin["p_sole"]
            R_WWaist, com = kin["R_WWaist"], kin["com_W"]
            z_B = self._support_z(context, kin)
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
            value.set_value({"support_vector": np.concatenate(out), "R_WB": R_WB, "p_WB": p_WB})

        def _calc_truth(self, context, value):
            ix = self._ix
            if self._measured:  # the truth: the same functions on the true kinematics
                kin = self._kinematics_float(context)
                value.set_value(_sensor_float.Truth(kin, self._support_float(context, kin),
                                                     self._ix.platform_q_idx))
                return
            kin = self._kin.Eval(context)
            support = self._support.Eval(context)
            if T is float:
                value.set_value(_sensor_float.Truth(kin, support, self._ix.platform_q_idx))
                return
            x, R_WB, p_WB = kin["x"], support["R_WB"], support["p_WB"]
            R_WWaist, R_ft, p_sole = kin["R_WWaist"], kin["R_ft"], kin["p_sole"]
            out = []
            out.append(x[ix.platform_q_idx])
            com = kin["com_W"]
            out.append(com)
            out.append(R_WB.T @ (com - p_WB))
            out.append(np.array([np.arccos(R_WWaist[2, 2])]))
            for k in range(2):
                out.append(np.concatenate([_quat(R_ft[k], T), p_sole[k]]))
            X_P = kin["X_WP"]
            n_P = _rot(X_P)[:, 2]
            tilts = [np.arccos(R[:, 2] @ n_P) for R in R_ft]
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
            support = self._support.Eval(context)
            R_WB, R_ft = support["R_WB"], self._kin.Eval(context)["R_ft"]
            wrenches_B = []
            for k in range(2):
                R_B_ft = R_WB.T @ R_ft[k]
                wrenches_B.append(np.concatenate([R_B_ft @ ft[6 * k:6 * k + 3],
                                                  R_B_ft @ ft[6 * k + 3:6 * k + 6]]))
            value.set_value(np.concatenate(wrenches_B))

        # ---- float path ------------------------------------------------------------------------
        # The same quantities as above with far fewer Python→C++ calls per tick (this block runs
        # every control tick, and in the closed loop each numpy call runs on cold caches, ~2 µs):
        # a robot-only plant for the kinematics instead of per-body Python objects, each pose
        # taken once as nested lists [R | p] (``GetAsMatrix34().tolist()``) and the 3×3 algebra
        # unrolled on plain floats (``coman_drake._internal.rows``), the outputs nobody reads per tick
        # left to their ports. Values agree with the generic path to round-off (tests/test_sensors.py).

        def _calc_measurements(self, context, value):
            """The "measurements" entry (T = float): kinematics, COP and normal forces and, with
            Σ_B from the soles, Σ_B and the wrenches (else those are the "support" entry's).
            """
            if self._measured:
                raw = self._raw.Eval(context)
                values = self._kinematics_float(context, raw)
                a, b = RAW_SLICES["ft_l"].start, RAW_SLICES["ft_r"].start
                # raw F/T is [f, τ] per foot; the F/T state layout is [τ, f]
                ft = np.concatenate((raw[a + 3:a + 6], raw[a:a + 3],
                                     raw[b + 3:b + 6], raw[b:b + 3])).tolist()
            else:
                values = self._kinematics_float(context)
                ft = context.get_discrete_state(self._ft).CopyToVector().tolist()
            values["ft"] = ft
            values["forces"] = _sensor_float.SoleForces(ft)
            if not self._support_from_estimate:
                values.update(self._support_float(context, values))
                values["wrenches"] = _sensor_float.WrenchesInSupport(ft, values["R_BW"], values["M_WFt"])
            value.set_value(values)

        def _kinematics_float(self, context, raw=None):
            """Kinematics from a robot-only plant (C++ forward kinematics; the platform pivots at
            the world origin, so the robot's poses equal those in the full plant): "vector" is
            [imu_rpy (3), joint_state (24), foot_orientation_l (4), _r (4), sole_position_l (3),
            _r (3)]; "M_WWaist" and
            "M_WFt" (both plates) are poses as 3 rows [R | p].

            With ``raw`` (the measured raw vector, realistic sensing) the waist orientation is
            the IMU's roll, pitch, yaw and the leg angles are the encoders' (the waist position,
            which no sensor measures and no output depends on, stays the plant's). A non-finite
            IMU reading leaves the kinematic outputs computable (they are relative to the feet
            or the waist: the waist is then taken upright); a non-finite encoder angle makes
            every kinematic output NaN (the estimator and the admittance law hold, DESIGN §7).
            """
            fk = self._fast
            x = self._state.Eval(context)  # pydrake returns a fresh copy of a vector input
            M_WWaist, M_WFt, com, rpy, lost = self._PosesFloat(context, x, raw)
            joint_state = x[fk.joint_state] if raw is None else raw[RAW_SLICES["encoders"]]
            values = _sensor_float.KinematicOutputs(M_WWaist, M_WFt, rpy, joint_state, lost)
            values.update({"x": x, "com_W": [math.nan] * 3 if lost else com, "rpy": rpy})
            return values

        def _PosesFloat(self, context, x, raw):
            """(waist and plate poses as rows [R | p], the COM, the IMU's rpy, lost): the
            kinematics of ``_kinematics_float`` from the plant state or the raw measurements,
            with the IMU latency compensation where the block has it.
            """
            fk = self._fast
            q = x[fk.q_robot]
            lost = False
            if raw is not None:
                rpy_measured = raw[RAW_SLICES["imu_rpy"]]
                q_encoders = raw[RAW_SLICES["encoders"]][:12]
                q = np.array(q, copy=True)
                q[:4] = _quaternion_wxyz(rpy_measured)
                lost = not np.all(np.isfinite(q_encoders))
                q[7:19] = np.where(np.isfinite(q_encoders), q_encoders, 0.0) if lost \
                    else q_encoders
            # The compiled kinematics (equal to the plant's to 1e-12): the waist's and the
            # plates' poses as rows [R | p] and the COM. The plate body frame is the F/T sensor
            # frame; the sole frame is 0.025 m below it.
            o = fk.kinematics.Poses(np.ascontiguousarray(q, dtype=float)).tolist()
            M_WWaist, M_plate_l, M_plate_r = (
                [[o[k], o[k + 1], o[k + 2], o[k + 9]], [o[k + 3], o[k + 4], o[k + 5], o[k + 10]],
                 [o[k + 6], o[k + 7], o[k + 8], o[k + 11]]] for k in (3, 15, 27))
            if raw is None:
                rpy = RollPitchYaw(RotationMatrix(np.array(M_WWaist)[:, :3])).vector()
            else:
                rpy = np.array(rpy_measured, copy=True)
            M_WFt = [M_plate_l, M_plate_r]
            com = o[0:3]
            if self._latency and raw is not None and not lost and \
                    np.all(np.isfinite(rpy_measured)):
                history = context.get_discrete_state(self._history).get_value()
                M_WWaist, M_WFt, com = self._imu_latency.Turn(
                    M_WWaist, M_WFt, com, history[18 * (self._latency - 1):],
                    raw[RAW_SLICES["ft_l"].start + 2], raw[RAW_SLICES["ft_r"].start + 2])
                rpy = RollPitchYaw(RotationMatrix(np.array(M_WWaist)[:, :3])).vector()
            if lost:  # no kinematics without every encoder
                M_WFt = [[[math.nan] * 4 for _ in range(3)] for _ in M_WFt]
            return M_WWaist, M_WFt, com, rpy, lost

        def _support_float(self, context, kin):
            """Σ_B on plain floats: "R_BW" (rows: its axes in W), "p_WB", "com_B" and
            "support_vector" = [sensor_position_l (3), sensor_position_r (3), com_B (3)]
            (``support_pose_in_waist`` is its port's).
            """
            z_axis = None  # the mean sole normal
            if self._support_from_estimate:
                a_x, a_y = self._inclination.Eval(context).tolist()
                if not (math.isfinite(a_x) and math.isfinite(a_y)):
                    z_axis = self._support_z(context, kin).tolist()  # numpy's NaN semantics
                else:
                    z_axis = _sensor_float.EstimatedNormal(a_x, a_y, float(kin["rpy"][2]))
            return _sensor_float.SupportFrame(kin, z_axis)

        def _calc_imu_angular_velocity(self, context, output):
            """Output ``imu_angular_velocity`` (T = float, on demand)."""
            if self._measured:
                output.SetFromVector(self._raw.Eval(context)[RAW_SLICES["imu_rate"]])
                return
            kin = self._kin.Eval(context)
            # The waist is the floating base: its velocities start with ω_WB in W.
            omega = kin["x"][self._fast.w_waist].tolist()
            output.SetFromVector(np.array(_rows.TMulVec(kin["M_WWaist"], omega)))

        def _calc_raw_truth(self, context, output):
            """Output ``raw_truth`` (realistic sensing): the ideal raw measurements
            (``sensor_faults.RAW_CHANNELS``): IMU roll, pitch, yaw and rate in the waist frame,
            encoders [q, v], both F/T wrenches [f, τ] in their sensor frames.
            """
            fk = self._fast
            x = self._state.Eval(context)
            q = x[fk.q_robot]
            R_WWaist = RotationMatrix(Quaternion(q[:4] / np.linalg.norm(q[:4])))
            rpy = RollPitchYaw(R_WWaist).vector()
            rate = R_WWaist.inverse().multiply(x[fk.w_waist])
            ft = context.get_discrete_state(self._ft).get_value()
            output.SetFromVector(np.concatenate((rpy, rate, x[fk.joint_state], ft[3:6], ft[0:3],
                                                 ft[9:12], ft[6:9])))

        def _calc_support_pose_in_waist(self, context, output):
            """Output ``support_pose_in_waist`` (T = float, on demand)."""
            kin, support = self._kin.Eval(context), self._support.Eval(context)
            M_WWaist, R_BW = kin["M_WWaist"], support["R_BW"]
            R_WaistB = _rows.TMul(M_WWaist, list(zip(*R_BW)))  # R_WWaistᵀ R_WB
            p = [a - M_WWaist[i][3] for i, a in enumerate(support["p_WB"])]
            output.SetFromVector(np.array(_quat_float(R_WaistB)
                                          + _rows.TMulVec(M_WWaist, p)))

    return Impl


def _quaternion_wxyz(rpy) -> np.ndarray:
    """[w, x, y, z] of the rotation with roll, pitch, yaw ``rpy`` (identity if not finite)."""
    if not np.all(np.isfinite(rpy)):  # no IMU reading: upright (see _kinematics_float)
        return np.array([1.0, 0.0, 0.0, 0.0])
    return RollPitchYaw(rpy).ToQuaternion().wxyz()


#: Float instantiation: ``ComanSensors(plant, robot_instance, platform_instance)``.
ComanSensors = ComanSensors_[None]

__all__ = ["SENSOR_GROUPS", "COP_FORCE_MIN_N", "ComanSensors", "ComanSensors_", "SENSOR_OUTPUTS",
           "SENSOR_TO_SOLE_M"]
