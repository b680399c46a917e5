"""The controller of Fig. 7 (Li et al. 2016), one block per module, and our extensions.

The paper's blocks: :mod:`.terrain_estimator` (eqs. 14-20), :mod:`.admittance_controller`
(eqs. 10-13, 24, 25), :mod:`.attitude_compensation` (eqs. 21-23) and
:mod:`.com_inverse_kinematics` (the COM IK of the paper's ref. [8], its Newton solver in
:mod:`.com_ik_solver`); the walking-in-place pattern (:mod:`.gait`). Ours, not the paper's (each
module's docstring says so): :mod:`.sag_compensation` and :mod:`.filters`. Imports only
:mod:`coman_drake._internal` and :mod:`coman_drake.robot`.
"""
