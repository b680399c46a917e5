"""The robot's stiffness and damping per support phase, identified from a walking run.

The paper identifies K_s and B once, on both feet (Fig. 3; :mod:`coman_drake.runs.sysid`), and
eq. 5 uses them in every support phase. While walking, half of the time one foot carries the
robot. This module identifies the same two numbers per phase from a walking log, with the
measurement model of the law itself (eqs. 6-7 with the damper of Fig. 2): the resultant ground
torque about the Σ_B origin (eq. 24, the law's ``resultant_torque``) against the deflection of
the pendulum from its reference,

    τ = K_s (θ_d − q) + B (θ̇_d − q̇) + c,

by least squares over the samples of one support phase, per axis. θ_d is the law's
``pendulum_angle`` (the reference the COM IK realises), q the COM angle about the Σ_B origin
from the sensors' ``com_B`` (eq. 25 inverted), θ̇_d and q̇ their central differences; c absorbs
the static offset (gravity and the sag compensation's preload). A run without the stabiliser
(θ_d = q0 + the pattern's sway) is the cleanest source: θ_d is then a known, smooth excitation
that the identified robot does not answer.

The samples of each phase are the planned ones (the pattern's ``support_phase``) away from the
phase changes by ``guard_s`` (touch-down and lift-off transients are neither phase). This is an
identification of ours: its figures come from the training family's runs (docs: walking), never from the runs they
are evaluated on.
"""

import numpy as np

from coman_drake.runs.sysid import ComAngles

#: Support phases of the walking pattern's ``support_phase``: 0 both feet, 1 left, 2 right.
PHASES = {"double": (0,), "single": (1, 2)}


def IdentifySupportStiffness(log, walk_start_s: float, walk_end_s: float,
                             guard_s: float = 0.03) -> dict:
    """K_s and B per support phase and axis from a walking log.

    Args:
        log: a walking run's log (``RunExperiment``'s, or ``log.npz``): ``t``,
            ``support_phase``, ``resultant_torque``, ``pendulum_angle``, ``com_B``.
        walk_start_s: start of the window used, s (leave out the pattern's start ramp).
        walk_end_s: end of the window used, s (leave out the stop ramp).
        guard_s: samples within this time of a support-phase change are left out, s (>= 0).

    Returns:
        ``{phase: {axis: {"stiffness_Nm_per_rad", "damping_Nms_per_rad", "offset_Nm",
        "r2", "samples"}}}`` for phase in ``double``, ``single`` and axis in ``x``, ``y``.
    """
    if not walk_end_s > walk_start_s:
        raise ValueError(f"walk_end_s = {walk_end_s}: must exceed walk_start_s = {walk_start_s}")
    if not guard_s >= 0.0:
        raise ValueError(f"guard_s = {guard_s}: accepted range [0, inf) s")
    t = np.asarray(log["t"], dtype=float)
    phase = np.asarray(log["support_phase"]).reshape(-1).round().astype(int)
    tau = np.asarray(log["resultant_torque"], dtype=float)
    theta_d = np.asarray(log["pendulum_angle"], dtype=float)
    q = ComAngles(np.asarray(log["com_B"], dtype=float))
    changes = t[1:][np.diff(phase) != 0]
    near = np.zeros(len(t), dtype=bool)
    for tc in changes:
        near |= np.abs(t - tc) <= guard_s
    window = (t >= walk_start_s) & (t <= walk_end_s) & ~near
    out = {}
    for name, values in PHASES.items():
        mask = window & np.isin(phase, values)
        out[name] = {}
        for k, axis in enumerate("xy"):
            deflection = theta_d[:, k] - q[:, k]
            rate = np.gradient(deflection, t)
            finite = mask & np.isfinite(deflection) & np.isfinite(rate) & np.isfinite(tau[:, k])
            A = np.column_stack([deflection[finite], rate[finite], np.ones(finite.sum())])
            y = tau[finite, k]
            if len(y) < 10:
                raise ValueError(f"support phase {name!r}: only {len(y)} samples in "
                                 f"[{walk_start_s}, {walk_end_s}] s (need >= 10)")
            coef, *_ = np.linalg.lstsq(A, y, rcond=None)
            ss = float(np.sum((y - y.mean()) ** 2))
            r2 = 1.0 - float(np.sum((A @ coef - y) ** 2)) / ss if ss > 0 else 1.0
            out[name][axis] = {"stiffness_Nm_per_rad": float(coef[0]),
                               "damping_Nms_per_rad": float(coef[1]),
                               "offset_Nm": float(coef[2]), "r2": r2,
                               "samples": int(finite.sum())}
    return out


__all__ = ["IdentifySupportStiffness", "PHASES"]
