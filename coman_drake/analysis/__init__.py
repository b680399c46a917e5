"""Linearised stability of the stabiliser, by topic.

Closed loops here are difference equations x(i+1) = f(x(i)): every block updates once per control
period T with the same period (DESIGN.md §3), so one call of ``EvalUniquePeriodicDiscreteUpdate`` is
one tick of the whole loop. They are linearised by AutoDiff of that update on ``ToAutoDiffXd()`` of
the diagram (DESIGN.md §6; Drake's ``Linearize`` refuses several discrete state groups) and
cross-checked by central finite differences. An eigenvalue z of the one-tick map corresponds to the
continuous pole s = log(z)/T; the loop is stable when the spectral radius max|z| is below 1.

The modules:

- :mod:`.reduced_model`: the 1-DOF compliant pendulum of Fig. 2 (``ReducedPendulum``).
- :mod:`.reduced_loop`: ``MakeReducedLoop`` (pendulum + ``AdmittanceController`` + an optional
  sensor delay, :mod:`.delay_line`) and ``ReducedEigenvalues`` beside the poles of the desired
  spring-damper I s² + B_d s + K_d = 0 (eq. 3), z = exp(s T).
- :mod:`.state`, :mod:`.linearization`: a diagram's discrete state as one vector with its names
  (each block's ``state_names()``), the one-tick Jacobian (AutoDiff and finite differences) and
  the fixed point it is taken at.
- :mod:`.stability_maps`: spectral radius over (K_d, B_d) per period and delay (figures in
  :func:`coman_drake.plotting.PlotStabilityMaps`).
- :mod:`.wrong_action`: Fig. 5's argument (steering q0 by the foot inclination during
  under-actuation) as the spectral radius of a small linear model.
- :mod:`.full_loop`: the whole closed loop of Fig. 7 (plant, sensors, SEA, every block; 117
  states with the package defaults: each block's ``state_names()``) at quiet standing:
  ``QuietStanding``, ``LinearizeFullLoop`` (AutoDiff beside ``LinearizeFullLoopFD``),
  ``NeutralDirections``, ``FullLoopModes``; ``FullLoopGainMap`` (its spectral radius over a
  (K_d, B_d) grid, beside a gains sweep).
- :mod:`.support_phases`: ``SupportPhaseModes``, the walking law's slowest mode per support
  phase (both feet; one foot with the identified one-foot stiffness and damping, the paper's
  law or its action scaled by an authority) and the one-foot authority that returns the loop
  to rest fastest.
- :mod:`.release`: ``FitReleaseDamping``, a simulated release fitted with ``FitPolePair``
  beside the linearisation's prediction and the reduced model's (figure:
  :func:`coman_drake.plotting.PlotReleaseFit`).

What it shows (1 ms; tests/analysis/ checks these against hand calculations of the loop): with eq.
1's damper across the spring (the ``ReducedPendulum`` default) the consistent and measured forms are
stable at the standing gains (0.9973 per tick on both axes) and about y at the walking gains, but
not about x at the walking gains (B_d = 400: a growing ~350 Hz pair, 1.0056); their slow poles sit
near the spring-damper with B_d − B rather than B_d, because eq. 5 leaves out eq. 1's B θ̇_d. With
the damper on the link (the model eq. 5 inverts exactly) both gain sets are stable and the poles
converge to eq. 3's as T → 0. The literal form (eqs. 10-11) grows at ~5 1/s whatever the period; the
consistent form does not survive one tick of sensor delay, the measured form survives five. The full
loop's figures are in the documentation (docs: stability).
"""

from coman_drake.analysis.common import (
    ANKLE_HEIGHT_M,
    EDGE_DISTANCE_M,
    MAP_DELAYS_TICKS,
    MAP_PERIODS_S,
    STANDING_GAINS,
    WALKING_GAINS,
)
from coman_drake.analysis.delay_line import DelayLine, DelayLine_
from coman_drake.analysis.full_loop import (
    FULL_LOOP_FD_STEP,
    NEUTRAL_TOL,
    FormatModes,
    FullLoopModes,
    LinearizeFullLoop,
    LinearizeFullLoopFD,
    NeutralDirections,
    QuietStanding,
)
from coman_drake.analysis.linearization import (
    CopyPdControllerGains,
    Equilibrium,
    LinearizeDiscrete,
    LinearizeDiscreteFD,
)
from coman_drake.analysis.reduced_loop import (
    AxisBlocks,
    ContinuousEquivalent,
    DesiredPoles,
    MakeReducedLoop,
    ReducedEigenvalues,
)
from coman_drake.analysis.release import FitPolePair, FitReleaseDamping
from coman_drake.analysis.stability_maps import MAP_GRIDS, StabilityMap
from coman_drake.analysis.state import GetDiscreteState, SetDiscreteState, StateAxes, StateLabels
from coman_drake.analysis.support_phases import (
    ONE_FOOT_DAMPING_NMS_PER_RAD,
    ONE_FOOT_STIFFNESS_NM_PER_RAD,
    SupportPhaseModes,
)
from coman_drake.analysis.torso_feedback import (
    FEEDBACK_GAIN_MAX,
    GAIN_MARGIN,
    StandingLoopScenario,
    TorsoFeedbackGainLimit,
    TorsoFeedbackRadius,
)
from coman_drake.analysis.wrong_action import FootTiltParams, MakeFootTiltLoop, WrongActionSpectralRadius

__all__ = [
    "ANKLE_HEIGHT_M", "AxisBlocks", "ContinuousEquivalent", "CopyPdControllerGains", "DelayLine",
    "DelayLine_", "DesiredPoles", "EDGE_DISTANCE_M", "Equilibrium", "FULL_LOOP_FD_STEP",
    "FitPolePair", "FitReleaseDamping", "FootTiltParams", "FormatModes", "FullLoopModes",
    "GetDiscreteState", "LinearizeDiscrete", "LinearizeDiscreteFD", "LinearizeFullLoop",
    "LinearizeFullLoopFD", "MAP_DELAYS_TICKS", "MAP_GRIDS", "MAP_PERIODS_S", "MakeFootTiltLoop",
    "MakeReducedLoop", "NEUTRAL_TOL", "NeutralDirections", "ONE_FOOT_DAMPING_NMS_PER_RAD",
    "ONE_FOOT_STIFFNESS_NM_PER_RAD", "QuietStanding", "ReducedEigenvalues",
    "SetDiscreteState", "STANDING_GAINS", "StabilityMap", "StateAxes", "StateLabels",
    "SupportPhaseModes", "FEEDBACK_GAIN_MAX", "GAIN_MARGIN", "StandingLoopScenario",
    "TorsoFeedbackGainLimit", "TorsoFeedbackRadius", "WALKING_GAINS", "WrongActionSpectralRadius",
]
