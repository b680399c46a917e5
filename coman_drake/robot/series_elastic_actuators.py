"""Position-controlled series-elastic actuators (SEA) of the COMAN legs.

Hip, knee and ankle pitch are compliant: a motor, position-servoed by a PD loop, drives the link
through a torsional spring (coman_facts.md §3: 415 N·m/rad, RBT). Hip roll, hip yaw and ankle roll
are stiff: the Harmonic-Drive output is taken as rigid and the joint is a PD position servo; the
motor's reflected inertia of a stiff joint moves with the link, so it is given to the plant as the
joint actuator's rotor inertia (see :func:`ApplyActuatorModelToPlant`).
"""

import dataclasses
import math

import numpy as np
from pydrake.autodiffutils import AutoDiffXd
from pydrake.systems.framework import LeafSystem_
from pydrake.systems.scalar_conversion import TemplateSystem

from coman_drake._internal.config import Config, Field
from coman_drake._internal.systems import (
    CheckPeriod,
    DeclareTickCache,
    DeclareTickOutput,
    DeclareTickUpdate,
    ReadInput,
    ReadState,
)
from coman_drake.robot.model import LEG_JOINT_NAMES, NUM_LEG_JOINTS

#: Indices (actuator order) of the compliant pitch joints and of the stiff roll/yaw joints.
COMPLIANT_INDICES = tuple(i for i, n in enumerate(LEG_JOINT_NAMES) if n.endswith("Sag"))
STIFF_INDICES = tuple(i for i, n in enumerate(LEG_JOINT_NAMES) if not n.endswith("Sag"))
#: Indices (actuator order) of the ankle pitch joints (compliant, with their own motor gains).
ANKLE_PITCH_INDICES = tuple(i for i, n in enumerate(LEG_JOINT_NAMES) if n.endswith("AnkSag"))


@dataclasses.dataclass
class SeaParams(Config):
    """Parameters of the leg actuators (link-side units: rad, N·m).

    The defaults are the lower body's calibrated set (the whole body's: :func:`SeaParamsFor`,
    which a scenario with ``robot.model: whole_body`` takes unless it sets them): with them the
    robot, identified as in the paper's Fig. 3 (``coman-drake sysid``), shows K_x / K_y ≈ 2822
    / 217 N·m/rad and ζ_x / ζ_y ≈ 0.27 / 0.072 (docs: the model, for the measured figures). The
    identification fixes the servo gains' totals, not their split between joints: K_y is set by
    the ankles (stiffening the hip and knee servos ~20× moves it by 10 %). The hip and knee
    servos are the stiffer and better damped ones (k_p 200, k_d 5), the ankles the compliant
    ones (88, 1.0): in single support the waist and the swing leg hang on the stance hip alone,
    and with one gain set for all pitch joints (91 / 1.1, the first calibration) that mode
    rocked the torso by ±10° while walking (docs: decisions, the servo-gain split).

    Attributes:
        spring_stiffness_Nm_per_rad: series spring of each compliant joint (coman_facts.md §3, RBT
            ``Kcompjoint = 415``).
        spring_damping_Nms_per_rad: viscous damping in parallel with the spring (RBT
            ``SeriesDamping`` 0.0015, negligible).
        motor_inertia_kgm2: reflected rotor + gear inertia, (5.4e-6 + 8.47e-6)·100² (RBT).
        motor_damping_Nms_per_rad: reflected viscous friction 1.9958e-5·100² (RBT). The back-EMF
            term (25.3 N·m·s/rad under voltage drive) is taken as cancelled by the current loop.
        compliant_kp_Nm_per_rad: motor position gain of the compliant hip and knee pitch joints
            (calibrated).
        compliant_kd_Nms_per_rad: motor velocity gain of the compliant hip and knee pitch
            joints (calibrated).
        ankle_kp_Nm_per_rad: motor position gain of the ankle pitch joints (calibrated).
        ankle_kd_Nms_per_rad: motor velocity gain of the ankle pitch joints (calibrated).
        stiff_kp_Nm_per_rad: position gain of the stiff joints (calibrated).
        stiff_kd_Nms_per_rad: velocity gain of the stiff joints (calibrated).
        torque_limit_Nm: peak link torque of every joint (coman_facts.md §1: URDF 50 N·m, "fake").
    """

    spring_stiffness_Nm_per_rad: float = Field(415.0, "N·m/rad", "(0, inf)")
    spring_damping_Nms_per_rad: float = Field(0.0015, "N·m·s/rad", "[0, inf)")
    motor_inertia_kgm2: float = Field(0.1387, "kg·m²", "(0, inf)")
    motor_damping_Nms_per_rad: float = Field(0.20, "N·m·s/rad", "[0, inf)")
    compliant_kp_Nm_per_rad: float = Field(200.0, "N·m/rad", "[0, inf)")
    compliant_kd_Nms_per_rad: float = Field(5.0, "N·m·s/rad", "[0, inf)")
    ankle_kp_Nm_per_rad: float = Field(88.0, "N·m/rad", "[0, inf)")
    ankle_kd_Nms_per_rad: float = Field(1.0, "N·m·s/rad", "[0, inf)")
    stiff_kp_Nm_per_rad: float = Field(470.0, "N·m/rad", "[0, inf)")
    stiff_kd_Nms_per_rad: float = Field(4.5, "N·m·s/rad", "[0, inf)")
    torque_limit_Nm: float = Field(50.0, "N·m", "(0, inf)")


