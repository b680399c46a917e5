"""The reduced model of Fig. 2: two independent 1-DOF compliant inverted pendulums (about x and y of Σ_B).

Paper (Li et al., Auton. Robots 2016), Section 2.1: the robot is a rigid body on an inverted pendulum
whose pivot is the Σ_B origin, driven through a series spring-damper (K_s, B) by the reference θ_d
(eq. 1), with gravity τ_g = m g l sin(q + α) (eq. 2). This block is the plant that
``coman_drake.analysis`` closes with the ``AdmittanceController`` to analyse the stabiliser's
linearised stability without the full multibody model. Its outputs are shaped like the full loop's
sensor signals, so they connect straight to the controller.

Sign conventions (DESIGN.md §2, ``admittance_controller`` module docstring): a positive angle about y
leans the COM forward, about x to the right (−y); gravity pushes the lean further. The measured torque
is the one the compliance applies to the link: the spring's τ = K_s(θ_d − q) = −K_s θ_s (eq. 6,
θ_s = q − θ_d), from which the controller recovers q = θ_d − τ/K_s (eq. 7), or optionally the whole
compliance torque of eq. 1, τ = K_s(θ_d − q) + B(θ̇_d − q̇). Example: standing still leaning
forward (q_y > 0), the spring holds gravity, K_s(θ_d − q) = −m g l sin q < 0: τ_y < 0, as the
controller expects (its module docstring).
"""


import copy
import dataclasses

import numpy as np
from pydrake.autodiffutils import AutoDiffXd
from pydrake.systems.framework import LeafSystem_
from pydrake.systems.scalar_conversion import TemplateSystem

from coman_drake._internal.config import Config, Field
from coman_drake._internal.systems import (
    BlockAccessors,
    CheckPeriod,
    DeclareTickCache,
    DeclareTickUpdate,
    ReadInput,
    ReadState,
)

#: Accepted values of ``ReducedPendulumParams.damper``.
DAMPERS = ("across_spring", "on_link")
#: Accepted values of ``ReducedPendulumParams.measured_torque``.
MEASURED_TORQUES = ("spring", "spring_damper")

#: Names of the discrete state entries of ``ReducedPendulum``, in order.
STATE_NAMES = ("q_x", "q_y", "v_x", "v_y", "theta_prev_x", "theta_prev_y",
               "theta_rate_x", "theta_rate_y")


@dataclasses.dataclass
class ReducedPendulumParams(Config):
    """Parameters of the reduced pendulum of Fig. 2 (per-axis values are ``[about x, about y]``).

    Defaults: the lumped lower-body model (coman_facts.md §6: 15.95 kg, COM 0.35 m above the Σ_B
    origin, I ≈ 2.7 kg·m² about it) and the stiffness and damping identified in Fig. 3.

    Attributes:
        inertia_kgm2: I, moment of inertia about the pivot (the Σ_B origin), kg·m² (> 0), both axes.
        mass_kg: m, pendulum mass, kg (> 0).
        length_m: l, pivot-to-COM length, m (> 0).
        gravity_mps2: g, m/s² (>= 0).
        physical_stiffness: K_s, series stiffness about x and y, N·m/rad (> 0). Default: Fig. 3(a).
        physical_damping: B, series viscous coefficient about x and y, N·m·s/rad (>= 0). Default:
            Fig. 3(b).
        slope_rad: α, terrain inclination about x and y in eq. 2, rad (finite).
        substeps: number of semi-implicit Euler sub-steps per control period (integer >= 1).
        damper: where the damper B of eq. 1 acts. ``"across_spring"`` (default, eq. 1 as written):
            B(θ̇_d − q̇), in parallel with the spring between the reference and the link, θ̇_d by
            backward difference (eq. 9). ``"on_link"``: −B q̇, on the link velocity alone. Fig. 3(b)
            identifies B from free oscillations at a fixed reference, which cannot tell the two
            apart. The law of eq. 5 is exact for ``"on_link"`` (eq. 4 with −B q̇ and q̇0 = 0); with
            ``"across_spring"`` the term B θ̇_d ≈ B q̇ that eq. 5 leaves out lowers the rendered
            damping from B_d to about B_d − B (tests/test_analysis.py).
        measured_torque: what the ``wrench_l`` output reports. ``"spring"`` (default): the spring
            torque τ = K_s(θ_d − q) = −K_s θ_s, eq. 6 as the paper writes it and the model its law
            (eq. 7) assumes; DESIGN.md §3 quotes its reduced-model figures for this case.
            ``"spring_damper"``: the whole compliance torque, the spring plus the damper as
            ``damper`` says. With ``damper="across_spring"`` the reference's own step then enters
            the measurement with the gain B/T (3500 N·m/rad about y at 1 ms, 16 times K_s) and the
            torque-based forms of the law (``"consistent"``, ``"paper"``, ``"measured_rate"``) are
            unstable; ``"measured"`` is not (tests/test_analysis.py).
    """

    inertia_kgm2: float = Field(2.7, "kg·m²", "(0, inf)")
    mass_kg: float = Field(15.95, "kg", "(0, inf)")
    length_m: float = Field(0.35, "m", "(0, inf)")
    gravity_mps2: float = Field(9.81, "m/s²", "[0, inf)")
    physical_stiffness: list[float] = Field([2822.0, 217.0], "N·m/rad", "(0, inf)", size=2)
    physical_damping: list[float] = Field([47.0, 3.5], "N·m·s/rad", "[0, inf)", size=2)
    slope_rad: list[float] = Field([0.0, 0.0], "rad", "(-inf, inf)", size=2)
    substeps: int = Field(10, "", "[1, inf)")
    damper: str = Field("across_spring", choices=DAMPERS)
    measured_torque: str = Field("spring", choices=MEASURED_TORQUES)


