"""The compiled kinematics of the robot's tree (coman_drake.robot.kinematics_kernel) against the
plant's own computations on random configurations, and the COM IK on it against its AutoDiff
path (Drake's kinematics).
"""

import numpy as np
import pytest
from pydrake.multibody.tree import JacobianWrtVariable

from coman_drake.robot.kinematics_kernel import TreeKinematics
from coman_drake.robot.model import LegJoints, MakeComanPlant

FRAMES = ("l_sole", "r_sole")


def _Drake(plant, context, q):
    """COM, sole poses and the [COM; sole ω, v] Jacobian on x = [p_waist, q_legs]."""
    plant.SetPositions(context, q)
    world, kV = plant.world_frame(), JacobianWrtVariable.kV
    frames = [plant.GetFrameByName(f) for f in FRAMES]
    J = np.concatenate([plant.CalcJacobianCenterOfMassTranslationalVelocity(context, kV, world,
                                                                            world)] +
                       [plant.CalcJacobianSpatialVelocity(context, kV, f, np.zeros(3), world,
                                                          world) for f in frames])
    waist = plant.GetBodyByName("waist")
    v0 = waist.floating_velocities_start_in_v()
    columns = list(range(v0 + 3, v0 + 6)) + [j.velocity_start() for j in LegJoints(plant)]
    poses = [f.CalcPoseInWorld(context) for f in frames]
    return (plant.CalcCenterOfMassPositionInWorld(context),
            [X.rotation().matrix() for X in poses], [X.translation() for X in poses],
            J[:, columns])


def test_the_kernel_equals_the_plant_on_random_configurations():
    """30 random configurations (any waist orientation, joints over ±1.5 rad): the COM, both
    sole poses and the 15 × 15 Jacobian equal the plant's to 1e-12; the kernel's tree is the
    plant's (its mass, read from the bodies).
    """
    plant = MakeComanPlant()
    context = plant.CreateDefaultContext()
    kinematics = TreeKinematics(plant, LegJoints(plant), FRAMES)
    assert kinematics.total_mass_kg == pytest.approx(sum(
        plant.get_body(b).default_mass() for b in plant.GetBodyIndices(
            plant.GetModelInstanceByName("coman"))), abs=1e-12)
    rng = np.random.default_rng(7)
    for _ in range(30):
        quaternion = rng.normal(size=4)
        quaternion /= np.linalg.norm(quaternion)
        x = np.concatenate([rng.normal(scale=0.3, size=3), rng.uniform(-1.5, 1.5, size=12)])
        com, R, p, J = kinematics.Evaluate(quaternion, x)
        com_d, R_d, p_d, J_d = _Drake(plant, context, np.concatenate([quaternion, x]))
        assert np.max(np.abs(com - com_d)) < 1e-12
        assert np.max(np.abs(J - J_d)) < 1e-12
        for k in range(2):
            assert np.max(np.abs(R[k] - R_d[k])) < 1e-12
            assert np.max(np.abs(p[k] - p_d[k])) < 1e-12


def test_evaluate_into_writes_the_jacobian_after_the_offset_and_leaves_the_rest():
    plant = MakeComanPlant()
    kinematics = TreeKinematics(plant, LegJoints(plant), FRAMES)
    qx = np.concatenate([[1.0, 0.0, 0.0, 0.0], [0.0, 0.0, 0.5], np.full(12, 0.1)])
    J = np.full((15, 16), 7.0)
    out = kinematics.EvaluateInto(qx, J, 1)
    assert np.all(J[:, 0] == 7.0)
    _, _, _, J_alone = kinematics.Evaluate(qx[:4], qx[4:])
    assert np.array_equal(J[:, 1:], J_alone)
    assert out.shape == (27,)


def test_a_joint_the_kernel_cannot_take_is_refused_naming_it():
    """A revolute joint left out of x is refused with its name."""
    plant = MakeComanPlant()
    with pytest.raises(ValueError, match="LAnkSag"):
        TreeKinematics(plant, LegJoints(plant)[:5] + LegJoints(plant)[6:], FRAMES)


def test_the_com_ik_on_the_kernel_equals_its_autodiff_path():
    """The COM IK block for float (compiled kinematics) and for AutoDiffXd (Drake's) take the
    same Newton steps: their references agree to 1e-10 on a tilted-support target.
    """
    from pydrake.autodiffutils import AutoDiffXd

    from coman_drake.stabilizer.com_inverse_kinematics import ComInverseKinematics

    block = ComInverseKinematics()
    converted = block.ToScalarType[AutoDiffXd]()
    results = []
    for system in (block, converted):
        context = system.CreateDefaultContext()
        system.GetInputPort("com_position").FixValue(context, [0.01, -0.005, 0.33])
        system.GetInputPort("torso_orientation").FixValue(context, [0.9998, 0.0, 0.02, 0.0])
        for name, y in (("foot_pose_l", 0.07), ("foot_pose_r", -0.07)):
            if system.HasInputPort(name):
                system.GetInputPort(name).FixValue(context, [1.0, 0, 0, 0, 0.0, y, 0.0])
        state = system.EvalUniquePeriodicDiscreteUpdate(context)
        values = state.get_vector().CopyToVector()
        results.append(np.array([v.value() if hasattr(v, "value") else v for v in values]))
    assert np.max(np.abs(results[0] - results[1])) < 1e-10