def _expm(M: np.ndarray) -> np.ndarray:
    """Matrix exponential by scaling and squaring with a 20-term Taylor series (small matrices)."""
    norm = np.max(np.sum(np.abs(M), axis=1))
    s = max(0, int(np.ceil(np.log2(norm))) + 1) if norm > 0.5 else 0
    A = M / (2.0**s)
    E = np.eye(M.shape[0])
    term = np.eye(M.shape[0])
    for k in range(1, 21):
        term = term @ A / k
        E = E + term
    for _ in range(s):
        E = E @ E
    return E


def MotorGains(params: SeaParams, joint_index: int):
    """(k_p, k_d) of the motor of compliant joint ``joint_index`` (actuator order): the ankle
    pitch gains for an ankle, the hip/knee (``compliant_*``) gains otherwise.
    """
    if joint_index in ANKLE_PITCH_INDICES:
        return params.ankle_kp_Nm_per_rad, params.ankle_kd_Nms_per_rad
    return params.compliant_kp_Nm_per_rad, params.compliant_kd_Nms_per_rad


def MotorDiscretization(params: SeaParams, period_s: float, joint_index: int = 0):
    """Exact zero-order-hold discretisation of one compliant joint's motor (``joint_index``,
    actuator order, picks the motor gains: :func:`MotorGains`).

    Continuous motor dynamics (link-side units), with reference θ_r and link angle q held over the
    period: J θ̈ = k_p(θ_r − θ) − (k_d + b) θ̇ − k_s(θ − q) [− b_s(θ̇ − q̇), q̇ = 0 in the hold].

    Returns:
        (Ad, Bd, Cm, Dm): x⁺ = Ad x + Bd u with x = [θ, θ̇], u = [θ_r, q]; and the mean motor
        angle over the period θ̄ = Cm x + Dm u (used for the spring torque the link receives).
    """
    J = params.motor_inertia_kgm2
    kp, kd = MotorGains(params, joint_index)
    ks = params.spring_stiffness_Nm_per_rad
    d = kd + params.motor_damping_Nms_per_rad + params.spring_damping_Nms_per_rad
    A = np.array([[0.0, 1.0], [-(kp + ks) / J, -d / J]])
    B = np.array([[0.0, 0.0], [kp / J, ks / J]])
    # Augment with ∫θ dt and the held inputs: z = [θ, θ̇, ∫θ, θ_r, q].
    M = np.zeros((5, 5))
    M[0:2, 0:2] = A
    M[0:2, 3:5] = B
    M[2, 0] = 1.0
    E = _expm(M * period_s)
    Ad, Bd = E[0:2, 0:2], E[0:2, 3:5]
    Cm, Dm = E[2, 0:2] / period_s, E[2, 3:5] / period_s
    return Ad, Bd, Cm, Dm


def _value(x) -> float:
    """The float value of a float or an AutoDiffXd."""
    return x.value() if isinstance(x, AutoDiffXd) else float(x)


def _clip(x, limit):
    """Scalar-generic clip to ±limit (keeps AutoDiffXd derivatives inside the range)."""
    out = np.array(x, copy=True)
    for i in range(out.shape[0]):
        v = out[i].value() if isinstance(out[i], AutoDiffXd) else out[i]
        if v > limit:
            out[i] = out[i] * 0.0 + limit
        elif v < -limit:
            out[i] = out[i] * 0.0 - limit
    return out


