"""Tests of coman_drake.stabilizer.attitude_compensation (paper eqs. 21-23; DESIGN.md §3)."""

import math

import numpy as np
import pytest
from pydrake.autodiffutils import AutoDiffXd, ExtractGradient, ExtractValue, InitializeAutoDiff
from pydrake.common.eigen_geometry import Quaternion
from pydrake.math import RotationMatrix
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from coman_drake.stabilizer.attitude_compensation import AttitudeCompensation, AttitudeCompensation_


def Orientation(system, context, q0):
    system.GetInputPort("equilibrium").FixValue(context, np.asarray(q0, dtype=float))
    return system.GetOutputPort("torso_orientation").Eval(context).copy()


def Eq21(q0):
    """The unit vector b of eq. 21, in its literal atan2/cos form."""
    tx, ty = math.tan(q0[0]), math.tan(q0[1])
    bz = math.cos(math.atan2(math.sqrt(tx ** 2 + ty ** 2), 1.0))
    return np.array([bz * ty, bz * math.tan(-q0[0]), bz])


def Eq22Eq23(q0):
    """R_torso of eqs. 22-23: Rodrigues' formula about n = a×b/|a×b| by φ = acos(a·b/|a||b|)."""
    a, b = np.array([0.0, 0.0, 1.0]), Eq21(q0)
    cross = np.cross(a, b)
    n = cross / np.linalg.norm(cross)
    phi = math.acos(np.dot(a, b) / (np.linalg.norm(a) * np.linalg.norm(b)))
    K = np.array([[0, -n[2], n[1]], [n[2], 0, -n[0]], [-n[1], n[0], 0]])
    R = np.eye(3) + math.sin(phi) * K + (1 - math.cos(phi)) * K @ K
    return R, n, phi


def test_is_difference_equation():
    """The block is a difference equation at the control period."""
    for period_s in (0.001, 0.004):
        assert AttitudeCompensation(period_s).IsDifferenceEquationSystem() == (True, period_s)


def test_ports():
    """One 2-vector input `equilibrium`, one 4-vector output `torso_orientation`."""
    system = AttitudeCompensation(0.001)
    assert system.num_input_ports() == 1 and system.num_output_ports() == 1
    assert system.get_input_port(0).get_name() == "equilibrium"
    assert system.get_input_port(0).size() == 2
    assert system.get_output_port(0).get_name() == "torso_orientation"
    assert system.get_output_port(0).size() == 4


def test_identity_at_zero():
    """q0 = 0 gives exactly the identity quaternion (no division by a zero cross product)."""
    system = AttitudeCompensation(0.001)
    context = system.CreateDefaultContext()
    np.testing.assert_array_equal(Orientation(system, context, [0.0, 0.0]), [1.0, 0.0, 0.0, 0.0])


def test_matches_literal_eqs_21_to_23():
    """For random q0 the output is [cos(φ/2), sin(φ/2) n] and its rotation matrix is eq. 22's."""
    rng = np.random.default_rng(21)
    system = AttitudeCompensation(0.001)
    context = system.CreateDefaultContext()
    for q0 in rng.uniform(-0.5, 0.5, (30, 2)):
        quaternion = Orientation(system, context, q0)
        R, n, phi = Eq22Eq23(q0)
        np.testing.assert_allclose(quaternion, np.r_[math.cos(phi / 2), math.sin(phi / 2) * n],
                                   atol=1e-15)
        np.testing.assert_allclose(RotationMatrix(Quaternion(quaternion)).matrix(), R,
                                   atol=1e-15)
        assert np.linalg.norm(quaternion) == pytest.approx(1.0, abs=1e-15)


def test_rotated_z_axis_is_b():
    """The output rotation takes the support normal a = e_z onto b of eq. 21, with no twist."""
    rng = np.random.default_rng(22)
    system = AttitudeCompensation(0.001)
    context = system.CreateDefaultContext()
    for q0 in rng.uniform(-0.7, 0.7, (30, 2)):
        quaternion = Orientation(system, context, q0)
        R = RotationMatrix(Quaternion(quaternion)).matrix()
        np.testing.assert_allclose(R[:, 2], Eq21(q0), atol=1e-15)
        assert quaternion[3] == 0.0  # the axis n = a×b lies in the support plane


