"""Paper-style figures (matplotlib, Agg backend; every axis labelled with its unit): the runs'
(:mod:`.experiments`: Figs. 3, 8-18 style), the linearised analysis' (:mod:`.analysis`) and those
of many runs (:mod:`.families`: envelopes, the fault suite, the walking families).
"""

import matplotlib

matplotlib.use("Agg")  # before anything imports pyplot: the figures render off screen

from coman_drake.plotting.analysis import (  # noqa: E402
    PlotFullLoopGainMap,
    PlotReleaseFit,
    PlotStabilityMaps,
    PlotSupportPhaseModes,
    PlotTorsoFeedbackLimits,
)
from coman_drake.plotting.experiments import PlotExperiment, PlotSysId, PlotWalking  # noqa: E402
from coman_drake.plotting.families import (  # noqa: E402
    PlotEnvelopeCurves,
    PlotEnvelopeMap,
    PlotFaultSuite,
    PlotWalkingFamily,
    PlotWalkingRates,
)

__all__ = ["PlotEnvelopeCurves", "PlotEnvelopeMap", "PlotExperiment", "PlotFaultSuite",
           "PlotFullLoopGainMap", "PlotReleaseFit", "PlotStabilityMaps", "PlotSupportPhaseModes",
           "PlotSysId", "PlotTorsoFeedbackLimits", "PlotWalking", "PlotWalkingFamily",
           "PlotWalkingRates"]
