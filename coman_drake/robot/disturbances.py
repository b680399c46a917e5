"""External disturbances: pushes at the waist (constant, ramped or impulsive)."""

import dataclasses
import typing

import numpy as np
from pydrake.autodiffutils import AutoDiffXd
from pydrake.common.value import AbstractValue
from pydrake.multibody.math import SpatialForce_
from pydrake.multibody.plant import ExternallyAppliedSpatialForce_
from pydrake.systems.framework import LeafSystem_
from pydrake.systems.scalar_conversion import TemplateSystem

from coman_drake._internal.config import Config, Field

PUSH_SHAPES = ("constant", "ramp", "half_sine")


@dataclasses.dataclass
class Push(Config):
    """A force applied to the waist body, in the world frame.

    Attributes:
        start_s: start time (s).
        duration_s: length of the push (s); the force is zero afterwards (released).
        force_N: peak force [fx, fy, fz] in the world frame (N).
        shape: ``constant`` (step on, step off), ``ramp`` (rises linearly over rise_s, then held
            until released) or ``half_sine`` (an impulsive push: sin(π (t − start)/duration)).
        rise_s: rise time of a ``ramp`` push (s).
        fall_s: a ``ramp`` push is let go gradually over its last ``fall_s`` (s; 0: at once).
        at_com: apply the force at the robot's COM in the standing pose (a point fixed in the
            waist); otherwise at ``point_in_waist_m``.
        point_in_waist_m: application point in the waist frame (m), used when ``at_com`` is off.
        hand_stiffness_N_per_m: 0 (default): a force push, ``force_N`` scaled by the shape.
            > 0: a hand push, as a person pushes a robot: the hand moves the application point
            by ``displacement_m`` (scaled by the shape) from where it was at t = 0 through a
            spring of this stiffness and a damper ``hand_damping_Ns_per_m``; the hand only
            pushes (the force along the displacement is never negative) and lets go at the end.
        hand_damping_Ns_per_m: damping of the hand (N·s/m).
        hand_grasp: the hand holds the robot (it may pull as well as push) until it lets go.
        displacement_m: peak displacement of the hand [dx, dy, dz] in the world frame (m).
    """

    VALIDATE_ON_INIT = False  # a scenario section: checked with its path
    PREFIX = "Push"

    start_s: float = Field(1.0, "s", "[0, inf)")
    duration_s: float = Field(1.0, "s", "(0, inf)")
    force_N: typing.List[float] = Field([0.0, 0.0, 0.0], "N", "[-1000, 1000]", size=3)
    shape: str = Field("constant", choices=PUSH_SHAPES)
    rise_s: float = Field(0.0, "s", "[0, inf)")
    fall_s: float = Field(0.0, "s", "[0, inf)")
    at_com: bool = Field(True)
    point_in_waist_m: typing.List[float] = Field([0.0, 0.0, 0.0], "m", "[-1, 1]", size=3)
    hand_stiffness_N_per_m: float = Field(0.0, "N/m", "[0, 1e6]")
    hand_damping_Ns_per_m: float = Field(0.0, "N·s/m", "[0, 1e4]")
    displacement_m: typing.List[float] = Field([0.0, 0.0, 0.0], "m", "[-0.5, 0.5]", size=3)
    hand_grasp: bool = Field(False)

    def magnitude(self, t: float) -> float:
        """The fraction (0..1) of the peak force applied at time ``t`` (s)."""
        tau = t - self.start_s
        if tau < 0.0 or tau >= self.duration_s:
            return 0.0
        if self.shape == "constant":
            return 1.0
        if self.shape == "ramp":
            up = 1.0 if self.rise_s <= 0.0 else min(1.0, tau / self.rise_s)
            down = 1.0 if self.fall_s <= 0.0 else min(1.0, (self.duration_s - tau) / self.fall_s)
            return min(up, down)
        return float(np.sin(np.pi * tau / self.duration_s))