#: Layout of the block's discrete state (one group, see SeriesElasticActuators_): the compliant
#: motors' [θ_m (6), θ̇_m (6)], the held reference (12), the non-finite tick counter (1).
_MOTOR = slice(0, 12)
_THETA = slice(0, 6)  # θ_m of the compliant joints (COMPLIANT_INDICES order), rad
_OMEGA = slice(6, 12)  # θ̇_m of the same, rad/s
_HELD = slice(12, 12 + NUM_LEG_JOINTS)
_COUNT = 12 + NUM_LEG_JOINTS
_NUM_STATES = _COUNT + 1


@TemplateSystem.define("SeriesElasticActuators_")
def SeriesElasticActuators_(T):
    """Scalar-templated SeriesElasticActuators (see :data:`SeriesElasticActuators`)."""

    class Impl(LeafSystem_[T]):
        """The 12 leg actuators: 6 series-elastic pitch joints, 6 stiff position servos.

        Ports (actuator order of the plant, see ``LEG_JOINT_NAMES``):
            input ``position_reference`` (12, rad): joint (link-side) position references. A
                non-finite entry (NaN, ±inf) is not used: that joint holds its last finite
                reference (see "Hold" below).
            input ``joint_state`` (24): measured link angles q (rad) then velocities v (rad/s).
            output ``joint_torque`` (12, N·m): torque applied to each joint over the next period,
                limited to ±torque_limit_Nm.
            output ``motor_position`` (12, rad): motor angle (link-side units) of the compliant
                joints; the reference used this tick (after the hold) for the stiff ones.

        State: one discrete group of 25 (names: :meth:`state_names`):
            [θ_m (6, rad), θ̇_m (6, rad/s)] of the compliant joints' motors (COMPLIANT_INDICES
            order), set by :meth:`SetMotorState`; the held reference θ_h (12, rad, actuator
            order), set by :meth:`SetHeldReference`; ``nonfinite_command_ticks`` (1, a count),
            read by :meth:`NonfiniteCommandTicks`. A default context has them all zero;
            ``SetInitialState`` (diagram.py) sets the motors (springs preloaded) and sets the
            held reference to the standing references.

        Hold: per joint i the reference used this tick is θ_r,i = position_reference[i] when it
        is finite, else θ_h,i; θ_h then takes θ_r (the held value after a tick is the reference
        used in it). Before any finite reference has arrived θ_h is what
        :meth:`SetHeldReference` set (zero by default). ``nonfinite_command_ticks`` counts the
        ticks with at least one non-finite entry (ticks, not entries). A non-finite
        ``joint_state`` is not masked: it is the plant's own state, and a NaN there means the
        simulation has already diverged, which the NaN torque then shows.

        Compliant joint j (hip/knee/ankle pitch): the motor state advances exactly over one
        period (matrix exponential, :func:`MotorDiscretization`) and the link torque is the spring
        torque averaged over that period, τ = k_s(θ̄_m − q) − b_s q̇. Stiff joint: τ = k_p(θ_r − q)
        − k_d q̇, its reflected motor inertia being part of the plant.

        Parameters: :class:`SeaParams`; ``period_s`` the control period (s).
        """

        def _construct(self, params: SeaParams = None, period_s: float = 0.001,
                       converter=None):
            LeafSystem_[T].__init__(self, converter)
            params = SeaParams() if params is None else params
            if not isinstance(params, SeaParams):
                raise ValueError(f"params must be a SeaParams, got {type(params).__name__}")
            params.validate()
            self._params = params
            self._period_s = CheckPeriod(period_s)
            # Per compliant joint (COMPLIANT_INDICES order): Ad (6, 2, 2), Bd (6, 2, 2), Cm (6,
            # 2), Dm (6, 2); the ankles have their own motor gains.
            steps = [MotorDiscretization(params, self._period_s, i) for i in COMPLIANT_INDICES]
            Ad, Bd, Cm, Dm = (np.array([step[k] for step in steps]) for k in range(4))
            self._Ad, self._Bd, self._Cm, self._Dm = Ad, Bd, Cm, Dm
            # The same coefficients as Python floats for the float tick (_calc_tick_float).
            self._coeffs_f = [
                (a[0][0], a[0][1], a[1][0], a[1][1], b[0][0], b[0][1], b[1][0], b[1][1],
                 c[0], c[1], d[0], d[1])
                for a, b, c, d in zip(Ad.tolist(), Bd.tolist(), Cm.tolist(), Dm.tolist())]
            self._gains_f = (float(params.spring_stiffness_Nm_per_rad),
                             float(params.spring_damping_Nms_per_rad),
                             float(params.stiff_kp_Nm_per_rad),
                             float(params.stiff_kd_Nms_per_rad), float(params.torque_limit_Nm))
            self._ci = np.array(COMPLIANT_INDICES)
            self._si = np.array(STIFF_INDICES)
            n = NUM_LEG_JOINTS
            self._reference = self.DeclareVectorInputPort("position_reference", n)
            self._joint_state = self.DeclareVectorInputPort("joint_state", 2 * n)
            # One group (DeclareTickUpdate stores one contiguous slice of the tick vector):
            # [θ_m (6), θ̇_m (6), held reference (12), nonfinite_command_ticks (1)].
            self._state = self.DeclareDiscreteState(_NUM_STATES)
            # Tick vector: [new state (25), joint torque (12), motor position (12)].
            s = _NUM_STATES
            self._tick = DeclareTickCache(self, "tick", s + 2 * n, self._calc_tick, T)
            DeclareTickOutput(self, "joint_torque", self._tick, s, n)
            DeclareTickOutput(self, "motor_position", self._tick, s + n, n)
            DeclareTickUpdate(self, self._period_s, self._tick, self._state, 0, s)

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other._params, other._period_s, converter=converter)

        def state_names(self) -> tuple:
            """Names of the discrete state entries: the compliant joints' motor positions
            (rad) then their velocities (rad/s), link-side units; the held reference of every
            joint (rad, ``LEG_JOINT_NAMES`` order); the count of ticks with a non-finite
            reference.
            """
            compliant = [LEG_JOINT_NAMES[i] for i in COMPLIANT_INDICES]
            return tuple([f"motor_q_{j}" for j in compliant] + [f"motor_w_{j}" for j in compliant]
                         + [f"held_reference_{j}" for j in LEG_JOINT_NAMES]
                         + ["nonfinite_command_ticks"])

        def params(self) -> SeaParams:
            """The actuator parameters."""
            return self._params

        def SetMotorState(self, context, q_motor_rad, v_motor_radps=None):
            """Sets the compliant motors' angles (rad, 12-vector in actuator order; only the
            pitch entries are used) and velocities (rad/s, default zero). The held reference and
            the counter are left as they are.
            """
            q_motor_rad = np.asarray(q_motor_rad).reshape(-1)
            v = np.zeros(NUM_LEG_JOINTS) if v_motor_radps is None else \
                np.asarray(v_motor_radps).reshape(-1)
            state = context.get_mutable_discrete_state(self._state)
            x = state.CopyToVector()
            x[_MOTOR] = np.concatenate([q_motor_rad[self._ci], v[self._ci]])
            state.SetFromVector(x)

        def SetHeldReference(self, context, reference_rad):
            """Sets the held reference (12, rad, actuator order): what a joint uses while its
            ``position_reference`` entry is non-finite, before a finite one has arrived.

            Raises:
                ValueError: not 12 finite numbers.
            """
            reference = np.asarray(reference_rad, dtype=float).reshape(-1)
            if reference.shape != (NUM_LEG_JOINTS,) or not np.all(np.isfinite(reference)):
                raise ValueError(f"reference_rad: must be {NUM_LEG_JOINTS} finite angles (rad), "
                                 f"got {reference_rad!r}")
            state = context.get_mutable_discrete_state(self._state)
            x = state.CopyToVector()
            x[_HELD] = reference
            state.SetFromVector(x)

        def NonfiniteCommandTicks(self, context) -> int:
            """Number of ticks so far whose ``position_reference`` had a non-finite entry (read
            from ``context``, a context of this system).
            """
            return int(round(_value(context.get_discrete_state(self._state).GetAtIndex(_COUNT))))

        def _calc_tick(self, context):
            if T is float:
                return self._calc_tick_float(context)
            p = self._params
            x = ReadState(context, self._state)
            ref = ReadInput(self._reference, context)
            js = ReadInput(self._joint_state, context)
            n = NUM_LEG_JOINTS
            q, v = js[:n], js[n:]
            th, om = x[_THETA], x[_OMEGA]
            # The hold: a non-finite entry takes the held (last used) reference.
            held = x[_HELD]
            finite = [math.isfinite(_value(r)) for r in ref]
            ref = np.array([r if ok else h for r, ok, h in zip(ref, finite, held)],
                           dtype=ref.dtype)
            count = _value(x[_COUNT])
            # The counter's next value is a constant: round() makes it flat in a perturbation of
            # the count (finite differences of up to ±0.5), and for AutoDiffXd it is built from
            # the value alone, so it carries no derivatives. Otherwise ∂count⁺/∂count = 1 would
            # put a spurious eigenvalue 1 into the closed loop's linearisation.
            count_new = (float(round(count)) if math.isfinite(count) else count) \
                + (0.0 if all(finite) else 1.0)
            if T is not float:
                count_new = AutoDiffXd(count_new)
            ci, si = self._ci, self._si
            u_ref, u_q = ref[ci], q[ci]
            # Exact ZOH step of the motor dynamics (see MotorDiscretization).
            Ad, Bd, Cm, Dm = self._Ad, self._Bd, self._Cm, self._Dm
            th_new = Ad[:, 0, 0] * th + Ad[:, 0, 1] * om + Bd[:, 0, 0] * u_ref \
                + Bd[:, 0, 1] * u_q
            om_new = Ad[:, 1, 0] * th + Ad[:, 1, 1] * om + Bd[:, 1, 0] * u_ref \
                + Bd[:, 1, 1] * u_q
            th_mean = Cm[:, 0] * th + Cm[:, 1] * om + Dm[:, 0] * u_ref + Dm[:, 1] * u_q
            tau = np.zeros(n, dtype=js.dtype) if T is float else np.array(
                [AutoDiffXd(0.0)] * n, dtype=object)
            tau[ci] = p.spring_stiffness_Nm_per_rad * (th_mean - u_q) \
                - p.spring_damping_Nms_per_rad * v[ci]
            tau[si] = p.stiff_kp_Nm_per_rad * (ref[si] - q[si]) - p.stiff_kd_Nms_per_rad * v[si]
            tau = _clip(tau, p.torque_limit_Nm) if T is not float else \
                np.clip(tau, -p.torque_limit_Nm, p.torque_limit_Nm)
            motor = np.array(ref, copy=True)
            motor[ci] = th
            return np.concatenate([th_new, om_new, ref, np.array([count_new], dtype=ref.dtype),
                                   tau, motor])

        def _calc_tick_float(self, context):
            """``_calc_tick`` for T = float on plain Python floats.

            The same expressions, term for term and in the same order, as the numpy version
            above (so the same IEEE results), without its ~40 small-array operations (each a
            few µs on the closed loop's cold caches).
            """
            ks, bs, kp, kd, limit = self._gains_f
            coeffs = self._coeffs_f
            x = ReadState(context, self._state).tolist()
            ref = ReadInput(self._reference, context).tolist()
            js = ReadInput(self._joint_state, context).tolist()
            n = NUM_LEG_JOINTS
            # The hold (see _calc_tick): a non-finite entry takes the held reference.
            isfinite = math.isfinite
            if all(map(isfinite, ref)):
                flag = 0.0
            else:
                ref = [r if isfinite(r) else h for r, h in zip(ref, x[_HELD])]
                flag = 1.0
            # Counter: round() so that its next value is flat in the count (no eigenvalue 1 in
            # the finite-difference linearisation; see _calc_tick).
            count = x[_COUNT]
            count_new = (float(round(count)) if isfinite(count) else count) + flag
            th_new, om_new, tau, motor = [], [], [0.0] * n, list(ref)
            for k, (i, th, om) in enumerate(zip(COMPLIANT_INDICES, x[_THETA], x[_OMEGA])):
                u_ref, u_q = ref[i], js[i]
                a00, a01, a10, a11, b00, b01, b10, b11, c0, c1, d0, d1 = coeffs[k]
                # Exact ZOH step of the motor dynamics (see MotorDiscretization).
                th_new.append(a00 * th + a01 * om + b00 * u_ref + b01 * u_q)
                om_new.append(a10 * th + a11 * om + b10 * u_ref + b11 * u_q)
                th_mean = c0 * th + c1 * om + d0 * u_ref + d1 * u_q
                tau[i] = ks * (th_mean - u_q) - bs * js[n + i]
                motor[i] = th
            for i in STIFF_INDICES:
                tau[i] = kp * (ref[i] - js[i]) - kd * js[n + i]
            # np.clip(tau, -limit, limit). After the hold the reference is finite (the held one
            # is); a NaN from a non-finite joint_state would pass through, as it does there.
            tau = [min(max(t, -limit), limit) for t in tau]
            return np.array(th_new + om_new + ref + [count_new] + tau + motor)

    return Impl


