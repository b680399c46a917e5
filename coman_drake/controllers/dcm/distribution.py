"""The DCM stabiliser's wrench distribution: how the desired ZMP is shared between the feet.

One named rule, the lateral ratio (no QP): the left foot carries the share

    α = clamp((p_y − y_r) / (y_l − y_r), 0, 1)

of the weight m·g, the right foot 1 − α, where p is the desired ZMP and y_l, y_r the ankles'
lateral places in G. Each foot's COP (in its sole frame, about its ankle's projection) is the
ZMP's sagittal place relative to its ankle, and, on a foot that carries the whole weight
(α = 0 or 1), also its lateral place; each is clipped to the sole. The clipping begins exactly
where the DCM feedback's support box ends (``feedback.SupportBox`` with no margin), so the
feedback's clamp is this clipping and drives its anti-windup.
"""

import numpy as np
from pydrake.autodiffutils import AutoDiffXd
from pydrake.systems.framework import LeafSystem_
from pydrake.systems.scalar_conversion import TemplateSystem

from coman_drake._internal.systems import CheckNumber, ScalarValue

#: The outputs and their sizes.
OUTPUTS = (("left_share", 1), ("force_z_desired", 2), ("cop_desired_l", 2),
           ("cop_desired_r", 2))


def _Clip(value, lo, hi):
    return min(max(value, lo, key=ScalarValue), hi, key=ScalarValue)


def Distribute(zmp_G, ankles_G, weight_N, sole_x_range_m, sole_y_range_m):
    """The lateral-ratio rule (module docstring), any scalar type.

    Returns:
        (α, [f_l, f_r] N, COP_l (2, m), COP_r (2, m)): the COPs in each sole frame.
    """
    x = (ankles_G[0], ankles_G[3])
    y = (ankles_G[1], ankles_G[4])
    alpha = _Clip((zmp_G[1] - y[1]) / (y[0] - y[1]), 0.0, 1.0)  # α = (p_y − y_r)/(y_l − y_r)
    forces = [alpha * weight_N, (1.0 - alpha) * weight_N]
    cops = []
    for k, alone in ((0, ScalarValue(alpha) >= 1.0), (1, ScalarValue(alpha) <= 0.0)):
        cop_x = _Clip(zmp_G[0] - x[k], *sole_x_range_m)
        cop_y = (_Clip(zmp_G[1] - y[k], *sole_y_range_m) if alone else 0.0 * zmp_G[1])
        cops.append([cop_x, cop_y])
    return alpha, forces, cops[0], cops[1]


@TemplateSystem.define("WrenchDistribution_", T_list=[float, AutoDiffXd])
def WrenchDistribution_(T):
    """The wrench distribution, templated on the scalar type T (float, AutoDiffXd)."""

    class Impl(LeafSystem_[T]):
        """The desired ZMP shared between the feet (module docstring). No state.

        Input ports: ``zmp_desired_G`` (2, m), ``ankles_G`` (6, m: left, right ankle in G).

        Output ports: ``left_share`` (1: α), ``force_z_desired`` (2, N: [left, right]),
        ``cop_desired_l``, ``cop_desired_r`` (2 each, m, in each sole frame).

        Args:
            mass_kg: m, the robot's mass, kg (the model's).
            sole_x_range_m, sole_y_range_m: the sole's extent about its ankle's projection, m.
            gravity_m_s2: g, m/s².
        """

        def _construct(self, mass_kg, sole_x_range_m, sole_y_range_m, gravity_m_s2=9.81,
                       converter=None):
            LeafSystem_[T].__init__(self, converter)
            self._mass = CheckNumber("WrenchDistribution", "mass_kg", mass_kg, 0.0, 500.0,
                                     lo_open=True, unit="kg")
            self._gravity = float(gravity_m_s2)
            self._sole = (tuple(sole_x_range_m), tuple(sole_y_range_m))
            self._zmp = self.DeclareVectorInputPort("zmp_desired_G", 2)
            self._ankles = self.DeclareVectorInputPort("ankles_G", 6)
            for name, size in OUTPUTS:  # each output recomputes the rule (a few operations)
                self.DeclareVectorOutputPort(name, size, self._Output(name),
                                             prerequisites_of_calc={
                                                 self.all_input_ports_ticket()})

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other._mass, other._sole[0], other._sole[1],
                            other._gravity, converter=converter)

        def _Output(self, name):
            index = [n for n, _ in OUTPUTS].index(name)

            def calc(context, output):
                alpha, forces, cop_l, cop_r = Distribute(
                    self._zmp.Eval(context), self._ankles.Eval(context),
                    self._mass * self._gravity, *self._sole)
                value = ([alpha], forces, cop_l, cop_r)[index]
                output.SetFromVector(np.array(value, dtype=float if T is float else object))
            return calc

    return Impl


WrenchDistribution = WrenchDistribution_[None]


__all__ = ["Distribute", "OUTPUTS", "WrenchDistribution", "WrenchDistribution_"]
