import pytest

from coman_drake.robot.platform import AxisMotion, PlatformParams
from coman_drake.runs.standing import RunStanding
from coman_drake.scenario import Scenario


def test_stands_10s_on_still_platform():
    """With fixed references the robot stands 10 s on the still platform; sole slip < 5 mm."""
    metrics, _ = RunStanding(Scenario(duration_s=10.0))
    assert not metrics["fell"], metrics["fall_reason"]
    assert metrics["duration_s"] == pytest.approx(10.0)
    assert metrics["sole_slip_max_m"] < 0.005


def test_stands_10s_on_tilting_platform():
    """10 s on the platform tilting ±3° at 0.2 Hz about both axes: no fall, slip < 5 mm."""
    motion = AxisMotion(type="sinusoid", amplitude_deg=3.0, frequency_hz=0.2)
    sc = Scenario(duration_s=10.0, platform=PlatformParams(roll=motion, pitch=motion))
    metrics, log = RunStanding(sc)
    assert not metrics["fell"], metrics["fall_reason"]
    assert metrics["duration_s"] == pytest.approx(10.0)
    assert metrics["sole_slip_max_m"] < 0.005
    # The platform really moved through its ±3°.
    assert abs(log["true_platform_angles"][:, 1]).max() == pytest.approx(0.0524, rel=0.05)


def test_fall_is_reported_not_raised():
    """A robot pushed over ends the run cleanly with fell = True and a reason."""
    from coman_drake.robot.disturbances import Push
    sc = Scenario(duration_s=4.0, pushes=[Push(start_s=0.5, duration_s=1.0,
                                               force_N=[120.0, 0.0, 0.0])])
    metrics, _ = RunStanding(sc)
    assert metrics["fell"] is True
    assert metrics["fall_reason"]
    assert metrics["fall_time_s"] < 4.0


def test_hydroelastic_soles_stand():
    """The hydroelastic sole-box option builds (spheres filtered out) and carries the robot."""
    from coman_drake.scenario import ContactParams
    metrics, log = RunStanding(Scenario(duration_s=2.0, contact=ContactParams(model="hydroelastic")))
    assert not metrics["fell"]
    assert metrics["sole_slip_max_m"] < 0.005
    assert metrics["force_z_sum_mean_N"] == pytest.approx(15.95 * 9.81, rel=0.02)
