"""External disturbances: pushes at the waist (constant, ramped or impulsive)."""

import dataclasses
import typing

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.multibody.math import SpatialForce_
from pydrake.multibody.plant import ExternallyAppliedSpatialForce_
from pydrake.systems.framework import LeafSystem_
from pydrake.systems.scalar_conversion import TemplateSystem

from coman_drake._systems import CheckNumber

PUSH_SHAPES = ("constant", "ramp", "half_sine")


@dataclasses.dataclass
class Push:
    """A force applied to the waist body, in the world frame.

    Attributes:
        start_s: start time (s).
        duration_s: length of the push (s); the force is zero afterwards (released).
        force_N: peak force [fx, fy, fz] in the world frame (N).
        shape: ``constant`` (step on, step off), ``ramp`` (rises linearly over rise_s, then held
            until released) or ``half_sine`` (an impulsive push: sin(π (t − start)/duration)).
        rise_s: rise time of a ``ramp`` push (s).
        at_com: apply the force at the robot's COM in the standing pose (a point fixed in the
            waist); otherwise at ``point_in_waist_m``.
        point_in_waist_m: application point in the waist frame (m), used when ``at_com`` is off.
    """

    start_s: float = 1.0
    duration_s: float = 1.0
    force_N: typing.List[float] = dataclasses.field(default_factory=lambda: [0.0, 0.0, 0.0])
    shape: str = "constant"
    rise_s: float = 0.0
    at_com: bool = True
    point_in_waist_m: typing.List[float] = dataclasses.field(default_factory=lambda: [0.0, 0.0, 0.0])

    def validate(self, prefix: str = "Push"):
        """Raises ValueError naming the first field out of its accepted range."""
        if self.shape not in PUSH_SHAPES:
            raise ValueError(f"{prefix}.shape = {self.shape!r}: accepted values {list(PUSH_SHAPES)}")
        CheckNumber(prefix, "start_s", self.start_s, 0.0, unit="s")
        CheckNumber(prefix, "rise_s", self.rise_s, 0.0, unit="s")
        CheckNumber(prefix, "duration_s", self.duration_s, 0.0, lo_open=True, unit="s")
        for name, size, bound in (("force_N", 3, 1000.0), ("point_in_waist_m", 3, 1.0)):
            v = getattr(self, name)
            if len(v) != size or not all(np.isfinite(v)) or max(abs(x) for x in v) > bound:
                raise ValueError(f"{prefix}.{name} = {v!r}: need {size} finite numbers within "
                                 f"±{bound}")

    def magnitude(self, t: float) -> float:
        """The fraction (0..1) of the peak force applied at time ``t`` (s)."""
        tau = t - self.start_s
        if tau < 0.0 or tau >= self.duration_s:
            return 0.0
        if self.shape == "constant":
            return 1.0
        if self.shape == "ramp":
            return 1.0 if self.rise_s <= 0.0 else min(1.0, tau / self.rise_s)
        return float(np.sin(np.pi * tau / self.duration_s))


@TemplateSystem.define("PushDisturbance_")
def PushDisturbance_(T):
    """Scalar-templated PushDisturbance."""

    class Impl(LeafSystem_[T]):
        """Applies a sum of :class:`Push` forces to one body.

        Outputs ``spatial_forces`` (abstract list of ExternallyAppliedSpatialForce, for the
        plant's ``applied_spatial_force`` input) and ``push_force`` (3, N, world frame; summed).
        Pushes acting at different points are applied separately.
        """

        def _construct(self, body_index, pushes=(), com_in_body_m=(0.0, 0.0, 0.0),
                       converter=None):
            LeafSystem_[T].__init__(self, converter)
            self._body_index = body_index
            self._pushes = list(pushes)
            for i, p in enumerate(self._pushes):
                p.validate(f"pushes[{i}]")
            self._com_in_body_m = np.asarray(com_in_body_m, dtype=float)
            self.DeclareAbstractOutputPort(
                "spatial_forces",
                lambda: AbstractValue.Make([ExternallyAppliedSpatialForce_[T]()]),
                self._calc_forces)
            self.DeclareVectorOutputPort("push_force", 3, self._calc_sum)

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other._body_index, other._pushes, other._com_in_body_m,
                            converter=converter)

        def _time(self, context):
            t = context.get_time()
            return float(t.value()) if hasattr(t, "value") else float(t)

        def _calc_forces(self, context, output):
            t = self._time(context)
            forces = []
            for p in self._pushes:
                s = p.magnitude(t)
                f = ExternallyAppliedSpatialForce_[T]()
                f.body_index = self._body_index
                f.p_BoBq_B = self._com_in_body_m if p.at_com else np.asarray(p.point_in_waist_m)
                f.F_Bq_W = SpatialForce_[T](np.zeros(3), s * np.asarray(p.force_N, dtype=float))
                forces.append(f)
            output.set_value(forces)

        def _calc_sum(self, context, output):
            t = self._time(context)
            total = np.zeros(3)
            for p in self._pushes:
                total += p.magnitude(t) * np.asarray(p.force_N, dtype=float)
            output.SetFromVector(total)

    return Impl


#: Float instantiation: ``PushDisturbance(body_index, pushes, com_in_body_m)``.
PushDisturbance = PushDisturbance_[None]

__all__ = ["PUSH_SHAPES", "Push", "PushDisturbance", "PushDisturbance_"]
