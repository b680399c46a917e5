"""An example stabiliser written outside the package: an ankle strategy on the IMU's pitch.

It keeps the waist upright in space, in the sagittal plane, by turning the ankles: with e the
waist's pitch (the IMU's) from its reading when the run starts (the standing pose leans the waist
by about −1.2°), each tick

    z(k+1) = clip(z(k) + T · (k_i · e(k) − leak · z(k)), ±Δq_max),
    Δq(k) = clip(z(k) + k_p · e(k), ±Δq_max),

and the joint references are the standing pose with Δq added to both ``*AnkSag`` joints. With a
foot flat on the plate, turning the ankle by +Δq turns the leg by −Δq relative to the foot (the
foot is the joint's child), so a waist pitched forward is answered by a positive offset. The
lateral plane is left alone: with both feet on the plate and the hips held, turning both ankles'
roll joints closes a four-bar linkage against itself rather than tilting the body.

Selected by its import path, ``controller.kind: ankle_strategy:AnkleStrategy`` (with this folder on
the path, as it is for a notebook here and the Dask workers it starts), without editing
``coman_drake``: see ``05_bring_your_own_stabilizer.ipynb``.
"""

import dataclasses

import numpy as np
from pydrake.systems.framework import LeafSystem_
from pydrake.systems.scalar_conversion import TemplateSystem

from coman_drake import LEG_JOINT_NAMES
from coman_drake._internal.config import Config, Field
from coman_drake.controllers import Stabilizer

#: Indices of the two sagittal ankle joints in the 12 references.
ANKLE_PITCH = (LEG_JOINT_NAMES.index("LAnkSag"), LEG_JOINT_NAMES.index("RAnkSag"))


@dataclasses.dataclass
class AnkleStrategyParams(Config):
    """The ankle strategy's settings.

    Attributes:
        proportional: k_p, ankle offset per radian of waist pitch, rad/rad.
        gain_per_s: k_i, the rate at which the offset integrates the waist's pitch, 1/s.
        leak_per_s: the integral's leak towards zero, 1/s (0: a pure integrator).
        offset_max_rad: the largest ankle offset, rad.
    """

    proportional: float = Field(0.5, "rad/rad", "[0, 2]")
    gain_per_s: float = Field(0.5, "1/s", "[0, 50]")
    leak_per_s: float = Field(0.0, "1/s", "[0, 10]")
    offset_max_rad: float = Field(0.35, "rad", "(0, 0.6]")


@TemplateSystem.define("AnklePitchStrategy_")
def AnklePitchStrategy_(T):
    """Scalar-templated AnklePitchStrategy."""

    class Impl(LeafSystem_[T]):
        """Input ``imu_rpy`` (3, rad); outputs ``joint_position_reference`` (12, rad) and
        ``ankle_offset`` (1, rad, Δq); state [z, pitch at the start] (rad), z updated every
        ``period_s``, the start's pitch set by an initialization event.
        """

        def _construct(self, params, period_s, standing_q, converter=None):
            LeafSystem_[T].__init__(self, converter)
            self._params, self._period = params, float(period_s)
            self._standing = np.asarray(standing_q, dtype=float).reshape(12)
            self._imu = self.DeclareVectorInputPort("imu_rpy", 3)
            state = self.DeclareDiscreteState(2)
            self.DeclarePeriodicDiscreteUpdateEvent(self._period, 0.0, self._Update)
            self.DeclareInitializationDiscreteUpdateEvent(self._Initialize)
            depends = {self.discrete_state_ticket(state), self._imu.ticket()}
            self.DeclareVectorOutputPort("joint_position_reference", 12, self._CalcReference,
                                         prerequisites_of_calc=depends)
            self.DeclareVectorOutputPort("ankle_offset", 1, self._CalcOffset,
                                         prerequisites_of_calc=depends)

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other._params, other._period, other._standing,
                            converter=converter)

        def _Clip(self, value):
            limit = self._params.offset_max_rad
            return min(max(value, -limit), limit)

        def _Error(self, context):
            return self._imu.Eval(context)[1] - context.get_discrete_state_vector()[1]

        def _Offset(self, context):
            z = context.get_discrete_state_vector()[0]
            return self._Clip(z + self._params.proportional * self._Error(context))

        def _Initialize(self, context, state):
            state.get_mutable_vector().SetAtIndex(1, self._imu.Eval(context)[1])

        def _Update(self, context, state):
            p = self._params
            z = context.get_discrete_state_vector()[0]
            new = z + self._period * (p.gain_per_s * self._Error(context) - p.leak_per_s * z)
            state.get_mutable_vector().SetAtIndex(0, self._Clip(new))

        def _CalcReference(self, context, output):
            q = np.array([T(v) for v in self._standing])
            offset = self._Offset(context)
            for i in ANKLE_PITCH:
                q[i] = q[i] + offset
            output.SetFromVector(q)

        def _CalcOffset(self, context, output):
            output.SetFromVector(np.array([self._Offset(context)]))

    return Impl


AnklePitchStrategy = AnklePitchStrategy_[None]


class AnkleStrategy(Stabilizer):
    """The ankle strategy as a stabiliser kind (see the module docstring)."""

    NAME = "ankle_strategy"
    Params = AnkleStrategyParams
    DIAGNOSTICS = (("ankle", "ankle_offset"),)

    def Build(self, loop, params):
        """The strategy on the IMU's reading; returns its 12 joint references."""
        ankle = loop.AddSystem("ankle", AnklePitchStrategy(params, loop.period_s,
                                                           loop.start.standing_q))
        loop.builder.Connect(loop.Sensor("imu_rpy"), ankle.GetInputPort("imu_rpy"))
        return ankle.GetOutputPort("joint_position_reference")
