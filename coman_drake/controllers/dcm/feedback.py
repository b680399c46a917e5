"""The DCM stabiliser's feedback law: the desired ZMP from the DCM's error, with proportional and
integral terms, the integral leaking and held while the ZMP is clamped to the support area.

With the DCM dynamics of the LIPM (Englsberger et al., IEEE T-RO 2015, eq. 5) ξ̇ = ω (ξ − p),
a target ξ_d at rest and e = ξ − ξ_d, the law

    p_d = ξ_d + (1 + k_ξ) e + k_i I,        I(k+1) = I(k) + T (e(k) − I(k)/τ_i),

gives ė = −ω k_ξ e − ω k_i I (for k_ξ, k_i > 0 a stable second-order error: s² + ω k_ξ s +
ω k_i). p_d is clamped to the support area (the box around both soles in G, shrunk by a margin):
a ZMP outside it cannot be produced. While an axis is clamped its integral is held
(anti-windup by conditional integration), so the integrator does not wind up against the edge.
"""

import dataclasses
import math

from pydrake.autodiffutils import AutoDiffXd
from pydrake.systems.framework import LeafSystem_
from pydrake.systems.scalar_conversion import TemplateSystem

from coman_drake._internal.config import Config, Field
from coman_drake._internal.systems import (
    CheckPeriod,
    DeclareTickCache,
    DeclareTickOutputs,
    DeclareTickUpdate,
    ReadInput,
    ReadState,
    ScalarValue,
    TickVector,
)

#: The outputs and their sizes, in the tick vector's order after the state (4).
OUTPUTS = (("zmp_desired_G", 2), ("zmp_clamped", 2), ("dcm_error_G", 2),
           ("dcm_integral_G", 2))


@dataclasses.dataclass
class DcmFeedbackParams(Config):
    """The DCM feedback's settings.

    Attributes:
        dcm_gain: k_ξ, the DCM error's gain beyond the LIPM's own 1 (dimensionless): the error
            decays at ω·k_ξ.
        integral_gain_per_s: k_i, the integral's gain, 1/s.
        integrator_time_constant_s: τ_i, the integral's leak time constant, s.
        support_margin_m: the clamp's margin inside the support area's edges, m.
    """

    dcm_gain: float = Field(1.0, "", "(0, 20]")
    integral_gain_per_s: float = Field(0.0, "1/s", "[0, 50]")
    integrator_time_constant_s: float = Field(10.0, "s", "(0, 1000]")
    support_margin_m: float = Field(0.01, "m", "[0, 0.05]")


def SupportBox(ankles_G, sole_x_range_m, sole_y_range_m, margin_m):
    """The box around both soles in G: ([x_min, x_max], [y_min, y_max]), m, from the ankles'
    places in G (6: left, right) and the sole's extent about its ankle's projection, shrunk by
    ``margin_m`` on every side (never past the midpoint between its edges).
    """
    xs = [ankles_G[0], ankles_G[3]]
    ys = [ankles_G[1], ankles_G[4]]
    box = []
    for lo, hi in ((min(xs, key=ScalarValue) + sole_x_range_m[0],
                    max(xs, key=ScalarValue) + sole_x_range_m[1]),
                   (min(ys, key=ScalarValue) + sole_y_range_m[0],
                    max(ys, key=ScalarValue) + sole_y_range_m[1])):
        margin = min(margin_m, 0.5 * ScalarValue(hi - lo))
        box.append((lo + margin, hi - margin))
    return box


