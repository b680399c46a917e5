"""The torso IMU feedback's gain limit from the full closed loop (an extension's).

The torso feedback extension (``controller.torso_feedback.gain_xy``) closes a proportional loop
from the IMU's waist roll and pitch onto the waist command the attitude compensation gives
(``coman_drake.extensions.torso_feedback``). Through the compliant joints that loop has a
gain limit: above it, a waist mode of ≈ 8 Hz (pitch) or ≈ 13 Hz (roll) grows. This module finds
that limit on the whole linearised loop (``LinearizeFullLoop``: plant, sensors, SEA, every
Fig. 7 block) about quiet standing, per axis, by bisection on the spectral radius, and gives the
gain that leaves the textbook gain margin of 2 (6 dB) below it.

The quiet-standing loop is the walking scenario's controller without the walking pattern, on a
still, flat plate: ``StandingLoopScenario``. It is the loop of both feet; single support is
softer and is not linearised here.
"""

import copy

import numpy as np

from coman_drake.analysis.common import AxisIndex
from coman_drake.analysis.full_loop import LinearizeFullLoop
from coman_drake.extensions import EXTENSIONS
from coman_drake.extensions.torso_feedback import FEEDBACK_GAIN_MAX
from coman_drake.robot.platform import PlatformParams
from coman_drake.scenario import Scenario

#: Gain margin (dimensionless) the recommended gain keeps below the limit: 2, i.e. 6 dB.
GAIN_MARGIN = 2.0


def StandingLoopScenario(scenario: Scenario) -> Scenario:
    """The quiet-standing counterpart of a walking scenario, for the full-loop linearisation.

    A copy with the walking pattern and the extensions that act on it switched off
    (``walking.enabled``, and every walking-only extension: the swing-sole levelling, the
    one-foot authority, ...), the plate still and flat and no pushes or pendulum; every other
    controller field (gains, filters, the other extensions, the IMU torso feedback) is kept.
    """
    sc = copy.deepcopy(scenario)
    sc.walking.enabled = False
    sc.controller.extensions = [name for name in sc.controller.ActiveExtensions()
                                if not EXTENSIONS[name].WALKING_ONLY]
    sc.platform = PlatformParams()
    sc.pushes = []
    sc.pendulum = Scenario().pendulum
    return sc.validate()


def TorsoFeedbackRadius(scenario: Scenario, gain_xy, settle_s: float = 1.0) -> dict:
    """The full loop about quiet standing with the torso feedback's ``gain_xy``.

    Returns:
        ``spectral_radius`` (per tick, neutral modes excluded) and the dominant mode's
        ``frequency_hz`` and ``damping_ratio``.
    """
    sc = copy.deepcopy(scenario)
    sc.controller.torso_feedback.gain_xy = [float(g) for g in gain_xy]
    if "torso_feedback" not in sc.controller.ActiveExtensions():
        sc.controller.extensions = list(sc.controller.extensions) + ["torso_feedback"]
    sc.validate()
    result = LinearizeFullLoop(sc, settle_s=settle_s, h=None)
    mode = result["dominant_modes"][0]
    return {"spectral_radius": float(result["spectral_radius_excluding_neutral"]),
            "frequency_hz": float(mode.get("frequency_hz", np.nan)),
            "damping_ratio": float(mode.get("damping_ratio", np.nan))}


def TorsoFeedbackGainLimit(scenario: Scenario, axis: str, gain_max: float = FEEDBACK_GAIN_MAX,
                           tolerance: float = 0.05, settle_s: float = 1.0) -> dict:
    """The largest stable gain of one axis (the other axis' gain 0), by bisection.

    Args:
        scenario: a quiet-standing scenario (``StandingLoopScenario`` of a walking one).
        axis: ``"x"`` (roll) or ``"y"`` (pitch).
        gain_max: upper end of the search (the accepted range ends at 5).
        tolerance: width of the final bracket (dimensionless).
        settle_s: simulated time before each fixed point, s.

    Returns:
        ``axis``; ``limit`` (the bracket's midpoint; ``None`` if ``gain_max`` is still stable);
        ``bracket`` ([stable, unstable] gains); ``unstable_mode`` (frequency and damping ratio
        of the growing mode at the bracket's unstable end); ``recommended``
        (``limit / GAIN_MARGIN``, or ``gain_max / GAIN_MARGIN`` with no limit found);
        ``evaluations`` ([gain, spectral radius] per linearisation).
    """
    k = AxisIndex(axis)
    name = "xy"[k]
    if not 0.0 < gain_max <= FEEDBACK_GAIN_MAX:
        raise ValueError(f"gain_max = {gain_max}: accepted range (0, {FEEDBACK_GAIN_MAX:g}]")
    if not 0.0 < tolerance < gain_max:
        raise ValueError(f"tolerance = {tolerance}: accepted range (0, gain_max)")

    def Radius(gain):
        gains = [0.0, 0.0]
        gains[k] = gain
        return TorsoFeedbackRadius(scenario, gains, settle_s)

    evaluations = []
    top = Radius(gain_max)
    evaluations.append([gain_max, top["spectral_radius"]])
    if top["spectral_radius"] < 1.0:
        return {"axis": name, "limit": None, "bracket": [gain_max, None], "unstable_mode": None,
                "recommended": gain_max / GAIN_MARGIN, "evaluations": evaluations}
    lo, hi, mode = 0.0, gain_max, top
    while hi - lo > tolerance:
        mid = 0.5 * (lo + hi)
        r = Radius(mid)
        evaluations.append([mid, r["spectral_radius"]])
        if r["spectral_radius"] < 1.0:
            lo = mid
        else:
            hi, mode = mid, r
    limit = 0.5 * (lo + hi)
    return {"axis": name, "limit": limit, "bracket": [lo, hi],
            "unstable_mode": {"frequency_hz": mode["frequency_hz"],
                              "damping_ratio": mode["damping_ratio"]},
            "recommended": limit / GAIN_MARGIN, "evaluations": evaluations}


__all__ = ["FEEDBACK_GAIN_MAX", "GAIN_MARGIN", "StandingLoopScenario", "TorsoFeedbackGainLimit",
           "TorsoFeedbackRadius"]
