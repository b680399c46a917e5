"""Torso IMU feedback: the waist command turned against the IMU's measured roll and pitch (ours).

What it changes. The attitude compensation of Fig. 7 (eqs. 21-23) is a feed-forward: it turns
the waist by the equilibrium q0 and leaves it upright only as far as the compliant joints and the
plant follow. This extension adds a signal path from the waist IMU to the COM IK's torso target:
a :class:`TorsoImuFeedback` block between the attitude compensation and the COM IK turns the
commanded waist orientation against the IMU's roll and pitch, each through a first-order
low-pass, by a proportional gain per axis — the "feedback controllers based on the IMU for
improving the dynamical performance of the torso attitude control" that the paper's §3.5 leaves to
future work.

Why. Walking on the turning plates, the torso pitch followed −0.7° of bias plus 0.05 s × the
plate's pitch rate, none of it from the estimate; a gain of 1.28 about y (half the gain at which
the whole linearised loop about quiet standing goes unstable, 2.56, a 7.75 Hz waist mode:
``analysis.torso_feedback``) halves most torso peaks of the walking fault suite and keeps every
walked case of the walking families within ±5° (docs: extensions/torso-feedback). The roll gain
is left at 0: the roll stayed within its limits, and a roll gain at half its limit made the
forces of both controllers less regular on a training probe.

Where it acts: ``attitude.torso_orientation`` → ``torso_feedback`` → ``com_ik.torso_orientation``,
in the baseline runs too (the attitude compensation is not part of the admittance law).
"""

import dataclasses
import math

import numpy as np
from pydrake.systems.framework import LeafSystem_
from pydrake.systems.scalar_conversion import TemplateSystem

from coman_drake._internal.config import Config, Field
from coman_drake._internal.layout import Layout
from coman_drake._internal.systems import (
    BlockAccessors,
    CheckPeriod,
    DeclareTickCache,
    DeclareTickOutput,
    DeclareTickUpdate,
    QuaternionProduct,
    ReadInput,
    ReadState,
    ScalarValue,
)
from coman_drake.extensions.base import Extension

#: Upper end of the accepted gain per axis (dimensionless); the full loop about quiet standing
#: goes unstable at 2.56 (pitch) and 4.43 (roll) with the walking controller
#: (``coman_drake.analysis.torso_feedback``).
FEEDBACK_GAIN_MAX = 5.0


@dataclasses.dataclass
class TorsoFeedbackParams(Config):
    """Settings of the torso IMU feedback (``controller.torso_feedback``).

    Attributes:
        gain_xy: [about x (roll), about y (pitch)], dimensionless: a slow waist error is reduced
            by 1/(1 + k) where the joints follow the command.
        filter_hz: cut-off of the first-order low-pass on the measured roll and pitch, Hz.
    """

    gain_xy: list[float] = Field([0.0, 1.28], "", f"[0, {FEEDBACK_GAIN_MAX:g}]", size=2)
    filter_hz: float = Field(5.0, "Hz", "(0, 100]")


#: The block's state: the filtered waist roll and pitch, rad.
_STATE = Layout(("rpy_filtered", 2, ("roll_filtered_rad", "pitch_filtered_rad")))
#: The tick vector: the new state, then the output quaternion.
_TICK = _STATE + Layout(("torso_orientation", 4))