def _quat_rotate(q, v):
    w, x, y, z = q
    R = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                  [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                  [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])
    return R @ v


@TemplateSystem.define("PushDisturbance_", T_list=[float, AutoDiffXd])
def PushDisturbance_(T):
    """Scalar-templated PushDisturbance."""

    class Impl(LeafSystem_[T]):
        """Applies a sum of :class:`Push` forces to one body.

        Input ``body_state`` (13: the body's pose [qw, qx, qy, qz, x, y, z] and spatial velocity
        [ω, v] in W) is read only by hand pushes; it must be connected when there is one.
        Outputs ``spatial_forces`` (abstract list of ExternallyAppliedSpatialForce, for the
        plant's ``applied_spatial_force`` input) and ``push_force`` (3, N, world frame; summed).
        """

        def _construct(self, body_index, pushes=(), com_in_body_m=(0.0, 0.0, 0.0),
                       initial_point_W=None, converter=None):
            LeafSystem_[T].__init__(self, converter)
            self._body_index = body_index
            self._pushes = list(pushes)
            for i, p in enumerate(self._pushes):
                p.validate(f"pushes[{i}]")
            self._com_in_body_m = np.asarray(com_in_body_m, dtype=float)
            self._initial_point_W = initial_point_W
            self._hand = any(p.hand_stiffness_N_per_m > 0 for p in self._pushes)
            self._body_state = self.DeclareVectorInputPort("body_state", 13)
            self.DeclareAbstractOutputPort(
                "spatial_forces",
                lambda: AbstractValue.Make([ExternallyAppliedSpatialForce_[T]()]),
                self._calc_forces)
            self.DeclareVectorOutputPort("push_force", 3, self._calc_sum)

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other._body_index, other._pushes, other._com_in_body_m,
                            other._initial_point_W, converter=converter)

        def _time(self, context):
            t = context.get_time()
            return float(t.value()) if hasattr(t, "value") else float(t)

        def _point(self, p):
            return self._com_in_body_m if p.at_com else np.asarray(p.point_in_waist_m, float)

        def _forces(self, context):
            """Per push: (application point in the body frame, force in W as floats)."""
            t = self._time(context)
            state = None
            out = []
            for k, p in enumerate(self._pushes):
                s = p.magnitude(t)
                if p.hand_stiffness_N_per_m <= 0:
                    out.append((self._point(p), s * np.asarray(p.force_N, dtype=float)))
                    continue
                if s == 0.0:
                    out.append((self._point(p), np.zeros(3)))
                    continue
                if state is None:
                    state = np.array([float(getattr(v, "value", lambda: v)())
                                      for v in self._body_state.Eval(context)])
                r_B = self._point(p)
                q, pos, w, v = state[:4], state[4:7], state[7:10], state[10:13]
                r_W = _quat_rotate(q, r_B)
                point, vel = pos + r_W, v + np.cross(w, r_W)
                d = np.asarray(p.displacement_m, dtype=float)
                n = d / max(np.linalg.norm(d), 1e-12)
                target = self._initial_point_W[k] + s * d
                f = p.hand_stiffness_N_per_m * (target - point) - p.hand_damping_Ns_per_m * vel
                f_n = float(f @ n)
                out.append((r_B, (f_n if p.hand_grasp else max(0.0, f_n)) * n))
            return out

        def _calc_forces(self, context, output):
            forces = []
            for r_B, f_W in self._forces(context):
                f = ExternallyAppliedSpatialForce_[T]()
                f.body_index = self._body_index
                f.p_BoBq_B = r_B
                f.F_Bq_W = SpatialForce_[T](np.zeros(3), f_W)
                forces.append(f)
            output.set_value(forces)

        def _calc_sum(self, context, output):
            total = np.zeros(3)
            for _, f_W in self._forces(context):
                total += f_W
            output.SetFromVector(total)

    return Impl


#: Float instantiation: ``PushDisturbance(body_index, pushes, com_in_body_m, initial_point_W)``.
PushDisturbance = PushDisturbance_[None]