@TemplateSystem.define("DcmFeedback_", T_list=[float, AutoDiffXd])
def DcmFeedback_(T):
    """The DCM feedback, templated on the scalar type T (float, AutoDiffXd)."""

    class Impl(LeafSystem_[T]):
        """The desired ZMP from the DCM error (module docstring).

        Input ports: ``dcm_G`` (2, m: ξ), ``dcm_target_G`` (2, m: ξ_d), ``ankles_G`` (6, m: the
        ankles in G, the estimator's).

        Output ports (the current tick's values): ``zmp_desired_G`` (2, m: p_d, clamped),
        ``zmp_clamped`` (2: 1 on an axis the clamp acted on), ``dcm_error_G`` (2, m: e),
        ``dcm_integral_G`` (2, m·s: I).

        Discrete state: the integral I [x, y], m·s, and the last desired ZMP [x, y], m, one
        periodic update every ``period_s``. A tick with a non-finite input (a lost reading
        upstream) holds I and repeats the last desired ZMP.

        Args:
            params: :class:`DcmFeedbackParams`.
            period_s: T, the control period, s.
            sole_x_range_m, sole_y_range_m: the sole's extent about its ankle's projection, m
                (``robot.model.SOLE_X_RANGE_M``, ``SOLE_Y_RANGE_M``).
        """

        def _construct(self, params, period_s, sole_x_range_m, sole_y_range_m,
                       converter=None):
            LeafSystem_[T].__init__(self, converter)
            params.validate("DcmFeedback")
            self._params, self._period_s = params, CheckPeriod(period_s)
            self._sole = (tuple(sole_x_range_m), tuple(sole_y_range_m))
            self._xi = self.DeclareVectorInputPort("dcm_G", 2)
            self._target = self.DeclareVectorInputPort("dcm_target_G", 2)
            self._ankles = self.DeclareVectorInputPort("ankles_G", 6)
            self._state = self.DeclareDiscreteState(4)  # [I (2), the last p_d (2)]
            size = 4 + sum(n for _, n in OUTPUTS)
            self._tick = DeclareTickCache(self, "tick", size, self._CalcTick, T)
            DeclareTickOutputs(self, self._tick, 4, OUTPUTS)
            DeclareTickUpdate(self, self._period_s, self._tick, self._state, 0, 4)

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other._params, other._period_s, other._sole[0], other._sole[1],
                            converter=converter)

        def state_names(self) -> tuple:
            """Names of the discrete state entries (m·s)."""
            return ("dcm_integral_x", "dcm_integral_y", "zmp_desired_x", "zmp_desired_y")

        def _CalcTick(self, context):
            p = self._params
            state = ReadState(context, self._state)
            integral = state[0:2]
            xi, target = ReadInput(self._xi, context), ReadInput(self._target, context)
            ankles = ReadInput(self._ankles, context)
            if not all(math.isfinite(ScalarValue(v)) for v in list(xi) + list(target)
                       + list(ankles)):  # a lost reading upstream: hold
                zeros = [0.0 * integral[0]] * 2
                return TickVector(list(integral) + list(state[2:4]) + list(state[2:4])
                                  + [0.0, 0.0] + zeros + list(integral), T)
            box = SupportBox(ankles, *self._sole, p.support_margin_m)
            error = xi - target
            zmp, clamped, new = [], [], []
            for k in range(2):
                wanted = (target[k] + (1.0 + p.dcm_gain) * error[k]
                          + p.integral_gain_per_s * integral[k])  # p_d = ξ_d + (1+k_ξ)e + k_i I
                lo, hi = box[k]
                hit = not ScalarValue(lo) <= ScalarValue(wanted) <= ScalarValue(hi)
                zmp.append(min(max(wanted, lo, key=ScalarValue), hi, key=ScalarValue))
                clamped.append(1.0 if hit else 0.0)
                # İ = e − I/τ_i, held while clamped (conditional integration: anti-windup)
                new.append(integral[k] if hit else integral[k] + self._period_s * (
                    error[k] - integral[k] / p.integrator_time_constant_s))
            values = list(new) + zmp + zmp + clamped + list(error) + list(integral)
            return TickVector(values, T)

    return Impl


DcmFeedback = DcmFeedback_[None]


__all__ = ["DcmFeedback", "DcmFeedbackParams", "DcmFeedback_", "OUTPUTS", "SupportBox"]
