"""The DCM stabiliser's blocks (LIPM/DCM with whole-body admittance, after Caron, Kheddar and
Tempier, ICRA 2019, and Englsberger et al., IEEE T-RO 2015), each a LeafSystem at the control
period: the estimator of the COM and the DCM in a gravity-aligned frame
(:mod:`~coman_drake.controllers.dcm.estimator`).
"""

from coman_drake.controllers.dcm.estimator import DcmEstimator, DcmEstimator_, DcmEstimatorParams

__all__ = ["DcmEstimator", "DcmEstimatorParams", "DcmEstimator_"]
