import json

import numpy as np
import pytest

from coman_drake.runs.sysid import (
    ComAngles,
    FitDampedOscillation,
    FitLine,
    ResultantTorque,
    SysIdParams,
)


def test_fit_damped_oscillation_recovers_known_signal():
    """The damped-sinusoid fit recovers σ, ω_d and ζ of a synthetic signal."""
    t = np.arange(0, 3, 1e-3)
    sigma, omega = 0.65, 2 * np.pi * 1.4
    y = 0.01 + 0.02 * np.exp(-sigma * t) * np.cos(omega * t + 0.3)
    fit = FitDampedOscillation(t, y)
    assert fit["sigma_per_s"] == pytest.approx(sigma, rel=1e-3)
    assert fit["omega_d_radps"] == pytest.approx(omega, rel=1e-4)
    assert fit["damping_ratio"] == pytest.approx(sigma / np.hypot(sigma, omega), rel=1e-3)


def test_fit_line_and_angles():
    """FitLine returns slope/intercept; ComAngles inverts eq. (25)'s x = z tanθy, y = −z tanθx."""
    x = np.linspace(0, 1, 11)
    a, b, r2 = FitLine(x, 3 * x - 2)
    assert (a, b, r2) == pytest.approx((3, -2, 1))
    th = ComAngles(np.array([[0.35 * np.tan(0.1), -0.35 * np.tan(0.05), 0.35]]))
    np.testing.assert_allclose(th, [[0.05, 0.1]])


def test_resultant_torque_eq24():
    """Eq. (24) sums both sensor torques and r × f about the Σ_B origin (x, y components)."""
    wl = np.array([[0.1, 0.2, 0.3, 1.0, 2.0, 70.0]])
    wr = np.array([[-0.1, 0.05, 0.0, 0.5, -1.0, 80.0]])
    pl, pr = np.array([[0.01, 0.07, 0.025]]), np.array([[0.0, -0.07, 0.025]])
    expected = (wl[0, :3] + wr[0, :3] + np.cross(pl[0], wl[0, 3:]) + np.cross(pr[0], wr[0, 3:]))
    np.testing.assert_allclose(ResultantTorque(wl, wr, pl, pr)[0], expected[:2])


def test_sysid_params_validation():
    """Bad identification parameters name the field."""
    with pytest.raises(ValueError, match="ramp_s"):
        SysIdParams(ramp_s=-1).validate()
    with pytest.raises(ValueError, match="force_x_axis_N"):
        SysIdParams(force_x_axis_N=0).validate()


def test_identified_figures_match_paper(sysid_result):
    """Identified as in Fig. 3: K within 15 % of 2822/217 N·m/rad, ζ within 30 % of 0.27/0.072."""
    m = sysid_result["metrics"]
    assert m["stiffness_x_Nm_per_rad"] == pytest.approx(2822, rel=0.15)
    assert m["stiffness_y_Nm_per_rad"] == pytest.approx(217, rel=0.15)
    assert m["damping_ratio_x"] == pytest.approx(0.27, rel=0.30)
    assert m["damping_ratio_y"] == pytest.approx(0.072, rel=0.30)
    assert m["stiffness_x_fit_r2"] > 0.95 and m["stiffness_y_fit_r2"] > 0.95
    # The pushes really deflect the robot and the releases really oscillate.
    assert m["max_deflection_y_rad"] > 0.01 and m["max_deflection_x_rad"] > 1e-3
    assert m["release_amplitude_y_rad"] > 0.005


def test_cli_sysid_writes_outputs(tmp_path, sysid_result, monkeypatch):
    """`coman-drake sysid --out DIR` writes metrics.json (required keys), log.npz and sysid.png."""
    from coman_drake import cli
    from coman_drake.cli import single

    monkeypatch.setattr(single, "RunIdentification", lambda *a, **k: sysid_result)
    assert cli.main(["sysid", "--out", str(tmp_path), "--quiet"]) == 0
    m = json.loads((tmp_path / "metrics.json").read_text())
    for key in ("stiffness_x_Nm_per_rad", "stiffness_y_Nm_per_rad", "damping_ratio_x",
                "damping_ratio_y", "damping_x_Nms_per_rad", "damping_y_Nms_per_rad"):
        assert np.isfinite(m[key])
    log = np.load(tmp_path / "log.npz")
    assert "x/theta_rad" in log and "y/tau_Nm" in log
    assert (tmp_path / "sysid.png").stat().st_size > 20_000
