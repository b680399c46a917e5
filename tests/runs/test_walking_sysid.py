"""The per-support-phase identification from a walking log (runs/walking_sysid.py)."""

import numpy as np
import pytest

from coman_drake.runs.walking_sysid import IdentifySupportStiffness


def _log(K, B, c=(1.0, -2.0), period_s=0.005, duration_s=12.0):
    """A synthetic walking log: phases 0, 1, 0, 2 of 0.5 s each; per phase and axis the torque
    is K (θ_d − q) + B (θ̇_d − q̇) + c exactly.
    """
    t = np.arange(0.0, duration_s, period_s)
    phase = np.array([0, 1, 0, 2])[(t // 0.5).astype(int) % 4]
    rng = np.random.default_rng(3)
    theta_d = np.column_stack([0.05 * np.sin(2.1 * t + a) + 0.01 * np.sin(7.3 * t + b)
                               for a, b in rng.uniform(0, 6, (2, 2))])
    q = theta_d - np.column_stack([0.004 * np.sin(5.3 * t + 1.0), 0.006 * np.cos(3.7 * t)])
    deflection = theta_d - q
    rate = np.gradient(deflection, t, axis=0)
    tau = np.zeros_like(q)
    for name, values in (("double", (0,)), ("single", (1, 2))):
        m = np.isin(phase, values)
        tau[m] = deflection[m] * K[name] + rate[m] * B[name] + np.asarray(c)
    z = 0.33
    com_B = np.column_stack([z * np.tan(q[:, 1]), -z * np.tan(q[:, 0]), np.full(len(t), z)])
    return {"t": t, "support_phase": phase[:, None].astype(float), "resultant_torque": tau,
            "pendulum_angle": theta_d, "com_B": com_B}


def test_recovers_stiffness_and_damping_per_phase_and_axis():
    """A synthetic log's stiffness and damping are recovered per support phase and axis."""
    K = {"double": np.array([2800.0, 220.0]), "single": np.array([700.0, 95.0])}
    B = {"double": np.array([40.0, 3.0]), "single": np.array([60.0, 1.0])}
    result = IdentifySupportStiffness(_log(K, B), 1.0, 11.0, guard_s=0.02)
    for phase in ("double", "single"):
        for k, axis in enumerate("xy"):
            fit = result[phase][axis]
            assert fit["stiffness_Nm_per_rad"] == pytest.approx(K[phase][k], rel=1e-6)
            assert fit["damping_Nms_per_rad"] == pytest.approx(B[phase][k], rel=1e-4)
            assert fit["r2"] > 0.999999 and fit["samples"] > 100


def test_bad_windows_are_refused():
    """An empty or inverted window or a negative guard is refused, naming it."""
    log = _log({"double": np.ones(2), "single": np.ones(2)},
               {"double": np.zeros(2), "single": np.zeros(2)})
    with pytest.raises(ValueError, match="walk_end_s = 1.0: must exceed walk_start_s = 2.0"):
        IdentifySupportStiffness(log, 2.0, 1.0)
    with pytest.raises(ValueError, match="guard_s = -0.1"):
        IdentifySupportStiffness(log, 1.0, 5.0, guard_s=-0.1)
    with pytest.raises(ValueError, match="only 0 samples"):
        IdentifySupportStiffness(log, 0.6, 0.9, guard_s=0.2)
