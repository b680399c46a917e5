import numpy as np
import pytest

from coman_drake.robot.disturbances import PendulumParams, Push, PushDisturbance


def test_push_shapes():
    """Constant, ramp (with a gradual release) and half-sine pushes scale as documented."""
    c = Push(start_s=1.0, duration_s=2.0, shape="constant")
    assert [c.magnitude(t) for t in (0.5, 1.0, 2.9, 3.0)] == [0.0, 1.0, 1.0, 0.0]
    r = Push(start_s=1.0, duration_s=4.0, shape="ramp", rise_s=2.0, fall_s=1.0)
    assert r.magnitude(2.0) == pytest.approx(0.5)
    assert r.magnitude(3.5) == pytest.approx(1.0)
    assert r.magnitude(4.5) == pytest.approx(0.5)
    h = Push(start_s=0.0, duration_s=0.2, shape="half_sine")
    assert h.magnitude(0.1) == pytest.approx(1.0) and h.magnitude(0.05) == pytest.approx(
        np.sin(np.pi / 4))


@pytest.mark.parametrize("field, value", [("duration_s", 0.0), ("rise_s", -1.0),
                                          ("fall_s", -0.1), ("shape", "shove"),
                                          ("hand_stiffness_N_per_m", -5.0),
                                          ("displacement_m", [0.0, 0.0])])
def test_bad_push_names_the_field(field, value):
    """A bad push parameter raises ValueError naming the field."""
    p = Push()
    setattr(p, field, value)
    with pytest.raises(ValueError, match=field):
        p.validate()


def _hand_force(grasp, point_x):
    push = Push(start_s=0.0, duration_s=1.0, shape="constant", hand_stiffness_N_per_m=1000.0,
                displacement_m=[0.1, 0.0, 0.0], hand_grasp=grasp)
    system = PushDisturbance(0, [push], (0.0, 0.0, 0.0), [np.zeros(3)])
    context = system.CreateDefaultContext()
    context.SetTime(0.5)
    state = np.zeros(13)
    state[0] = 1.0  # identity orientation
    state[4] = point_x
    system.GetInputPort("body_state").FixValue(context, state)
    return system.GetOutputPort("push_force").Eval(context)


def test_hand_push_is_a_spring_that_only_pushes_unless_it_grasps():
    """The hand pushes with k·(target − point) along its displacement, never pulls — unless it
    grasps the robot.
    """
    np.testing.assert_allclose(_hand_force(False, 0.04), [60.0, 0.0, 0.0])
    np.testing.assert_allclose(_hand_force(False, 0.15), [0.0, 0.0, 0.0])
    np.testing.assert_allclose(_hand_force(True, 0.15), [-50.0, 0.0, 0.0])


def test_pendulum_impact_speed_and_validation():
    """The paper's pendulum (25° → 5°, 0.75 m) hits at 1.15 m/s; bad angles name the field."""
    assert PendulumParams().impact_speed_mps() == pytest.approx(1.150, abs=0.001)
    with pytest.raises(ValueError, match="impact_deg"):
        PendulumParams(release_deg=10.0, impact_deg=12.0).validate()
