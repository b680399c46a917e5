"""One-foot authority: the admittance law acts in full in double support and with a reduced
authority on one foot (ours).

What it changes. Eq. 5's K_s and B are the robot's identified on both feet (Fig. 3). With this
strategy the admittance block reads the walking pattern's planned weight share w on the left
sole and scales its action about the equilibrium per axis,

    θ_d = q0 + g (θ_d − q0),   g = g_ss + (1 − g_ss)(1 − |2w − 1|),                      (A1)

full in double support (w = ½), g_ss on one foot (w = 0 or 1).

Why. On one foot the lateral stiffness is a quarter of Fig. 3's and the sagittal under half, and
with the full law the walking scenarios fell on the changing slopes. The shipped g_ss per axis,
[0.20, 0.34], is the authority that returns the walking law's one-foot loop to rest fastest on
the reduced model of Fig. 2 with the one-foot stiffness and damping identified on the walking
training baselines (``analysis.support_phases.SupportPhaseModes``; docs:
extensions/support-authority).

Where it acts: inside the admittance block, as its ``support_gain`` strategy, with the input
``support_weight_l`` from the walking pattern; walking only, measured forms only (not in the
no-stabiliser baseline).
"""

import dataclasses
import math

from coman_drake._internal.config import Config, Field
from coman_drake._internal.systems import ScalarValue
from coman_drake.extensions.base import Extension


@dataclasses.dataclass
class SupportAuthorityParams(Config):
    """Settings of the one-foot authority (``controller.support_authority``).

    Attributes:
        authority_xy: g_ss [about x, about y], the law's authority on one foot (eq. A1).
    """

    authority_xy: list[float] = Field([0.20, 0.34], "", "[0, 1]", size=2)


class SupportAuthority:
    """The admittance block's ``support_gain`` strategy: eq. A1.

    Args:
        authority_xy: g_ss [about x, about y], each in [0, 1].
    """

    INPUTS = (("support_weight_l", 1),)

    def __init__(self, authority_xy):
        self.authority = tuple(float(g) for g in authority_xy)

    def Scale(self, theta, q0, inputs):
        """θ_d of eq. A1 from the law's θ_d, q0 and the planned weight share (``inputs``).

        A weight outside [0, 1] is clamped to it; a non-finite one counts as double support.
        """
        w = inputs["support_weight_l"][0]
        w_value = ScalarValue(w)
        if not math.isfinite(w_value):
            w = w_value = 0.5  # no usable support schedule: double support
        if w_value < 0.0:
            w = 0.0 * w
        elif w_value > 1.0:
            w = 0.0 * w + 1.0
        share = 2.0 * w - 1.0 if w_value >= 0.5 else 1.0 - 2.0 * w  # s = |2w − 1|
        g = [g_ss + (1.0 - g_ss) * (1.0 - share) for g_ss in self.authority]
        return [q0[k] + g[k] * (theta[k] - q0[k]) for k in range(2)]


class SupportAuthorityExtension(Extension):
    """The one-foot authority as an extension (module docstring)."""

    NAME = "support_authority"
    SETTINGS = SupportAuthorityParams
    WALKING_ONLY = True

    def AdmittanceStrategies(self, loop) -> dict:
        """The support gain, where a measured form runs and an authority is below 1."""
        if loop.admittance_params.reads_measured_com() and min(self.settings.authority_xy) < 1.0:
            return {"support_gain": SupportAuthority(self.settings.authority_xy)}
        return {}


__all__ = ["SupportAuthority", "SupportAuthorityExtension", "SupportAuthorityParams"]
