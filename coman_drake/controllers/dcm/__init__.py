"""The DCM stabiliser's blocks (LIPM/DCM with whole-body admittance, after Caron, Kheddar and
Tempier, ICRA 2019, and Englsberger et al., IEEE T-RO 2015), each a LeafSystem at the control
period: the estimator of the COM and the DCM in a gravity-aligned frame
(:mod:`~coman_drake.controllers.dcm.estimator`) the DCM feedback that gives the desired ZMP
(:mod:`~coman_drake.controllers.dcm.feedback`), the wrench distribution that shares it between
the feet (:mod:`~coman_drake.controllers.dcm.distribution`), foot damping with the vertical foot-force
difference control (:mod:`~coman_drake.controllers.dcm.foot_control`), the COM IK's targets from
G (:mod:`~coman_drake.controllers.dcm.targets`), and the kind that wires them
(:mod:`~coman_drake.controllers.dcm.kind`).
"""

from coman_drake.controllers.dcm.distribution import WrenchDistribution, WrenchDistribution_
from coman_drake.controllers.dcm.estimator import DcmEstimator, DcmEstimator_, DcmEstimatorParams
from coman_drake.controllers.dcm.feedback import DcmFeedback, DcmFeedback_, DcmFeedbackParams
from coman_drake.controllers.dcm.foot_control import (
    FootDamping,
    FootDamping_,
    FootDampingParams,
    ForceDifferenceControl,
    ForceDifferenceControl_,
    ForceDifferenceParams,
)

__all__ = ["DcmEstimator", "DcmEstimatorParams", "DcmEstimator_", "DcmFeedback",
           "DcmFeedbackParams", "DcmFeedback_", "FootDamping", "FootDampingParams", "FootDamping_",
           "ForceDifferenceControl", "ForceDifferenceControl_", "ForceDifferenceParams",
           "WrenchDistribution", "WrenchDistribution_"]
