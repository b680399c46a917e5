"""COM filter: the COM the admittance law measures through a low-pass, and q0 compared with it
through the same low-pass (ours).

What it changes. Two things, with one cut-off f_c:

- a :class:`~coman_drake.stabilizer.filters.LowPassFilter` (first-order, at f_c) between the
  sensors' ``com_B`` (the COM from the IMU and the link-side encoders, in Σ_B) and the
  admittance law's ``com_measured``, from which the measured form of eq. 5 takes q and q̇;
- with ``match_equilibrium``, the same low-pass on q0 where eq. 5 compares it with that
  measurement (:class:`MatchedEquilibrium`, the admittance block's ``equilibrium_match``):

      θ_d = q0 + ((K_s − K_d)/K_s)(q − q0_m) + ((B_d − B)/K_s)(q̇0_m − q̇) − τ_g/K_s,    (C1)

  q0_m the filtered q0 and q̇0_m its backward difference (eq. 5 with q0 = q0_m where it meets
  the filtered measurement, and q0 itself where it does not).

Why. In single support the stance foot rocks heel to toe; the measured q (the COM in Σ_B, whose
origin is on the soles) moves with it and, unfiltered, θ_d pushed the rocking on: on a constant
−12° slope the robot fell within its first step, with 10 Hz within three, with 3 Hz it walks on
−20°. With q0 raw, the filter's lag behind the pattern's sway was read as a deviation and the
law acted on it; C1 gives both sides of each deviation the same delay. The 3 Hz cut-off was
checked on the walking training family against 2, 4.5 and 6 Hz (docs: extensions/com-filter and
the decision records).

Where it acts: ``sensors.com_B`` (after the stance anchor, when both are on) → ``com_filter`` →
``admittance.com_measured``, and inside the admittance block; only where the law reads the
measured COM (the measured forms, enabled): not in the no-stabiliser baseline.
"""

import dataclasses
import math

from coman_drake._internal.config import Config, Field
from coman_drake._internal.layout import Layout
from coman_drake.extensions.base import Extension
from coman_drake.stabilizer.filters import LowPassFilter


@dataclasses.dataclass
class ComFilterParams(Config):
    """Settings of the COM filter (``controller.com_filter``).

    Attributes:
        cutoff_hz: f_c, the cut-off of the COM's low-pass (and of q0's), Hz.
        match_equilibrium: compare q0 through the same low-pass (eq. C1).
    """

    cutoff_hz: float = Field(3.0, "Hz", "(0, 100]")
    match_equilibrium: bool = Field(True)


class MatchedEquilibrium:
    """The admittance block's ``equilibrium_match`` strategy: q0 through the first-order
    low-pass q0_m ← q0_m + a (q0 − q0_m), a = 1 − exp(−2π f_c T), and eq. C1.

    State: ``q0_matched`` (2), q0_m, rad.

    Args:
        cutoff_hz: f_c, Hz.
        period_s: the control period T, s.
    """

    PART = "q0_matched"
    STATE = Layout((PART, 2))

    def __init__(self, cutoff_hz: float, period_s: float):
        self.gain = 1.0 - math.exp(-2.0 * math.pi * cutoff_hz * period_s)

    def Previous(self, state, k):
        """q0_m of the last tick, axis k."""
        return state.q0_matched[k]

    def Filter(self, q0, previous):
        """This tick's q0_m from q0 and the last q0_m."""
        return previous + self.gain * (q0 - previous)

    def Theta(self, c, q0, q0_m, q, q0_dot, q_dot, alpha, mgl, sin):
        """Eq. C1 for one axis (``c``: ``admittance_law.Eq5Coefficients``)."""
        _, c_q, c_v, inv_Ks = c
        tau_g = mgl * sin(q + alpha)  # eq. 13
        # eq. 5 as q0 + c_q (q − q0_m) + ...: c_q0 + c_q = 1
        return q0 + c_q * (q - q0_m) + c_v * (q0_dot - q_dot) - tau_g * inv_Ks


class ComFilterExtension(Extension):
    """The COM filter as an extension (module docstring)."""

    NAME = "com_filter"
    SETTINGS = ComFilterParams

    def AdmittanceStrategies(self, loop) -> dict:
        """The matched equilibrium, where the measured form runs and ``match_equilibrium``."""
        if self.settings.match_equilibrium and loop.admittance_params.form() == "measured":
            return {"equilibrium_match": MatchedEquilibrium(self.settings.cutoff_hz,
                                                            loop.period_s)}
        return {}

    def ConditionMeasurements(self, loop):
        """``com_B`` through the low-pass, where the law reads the measured COM."""
        if not loop.admittance_params.reads_measured_com():
            return
        low_pass = loop.AddSystem("com_filter", LowPassFilter(3, self.settings.cutoff_hz,
                                                              loop.period_s))
        loop.builder.Connect(loop.signals["com_B"], low_pass.get_input_port())
        loop.signals["com_B"] = low_pass.get_output_port()


__all__ = ["ComFilterExtension", "ComFilterParams", "MatchedEquilibrium"]