#: The float instantiation: ``SeriesElasticActuators(params, period_s)``.
SeriesElasticActuators = SeriesElasticActuators_[None]


def ApplyActuatorModelToPlant(plant, params: SeaParams, instance=None):
    """Gives the stiff joints' actuators the reflected motor inertia (before ``Finalize``).

    A stiff joint's motor is rigidly geared to the link, so its reflected inertia
    ``motor_inertia_kgm2`` adds to the joint's inertia: set as rotor inertia with gear ratio 1.
    The compliant joints' motors sit behind the spring and live in the actuator block's state.
    """
    for i in STIFF_INDICES:
        name = f"{LEG_JOINT_NAMES[i]}_motor"
        act = plant.GetJointActuatorByName(name) if instance is None else \
            plant.GetJointActuatorByName(name, instance)
        act.set_default_rotor_inertia(params.motor_inertia_kgm2)
        act.set_default_gear_ratio(1.0)


#: The whole body's calibrated servo gains (the fields of :class:`SeaParams` that differ from the
#: lower body's; the spring, motor and limits are the same): identified as in Fig. 3 they give
#: K_x / K_y = 2815 / 227 N·m/rad and ζ_x / ζ_y = 0.240 / 0.075 (decision record: the whole
#: body's servo gains). The heavier robot (m g l = 164 of the paper's 217 N·m/rad) needs stiffer
#: hip and knee servos to hold its posture and a damped ankle to stand at the paper's K_y.
WHOLE_BODY_SERVO_GAINS = {
    "compliant_kp_Nm_per_rad": 600.0, "compliant_kd_Nms_per_rad": 5.0,
    "ankle_kp_Nm_per_rad": 150.0, "ankle_kd_Nms_per_rad": 2.0,
    "stiff_kp_Nm_per_rad": 360.0, "stiff_kd_Nms_per_rad": 12.0,
}
#: Per robot model, the fields of its calibrated :class:`SeaParams` that differ from the defaults.
CALIBRATED_SERVO_GAINS = {"lower_body": {}, "whole_body": WHOLE_BODY_SERVO_GAINS}


