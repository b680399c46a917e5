import numpy as np
import pytest
from pydrake.systems.analysis import Simulator

from coman_drake.diagram import MakeComanOnPlatform, SetInitialState
from coman_drake.robot.model import LEG_JOINT_NAMES, MakeComanPlant
from coman_drake.robot.platform import AxisMotion, PlatformParams
from coman_drake.robot.sensors import SENSOR_OUTPUTS
from coman_drake.runs.sysid import ResultantTorque
from coman_drake.scenario import Scenario

G = 9.81


def _mass():
    plant = MakeComanPlant()
    return plant.CalcTotalMass(plant.CreateDefaultContext())


def _quat_to_R(q):
    w, x, y, z = q / np.linalg.norm(q)
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def _stand(duration_s, ankle_offset_rad=0.0, roll_deg=0.0, pitch_deg=0.0):
    """Simulates quiet standing with fixed references; returns (diagram, context)."""
    sc = Scenario(duration_s=duration_s, platform=PlatformParams(
        roll=AxisMotion(offset_deg=roll_deg), pitch=AxisMotion(offset_deg=pitch_deg)))
    d = MakeComanOnPlatform(sc)
    ctx = d.CreateDefaultContext()
    q = SetInitialState(d, ctx, sc)
    ref = q.copy()
    for i, n in enumerate(LEG_JOINT_NAMES):
        if n.endswith("AnkSag"):
            ref[i] += ankle_offset_rad
    d.GetInputPort("coman.position_reference").FixValue(ctx, ref)
    sim = Simulator(d, ctx)
    sim.Initialize()
    sim.AdvanceTo(duration_s)
    return d, ctx


@pytest.fixture(scope="module")
def quiet():
    """2.5 s of quiet standing on the flat, still platform."""
    return _stand(2.5)


def _out(d, ctx, name):
    return np.array(d.GetOutputPort("coman." + name).Eval(ctx))


def test_sensor_ports_and_sizes():
    """Every sensor output is exported with its documented size."""
    d = MakeComanOnPlatform(Scenario())
    for name, size in SENSOR_OUTPUTS:
        assert d.GetOutputPort("coman." + name).size() == size


def test_quiet_standing_force_sum_is_weight(quiet):
    """In quiet standing the two F_z sum to the robot's weight within 2 %."""
    d, ctx = quiet
    fz = _out(d, ctx, "force_z_l")[0] + _out(d, ctx, "force_z_r")[0]
    assert fz == pytest.approx(_mass() * G, rel=0.02)


def test_quiet_standing_cop_under_com(quiet):
    """The net COP of both feet (from the F/T wrenches) lies under the COM within 5 mm."""
    d, ctx = quiet
    p_com = _out(d, ctx, "true_com_B")
    cops = []
    for side in ("l", "r"):
        fz = _out(d, ctx, f"force_z_{side}")[0]
        p_sensor = _out(d, ctx, f"sensor_position_{side}")
        cop_sole = _out(d, ctx, f"cop_{side}")
        # The sole frame lies 0.025 m below the sensor, axes parallel to Σ_B on a flat plate.
        cops.append((fz, p_sensor[:2] + cop_sole))
    net = sum(f * c for f, c in cops) / sum(f for f, _ in cops)
    np.testing.assert_allclose(net, p_com[:2], atol=0.005)


def test_first_tick_is_not_in_the_air():
    """At t = 0, before the plant has stepped, the F/T sensors already carry the robot."""
    sc = Scenario()
    d = MakeComanOnPlatform(sc)
    ctx = d.CreateDefaultContext()
    q = SetInitialState(d, ctx, sc)
    d.GetInputPort("coman.position_reference").FixValue(ctx, q)
    Simulator(d, ctx).Initialize()
    fz = _out(d, ctx, "force_z_l")[0] + _out(d, ctx, "force_z_r")[0]
    assert fz > 0.5 * _mass() * G
    assert _out(d, ctx, "force_z_l")[0] > 10 and _out(d, ctx, "force_z_r")[0] > 10