@TemplateSystem.define("TorsoImuFeedback_")
def TorsoImuFeedback_(T):
    """TorsoImuFeedback templated on the scalar type T (float, AutoDiffXd)."""

    class Impl(BlockAccessors, LeafSystem_[T]):
        """The commanded waist orientation turned against the IMU's filtered roll and pitch.

        e_k = e_{k−1} + a (rpy_k − e_{k−1}), a = 1 − exp(−2π f_c T), e starting at 0; the output
        is the input quaternion turned, on the Σ_B side, by −k_x e_roll about x and then
        −k_y e_pitch about y: q = q_y(−k_y e_pitch) ⊗ q_x(−k_x e_roll) ⊗ q_in. Σ_B's axes are
        the estimated terrain's; for a correction of a few degrees on a plate tilted by α, the
        difference from turning about W's axes is of order (correction × α). A non-finite roll
        or pitch reading is held at its last filtered value (a sensor fault is data, DESIGN §7).

        Input ports:
            torso_orientation (4): the attitude compensation's waist orientation in Σ_B,
                quaternion [w, x, y, z] (eqs. 21-23).
            imu_rpy (3): waist roll, pitch, yaw in W, rad (yaw unused).

        Output ports (value of the current tick):
            torso_orientation (4): the turned waist orientation in Σ_B, quaternion [w, x, y, z].

        State: the filtered roll and pitch (2, rad), initially 0.

        Args:
            params: :class:`TorsoFeedbackParams`.
            period_s: the control period T, s.
        """

        def _construct(self, params: TorsoFeedbackParams = None, period_s: float = 0.001,
                       converter=None):
            LeafSystem_[T].__init__(self, converter)
            self._params = dataclasses.replace(params or TorsoFeedbackParams()).validate(
                "TorsoFeedbackParams")
            self._period_s = CheckPeriod(period_s)
            self._gain_xy = tuple(self._params.gain_xy)
            self._alpha = 1.0 - math.exp(-2.0 * math.pi * self._params.filter_hz
                                         * self._period_s)
            if T is float:
                self._cos, self._sin = math.cos, math.sin
            else:
                self._cos, self._sin = np.cos, np.sin
            self._torso = self.DeclareVectorInputPort("torso_orientation", 4)
            self._imu_rpy = self.DeclareVectorInputPort("imu_rpy", 3)
            self._state_index = self.DeclareDiscreteState(_STATE.size)
            self._tick = DeclareTickCache(self, "tick", _TICK.size, self._CalcTick, T)
            DeclareTickOutput(self, "torso_orientation", self._tick,
                              *_TICK.Slice("torso_orientation"))
            DeclareTickUpdate(self, self._period_s, self._tick, self._state_index, 0,
                              _STATE.size)

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other._params, other._period_s, converter=converter)

        def state_names(self) -> tuple:
            """Names of the discrete state entries: the filtered waist roll and pitch, rad."""
            return _STATE.scalar_names()

        def _CalcTick(self, context):
            quaternion = ReadInput(self._torso, context).tolist()
            rpy = ReadInput(self._imu_rpy, context).tolist()
            last = _STATE.Unpack(ReadState(context, self._state_index).tolist()).rpy_filtered
            # A non-finite reading is held at the last filtered value.
            e = [last[i] + self._alpha * (rpy[i] - last[i])
                 if math.isfinite(ScalarValue(rpy[i])) else last[i] for i in range(2)]
            half_x, half_y = -0.5 * self._gain_xy[0] * e[0], -0.5 * self._gain_xy[1] * e[1]
            turn = QuaternionProduct([self._cos(half_y), 0.0, self._sin(half_y), 0.0],
                                     [self._cos(half_x), self._sin(half_x), 0.0, 0.0])
            tick = _TICK.Pack(rpy_filtered=e,
                              torso_orientation=QuaternionProduct(turn, quaternion))
            return np.array(tick) if T is float else np.array(tick, dtype=object)

    return Impl


TorsoImuFeedback = TorsoImuFeedback_[None]

class TorsoFeedbackExtension(Extension):
    """The torso IMU feedback as an extension (module docstring)."""

    NAME = "torso_feedback"
    SETTINGS = TorsoFeedbackParams

    def CommandTorso(self, loop):
        """The waist command through a :class:`TorsoImuFeedback` (where a gain is above 0)."""
        if max(self.settings.gain_xy) <= 0.0:
            return
        feedback = loop.AddSystem("torso_feedback", TorsoImuFeedback(self.settings,
                                                                     loop.period_s))
        loop.builder.Connect(loop.signals["torso_orientation"],
                             feedback.GetInputPort("torso_orientation"))
        loop.builder.Connect(loop.coman.sensor("imu_rpy"), feedback.GetInputPort("imu_rpy"))
        loop.signals["torso_orientation"] = feedback.GetOutputPort("torso_orientation")


__all__ = ["FEEDBACK_GAIN_MAX", "TorsoFeedbackExtension", "TorsoFeedbackParams", "TorsoImuFeedback",
           "TorsoImuFeedback_"]