def SeaParamsFor(model: str) -> SeaParams:
    """The calibrated actuator parameters of a robot model (``lower_body``: the defaults)."""
    if model not in CALIBRATED_SERVO_GAINS:
        raise ValueError(f"robot.model = {model!r}: accepted "
                         f"{' | '.join(CALIBRATED_SERVO_GAINS)}")
    return dataclasses.replace(SeaParams(), **CALIBRATED_SERVO_GAINS[model])


def JointStiffness(params: SeaParams) -> np.ndarray:
    """Effective static stiffness of each leg joint (12, N·m/rad, actuator order):
    k_p k_s / (k_p + k_s) for the compliant joints (servo in series with the spring), k_p for the
    stiff ones (coman_facts.md §3).
    """
    k = np.full(NUM_LEG_JOINTS, params.stiff_kp_Nm_per_rad, dtype=float)
    ks = params.spring_stiffness_Nm_per_rad
    for i in COMPLIANT_INDICES:
        kp = MotorGains(params, i)[0]
        k[i] = kp * ks / (kp + ks) if kp > 0 else 1e-9
    return k


__all__ = ["ANKLE_PITCH_INDICES", "ApplyActuatorModelToPlant", "CALIBRATED_SERVO_GAINS",
           "COMPLIANT_INDICES", "JointStiffness", "SeaParamsFor", "WHOLE_BODY_SERVO_GAINS",
           "MotorDiscretization", "MotorGains", "STIFF_INDICES", "SeaParams",
           "SeriesElasticActuators", "SeriesElasticActuators_"]