__all__ = ["PUSH_SHAPES", "Push", "PushDisturbance", "PushDisturbance_"]


@dataclasses.dataclass
class PendulumParams(Config):
    """The impact pendulum of Exp. III (paper §3.3): a 5 kg bob on a 0.75 m pendulum
    (``urdf/impact_pendulum.urdf``) swinging in the sagittal plane, released at rest at
    ``release_deg`` from the vertical in front of the robot; its pivot is placed so that the bob
    strikes the front of the pelvis when it reaches ``impact_deg`` (1.15 m/s for 25° → 5°). A
    person catches it at ``catch_s`` and draws it back to the release angle.

    Attributes:
        enabled: add the pendulum to the plant.
        release_deg: release angle from the vertical (deg).
        impact_deg: angle from the vertical at which the bob meets the pelvis (deg).
        catch_s: time the pendulum is caught (s).
        catch_stiffness_Nm_per_rad: stiffness of the catching hand (N·m/rad).
        catch_damping_Nms_per_rad: damping of the catching hand (N·m·s/rad).
    """

    VALIDATE_ON_INIT = False  # a scenario section: checked with its path
    PREFIX = "pendulum"

    enabled: bool = Field(False)
    release_deg: float = Field(25.0, "deg", "(0, 80]")
    impact_deg: float = Field(5.0, "deg", "[0, 80)")
    catch_s: float = Field(1.0, "s", "[0, inf)")
    catch_stiffness_Nm_per_rad: float = Field(60.0, "N·m/rad", "[0, 1e4]")
    catch_damping_Nms_per_rad: float = Field(25.0, "N·m·s/rad", "[0, 1e3]")

    def _CheckConsistency(self, prefix: str):
        """The bob meets the pelvis on its way down: impact_deg below release_deg."""
        if not self.impact_deg < self.release_deg:
            raise ValueError(f"{prefix}.impact_deg = {self.impact_deg}: accepted range "
                             f"[0, release_deg = {self.release_deg:g}) deg")

    def impact_speed_mps(self, length_m: float = 0.75, g: float = 9.81) -> float:
        """Speed of the bob at the impact angle, from energy conservation (m/s)."""
        return float(np.sqrt(2 * g * length_m * (np.cos(np.radians(self.impact_deg))
                                                 - np.cos(np.radians(self.release_deg)))))


@TemplateSystem.define("PendulumCatcher_", T_list=[float, AutoDiffXd])
def PendulumCatcher_(T):
    """Scalar-templated PendulumCatcher."""

    class Impl(LeafSystem_[T]):
        """Input ``pendulum_state`` (2: angle, rate); output ``torque`` (1, N·m): zero before the
        catch, then a spring-damper drawing the pendulum back to its release angle.
        """

        def _construct(self, params: PendulumParams = None, converter=None):
            LeafSystem_[T].__init__(self, converter)
            self._params = PendulumParams() if params is None else params
            self._state = self.DeclareVectorInputPort("pendulum_state", 2)
            self.DeclareVectorOutputPort("torque", 1, self._calc)

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other._params, converter=converter)

        def _calc(self, context, output):
            t = context.get_time()
            t = float(t.value()) if hasattr(t, "value") else float(t)
            p = self._params
            x = self._state.Eval(context)
            if t < p.catch_s:
                output.SetFromVector(np.zeros(1) * x[0])
                return
            park = -np.radians(p.release_deg)  # the bob hangs in front of the robot (θ < 0)
            output.SetFromVector(np.array([p.catch_stiffness_Nm_per_rad * (park - x[0])
                                           - p.catch_damping_Nms_per_rad * x[1]]))

    return Impl


#: Float instantiation: ``PendulumCatcher(params)``.
PendulumCatcher = PendulumCatcher_[None]

__all__ += ["PendulumCatcher", "PendulumCatcher_", "PendulumParams"]