def test_single_axis_is_a_plain_rotation():
    """q0 about one axis only gives a rotation by that angle about that axis (sign check)."""
    system = AttitudeCompensation(0.001)
    context = system.CreateDefaultContext()
    np.testing.assert_allclose(Orientation(system, context, [0.0, 0.1]),
                               [math.cos(0.05), 0, math.sin(0.05), 0], atol=1e-15)
    np.testing.assert_allclose(Orientation(system, context, [-0.2, 0.0]),
                               [math.cos(0.1), -math.sin(0.1), 0, 0], atol=1e-15)


def test_state_stores_last_output():
    """Default state is the identity; the periodic update stores this tick's output."""
    system = AttitudeCompensation(0.001)
    context = system.CreateDefaultContext()
    np.testing.assert_array_equal(context.get_discrete_state_vector().CopyToVector(),
                                  [1, 0, 0, 0])
    quaternion = Orientation(system, context, [0.1, -0.3])
    update = system.EvalUniquePeriodicDiscreteUpdate(context).get_vector().CopyToVector()
    np.testing.assert_array_equal(update, quaternion)


def test_wrong_input_size_fails_at_connection():
    """Connecting a 3-vector to the 2-vector equilibrium port fails in DiagramBuilder.Connect."""
    builder = DiagramBuilder()
    system = builder.AddSystem(AttitudeCompensation(0.001))
    source = builder.AddSystem(ConstantVectorSource(np.zeros(3)))
    with pytest.raises(RuntimeError, match="size"):
        builder.Connect(source.get_output_port(), system.GetInputPort("equilibrium"))


@pytest.mark.parametrize("period_s", [0.0, -1.0, float("inf"), None])
def test_bad_period_raises(period_s):
    """A non-positive, infinite or missing period raises ValueError naming period_s."""
    with pytest.raises(ValueError, match="period_s"):
        AttitudeCompensation(period_s)


def AutoDiffOutputs(ad, q0, x):
    """Update and output of the AutoDiff block, seeded on [q0, state]."""
    seeded = InitializeAutoDiff(np.concatenate([q0, x])).ravel()
    context = ad.CreateDefaultContext()
    context.SetDiscreteState(seeded[2:])
    ad.GetInputPort("equilibrium").FixValue(context, seeded[:2])
    update = ad.EvalUniquePeriodicDiscreteUpdate(context).get_vector().CopyToVector()
    return np.concatenate([update, ad.GetOutputPort("torso_orientation").Eval(context)])


def test_autodiff_same_values_and_jacobian_matches_finite_differences():
    """AutoDiffXd gives the same values and a Jacobian equal to central finite differences."""
    rng = np.random.default_rng(23)
    system = AttitudeCompensation(0.001)
    ad = system.ToScalarType[AutoDiffXd]()
    assert isinstance(AttitudeCompensation_[AutoDiffXd](0.001), ad.__class__)
    context = system.CreateDefaultContext()

    def Float(z):
        context.SetDiscreteState(z[2:])
        update = Orientation(system, context, z[:2])
        stored = system.EvalUniquePeriodicDiscreteUpdate(context).get_vector().CopyToVector()
        return np.concatenate([stored, update])

    for q0 in rng.uniform(-0.5, 0.5, (5, 2)):
        x = rng.standard_normal(4)
        z = np.concatenate([q0, x])
        out = AutoDiffOutputs(ad, q0, x)
        np.testing.assert_allclose(ExtractValue(out).ravel(), Float(z), rtol=0, atol=1e-15)
        J = ExtractGradient(out)
        h = 1e-6
        J_fd = np.column_stack([(Float(z + h * e) - Float(z - h * e)) / (2 * h)
                                for e in np.eye(6)])
        np.testing.assert_allclose(J, J_fd, atol=1e-9)
        np.testing.assert_array_equal(J[:, 2:], 0.0)  # the output does not depend on the state


def test_jacobian_smooth_at_zero():
    """At q0 = 0 the Jacobian is finite: d[x, y]/d[q0x, q0y] = I/2 (small rotations)."""
    ad = AttitudeCompensation(0.001).ToAutoDiffXd()
    J = ExtractGradient(AutoDiffOutputs(ad, np.zeros(2), np.array([1.0, 0, 0, 0])))[4:, :2]
    np.testing.assert_allclose(J, [[0, 0], [0.5, 0], [0, 0.5], [0, 0]], atol=1e-15)