@TemplateSystem.define("ReducedPendulum_", T_list=[float, AutoDiffXd])
def ReducedPendulum_(T):
    """The reduced pendulum, templated on the scalar type T (float, AutoDiffXd)."""

    class Impl(BlockAccessors, LeafSystem_[T]):
        """Two independent compliant inverted pendulums (paper eqs. 1, 2, 9), discretised at the period.

        Per axis k ∈ {x, y} (eq. 1 with eq. 2):

            I q̈ = τ_ext + m g l sin(q + α) + K_s(θ_d − q) + B(θ̇_d − q̇)

        (with ``damper="on_link"`` the last term is −B q̇). Over each control period
        [t_i, t_i + T] the reference is held, θ_d = θ_d(i) (the input read at t_i), and θ̇_d is its
        backward difference (θ_d(i) − θ_d(i−1))/T (eq. 9), as the paper's discrete law assumes;
        τ_ext is held too. The period is integrated with ``substeps`` semi-implicit Euler sub-steps
        (v first, then q with the new v).

        Input ports:
            pendulum_angle_reference (2): θ_d [about x, about y], rad (the controller's
                ``pendulum_angle``).
            external_torque (2): τ_ext about x and y at the pivot, N·m.

        Output ports (functions of the state only: no direct feedthrough, so the loop with the
        controller has no algebraic loop; the values at t_i, before the new reference acts):
            wrench_l (6): [τx, τy, 0, 0, 0, 0], the torque the compliance (i.e. the ground, through
                the feet) exerts on the robot about the Σ_B origin, N·m: τ = K_s(θ_d(i−1) − q)
                (eq. 6, τ = −K_s θ_s; ``measured_torque="spring"``) or that plus the damper,
                B(θ̇_d(i−1) − q̇) or −B q̇ (``"spring_damper"``).
            wrench_r (6): zeros (the whole torque is reported on the left foot).
            sensor_position (3): zeros, m (the torque is already about the Σ_B origin; connect it
                to both ``sensor_position_l`` and ``sensor_position_r``).
            com_measured (3): COM in Σ_B, m: z·(tan q_y, −tan q_x, 1) with
                z = l / sqrt(1 + tan²q_x + tan²q_y) (the map of eq. 25 applied to q), which the
                controller inverts exactly, q = [atan2(−c_y, c_z), atan2(c_x, c_z)].
            angle (2): q, rad.

        Discrete state (one group, updated every ``period_s``; see ``state_names()``):
            q (2, rad), q̇ (2, rad/s), θ_d(i−1) (2, rad: the reference applied over the last
            period), θ̇_d(i−1) (2, rad/s: its backward difference, for the damper torque on the
            output with ``measured_torque="spring_damper"``). The default state is all zeros
            (upright, at rest, zero reference).

        Args:
            params: ReducedPendulumParams (validated again here).
            period_s: control period T, s (the one periodic discrete update).
        """

        def _construct(self, params=None, period_s=0.001, converter=None):
            LeafSystem_[T].__init__(self, converter)
            if params is None:
                params = ReducedPendulumParams()
            if not isinstance(params, ReducedPendulumParams):
                raise TypeError(f"params must be a ReducedPendulumParams, got {type(params).__name__}")
            params = copy.deepcopy(params)
            params.validate()
            self._params = params
            self._period_s = CheckPeriod(period_s)
            p = params
            self._inv_I = 1.0 / p.inertia_kgm2
            self._mgl = p.mass_kg * p.gravity_mps2 * p.length_m
            self._Ks = np.array(p.physical_stiffness)
            self._B = np.array(p.physical_damping)
            self._alpha = np.array(p.slope_rad)
            self._length_m = p.length_m
            self._substeps = p.substeps
            self._measure_damper = p.measured_torque == "spring_damper"
            # 1 where the damper acts across the spring (on θ̇_d − q̇, eq. 1), 0 on the link (−q̇).
            self._rate_gain = 1.0 if p.damper == "across_spring" else 0.0
            self._dtype = float if T is float else object

            self._reference = self.DeclareVectorInputPort("pendulum_angle_reference", 2)
            self._external_torque = self.DeclareVectorInputPort("external_torque", 2)
            self._state_index = self.DeclareDiscreteState(len(STATE_NAMES))
            state_only = {self.xd_ticket()}
            self._wrench_l = self.DeclareVectorOutputPort("wrench_l", 6, self._CalcWrench,
                                                          prerequisites_of_calc=state_only)
            self._wrench_r = self.DeclareVectorOutputPort("wrench_r", 6, self._CalcZeros,
                                                          prerequisites_of_calc=state_only)
            self._sensor_position = self.DeclareVectorOutputPort(
                "sensor_position", 3, self._CalcZeros, prerequisites_of_calc=state_only)
            self._com_measured = self.DeclareVectorOutputPort("com_measured", 3, self._CalcCom,
                                                              prerequisites_of_calc=state_only)
            self._angle = self.DeclareVectorOutputPort("angle", 2, self._CalcAngle,
                                                       prerequisites_of_calc=state_only)
            n = len(STATE_NAMES)
            self._tick = DeclareTickCache(self, "tick", n, self._CalcNextState, T)
            DeclareTickUpdate(self, self._period_s, self._tick, self._state_index, 0, n)

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other._params, other._period_s, converter=converter)

        def state_names(self) -> tuple:
            """Names of the discrete state entries, in order."""
            return STATE_NAMES

        def _State(self, context):
            x = ReadState(context, self._state_index)
            return x[0:2], x[2:4], x[4:6], x[6:8]

        def _CalcWrench(self, context, output):
            q, v, theta_prev, rate_prev = self._State(context)
            tau = self._Ks * (theta_prev - q)  # eq. 6: τ = −K_s θ_s, θ_s = q − θ_d
            if self._measure_damper:
                tau = tau + self._B * (self._rate_gain * rate_prev - v)  # + the damper of eq. 1
            output.SetFromVector(np.concatenate([tau, np.zeros(4)]))

        def _CalcZeros(self, context, output):
            output.SetFromVector(np.zeros(output.size()))

        def _CalcCom(self, context, output):
            q = self._State(context)[0]
            tan_x, tan_y = np.tan(q[0]), np.tan(q[1])
            # Eq. 25's map applied to q (l / sqrt(1 + r²) = l cos(atan2(r, 1)), smooth at 0).
            z = self._length_m / np.sqrt(1.0 + tan_x * tan_x + tan_y * tan_y)
            output.SetFromVector(np.array([z * tan_y, -z * tan_x, z], dtype=self._dtype))

        def _CalcAngle(self, context, output):
            output.SetFromVector(self._State(context)[0])

        def _CalcNextState(self, context):
            q, v, theta_prev, _ = self._State(context)
            theta = ReadInput(self._reference, context)
            tau_ext = ReadInput(self._external_torque, context)
            T_s = self._period_s
            rate = (theta - theta_prev) / T_s  # eq. 9: θ̇_d by backward difference
            h = T_s / self._substeps
            Ks, B, mgl, inv_I, alpha = self._Ks, self._B, self._mgl, self._inv_I, self._alpha
            rate_d = self._rate_gain * rate  # θ̇_d as the damper sees it
            for _ in range(self._substeps):
                tau_g = mgl * np.sin(q + alpha)  # eq. 2
                # eq. 1: I q̈ = τ_ext + τ_g + K_s(θ_d − q) + B(θ̇_d − q̇)
                accel = (tau_ext + tau_g + Ks * (theta - q) + B * (rate_d - v)) * inv_I
                v = v + h * accel  # semi-implicit Euler: velocity first ...
                q = q + h * v  # ... then position with the new velocity
            return np.concatenate([q, v, theta, rate]).astype(self._dtype)

    return Impl


ReducedPendulum = ReducedPendulum_[None]

__all__ = ["DAMPERS", "MEASURED_TORQUES", "STATE_NAMES", "ReducedPendulum", "ReducedPendulumParams",
           "ReducedPendulum_"]