@pytest.mark.parametrize("ankle_offset_rad, roll_deg, pitch_deg",
                         [(-0.03, 0.0, 0.0), (0.02, 3.0, -4.0)])
def test_sigma_b_wrenches_give_gravity_moment(ankle_offset_rad, roll_deg, pitch_deg):
    """With the COM displaced (and on a tilted plate), eq. (24) from the Σ_B wrenches equals the
    moment that balances gravity about the Σ_B origin, p_com × (−m g) expressed in Σ_B.
    """
    d, ctx = _stand(8.0, ankle_offset_rad, roll_deg, pitch_deg)  # ζ_y ≈ 0.07: let it settle
    tau = ResultantTorque(_out(d, ctx, "wrench_l")[None], _out(d, ctx, "wrench_r")[None],
                          _out(d, ctx, "sensor_position_l")[None],
                          _out(d, ctx, "sensor_position_r")[None])[0]
    p_com = _out(d, ctx, "true_com_B")
    # Σ_B orientation in W from the support pose and the waist orientation (IMU).
    sp = _out(d, ctx, "support_pose_in_waist")
    rpy = _out(d, ctx, "imu_rpy")
    from pydrake.math import RollPitchYaw
    R_WWaist = RollPitchYaw(rpy).ToRotationMatrix().matrix()
    R_WB = R_WWaist @ _quat_to_R(sp[:4])
    g_B = R_WB.T @ np.array([0.0, 0.0, -G])
    expected = -np.cross(p_com, _mass() * g_B)[:2]
    assert abs(p_com[0]) > 0.004  # the COM really is displaced
    np.testing.assert_allclose(tau, expected, atol=0.03 * np.linalg.norm(expected) + 0.05)


def test_float_fast_path_equals_autodiff_path():
    """The float sensor path (robot-only plant kinematics) gives the same outputs as the
    scalar-generic path used under AutoDiffXd (body poses of the full plant).
    """
    from pydrake.autodiffutils import AutoDiffXd, ExtractValue
    sc = Scenario(platform=PlatformParams(roll=AxisMotion(offset_deg=2.0),
                                          pitch=AxisMotion(offset_deg=-3.0)))
    d = MakeComanOnPlatform(sc)
    ctx = d.CreateDefaultContext()
    q = SetInitialState(d, ctx, sc)
    d.GetInputPort("coman.position_reference").FixValue(ctx, q)
    Simulator(d, ctx).Initialize()
    ad = d.ToAutoDiffXd()
    actx = ad.CreateDefaultContext()
    actx.SetTimeStateAndParametersFrom(ctx)
    ad.GetInputPort("coman.position_reference").FixValue(actx, q.astype(object) * AutoDiffXd(1))
    for name, _ in SENSOR_OUTPUTS:
        a = ExtractValue(ad.GetOutputPort("coman." + name).Eval(actx)).ravel()
        f = d.GetOutputPort("coman." + name).Eval(ctx)
        np.testing.assert_allclose(a, f, atol=1e-9, err_msg=name)


def test_sole_positions_in_the_waist_frame_match_the_true_sole_poses():
    """``sole_position_l/_r`` (the double-support roll probe's input): the vector between them
    is the true soles' in W turned into the waist frame (R_WWaist from a true sole pose and its
    measured orientation), and each sole lies below its hip.
    """
    d, ctx = _stand(0.3, roll_deg=4.0, pitch_deg=-3.0)
    p_l, p_r = _out(d, ctx, "sole_position_l"), _out(d, ctx, "sole_position_r")
    pose_l, pose_r = _out(d, ctx, "true_sole_pose_l_W"), _out(d, ctx, "true_sole_pose_r_W")
    R_WWaist = _quat_to_R(pose_l[:4]) @ _quat_to_R(_out(d, ctx, "foot_orientation_l")).T
    np.testing.assert_allclose(p_l - p_r, R_WWaist.T @ (pose_l[4:] - pose_r[4:]), atol=1e-9)
    assert p_l[1] == pytest.approx(0.0726, abs=0.01) and p_r[1] == pytest.approx(-0.0726, abs=0.01)
    assert p_l[2] < -0.4 and p_r[2] < -0.4
