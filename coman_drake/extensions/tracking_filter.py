"""Tracking filter on α̂: a critically damped second-order filter in place of the first-order
low-pass of §2.2 (ours).

What it changes. The estimator's filter on α̂ (paper §2.2, the first-order low-pass at
``terrain.cutoff_hz``) becomes, per axis, the tracking filter

    y' = v + 2ω (α̂ − y),   v' = ω² (α̂ − y),                                  (T1)

critically damped, with ω = 2π f_c / √(3 + √10) so that its −3 dB point is the paper's cut-off
f_c (|H(ju)|² = (4u² + 1)/(1 + u²)² = 1/2 at u² = 3 + √10), discretised by semi-implicit Euler
at the control period. It follows a ramp of α̂ without lag, where the first-order filter lags by
1/(2π f_c) (32 ms at 5 Hz), and overshoots a step by 13.5 %.

Why. On a turning plate the first-order filter's lag was most of the estimate's error in the
walking runs (docs: extensions/tracking-filter).

Where it acts: inside the terrain estimator, as its ``inclination_filter`` strategy. It adds the
rate v (rad/s, per axis) to the estimator's state.
"""

import math

from coman_drake._internal.layout import Layout
from coman_drake.extensions.base import Extension
from coman_drake.stabilizer.terrain_estimator import FirstOrderLowPass

#: ω/ω_c of the critically damped tracking filter whose −3 dB point is at ω_c:
#: |H(ju)|² = (4u² + 1)/(1 + u²)² = 1/2 at u² = 3 + √10.
BANDWIDTH_RATIO = math.sqrt(3.0 + math.sqrt(10.0))


class TrackingFilter(FirstOrderLowPass):
    """Eq. T1 per axis at the control period (module docstring).

    State: ``alpha_hat_rate`` (2), the filter's rate v, rad/s.

    Args:
        cutoff_hz: [about x, about y], the −3 dB points, Hz (the paper's cut-offs).
        period_s: the control period T, s.
    """

    STATE = Layout(("alpha_hat_rate", 2))

    def __init__(self, cutoff_hz, period_s):
        super().__init__(cutoff_hz, period_s)
        self.period_s = float(period_s)
        self.omega = tuple(2.0 * math.pi * f / BANDWIDTH_RATIO for f in cutoff_hz)

    def Step(self, filtered, alpha_hat, state):
        """(the new y, {"alpha_hat_rate": the new v}): semi-implicit Euler of eq. T1."""
        dt = self.period_s
        out, rates = [], []
        for a in (0, 1):
            w, e = self.omega[a], alpha_hat[a] - filtered[a]
            rate = state.alpha_hat_rate[a] + dt * w * w * e  # v' = ω²(α̂ − y)
            out.append(filtered[a] + dt * (rate + 2.0 * w * e))  # y' = v + 2ω(α̂ − y)
            rates.append(rate)
        return out, {"alpha_hat_rate": rates}


class TrackingFilterExtension(Extension):
    """The tracking filter as an extension: the estimator's ``inclination_filter`` at the
    paper's cut-offs (``controller.terrain.cutoff_hz``) as its −3 dB points.
    """

    NAME = "tracking_filter"

    def TerrainStrategies(self, loop) -> dict:
        """The filter on α̂: eq. T1."""
        return {"inclination_filter": TrackingFilter(loop.scenario.controller.terrain.cutoff_hz,
                                                     loop.period_s)}


__all__ = ["BANDWIDTH_RATIO", "TrackingFilter", "TrackingFilterExtension"]
