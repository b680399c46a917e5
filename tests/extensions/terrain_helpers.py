"""Helpers shared by the tests of the terrain estimator's strategies (fresh feet, the roll probe
and the edge pitch, the tracking filter): scenes of soles on a plate, one tick of an estimator,
and the float/AutoDiffXd comparison. Every expected value is recomputed from the equations.
"""

import math

import numpy as np
from pydrake.autodiffutils import AutoDiffXd
from pydrake.math import RollPitchYaw

from coman_drake.extensions.fresh_feet import FreshFeetOnly
from coman_drake.stabilizer.terrain_estimator import TerrainEstimator, TerrainEstimatorParams

WALK_PERIOD_S = 0.001  # the control period of the walking-block tests, s


def Estimator(fresh=False, held_foot_probe=None, inclination_filter=None,
              cutoff_hz=(1000.0, 1000.0)):
    """A terrain estimator at ``WALK_PERIOD_S`` with the given strategies: fresh feet only
    (``fresh``), a ``held_foot_probe`` and an ``inclination_filter`` (None: the paper's), and
    by default a cut-off so high that the filter passes α̂ through within a tick or two.
    """
    return TerrainEstimator(TerrainEstimatorParams(cutoff_hz=list(cutoff_hz)), WALK_PERIOD_S,
                            foot_selection=FreshFeetOnly() if fresh else None,
                            held_foot_probe=held_foot_probe,
                            inclination_filter=inclination_filter)


def Tilted(roll_rad, pitch_rad):
    """Quaternion [w, x, y, z] of a sole rolled then pitched, R_y(pitch)·R_x(roll)."""
    q = RollPitchYaw(roll_rad, pitch_rad, 0.0).ToQuaternion()
    return [q.w(), q.x(), q.y(), q.z()]


def Probe(block, context, u):
    """One tick with the inputs ``u`` (by port name); returns the raw α̂ (eq. 19)."""
    for name, value in u.items():
        if block.HasInputPort(name):  # the paper's estimator has no sole-position ports
            block.GetInputPort(name).FixValue(context, np.asarray(value, dtype=float))
    raw = np.array(block.GetOutputPort("terrain_inclination_raw").Eval(context))
    context.SetDiscreteState(block.EvalUniquePeriodicDiscreteUpdate(context).get_vector()
                             .CopyToVector())
    return raw


def Step(block, context, feet, forces, cops):
    """One tick on a level IMU; returns the raw α̂ (eq. 19), [about x, about y]."""
    return Probe(block, context, {
        "imu_rpy": [0.0, 0.0, 0.0], "foot_orientation_l": Tilted(*feet[0]),
        "foot_orientation_r": Tilted(*feet[1]), "cop_l": cops[0], "cop_r": cops[1],
        "force_z_l": [forces[0]], "force_z_r": [forces[1]]})


def AssertAutoDiffMatches(block, inputs):
    """The float estimator ``block`` and its AutoDiffXd conversion give the same state, tick by
    tick, over ``inputs`` (a sequence of {port name: value}); returns the last state (float).
    """
    context = block.CreateDefaultContext()
    ad = block.ToAutoDiffXd()
    ad_context = ad.CreateDefaultContext()
    for u in inputs:
        for sys, ctx in ((block, context), (ad, ad_context)):
            for name, value in u.items():
                if sys.HasInputPort(name):  # the paper's estimator has no sole-position ports
                    sys.GetInputPort(name).FixValue(ctx, np.asarray(value, dtype=float))
        z = block.EvalUniquePeriodicDiscreteUpdate(context).get_vector().CopyToVector()
        z_ad = [v.value() for v in ad.EvalUniquePeriodicDiscreteUpdate(ad_context).get_vector()
                .CopyToVector()]
        np.testing.assert_allclose(z, z_ad, rtol=0, atol=1e-15)
        context.SetDiscreteState(z)
        ad_context.SetDiscreteState(np.array([AutoDiffXd(v) for v in z]))
    return z


def PlateScene(plate_roll_rad, plate_pitch_rad, imu_rpy, edge_tilt_rad=(0.08, 0.06),
               cops=((0.02, -0.05), (-0.005, -0.05)), stagger_m=0.0):
    """Inputs of both feet standing on a plate R_P = R_y(pitch)·R_x(roll) under a waist tilted by
    ``imu_rpy`` (yaw-free): each sole turned about its own x axis by ``edge_tilt_rad`` so it rests
    on the edge through its COP ``cops`` (sole frame, m), the right foot ``stagger_m`` ahead. By
    default the COPs are 2.5 cm apart along x, so the held pitch enters the probe's roll.
    Returns (inputs by port name, the plate's α of eq. 16 [about x, about y]).
    """
    R_P = RollPitchYaw(0.0, plate_pitch_rad, 0.0).ToRotationMatrix().multiply(
        RollPitchYaw(plate_roll_rad, 0.0, 0.0).ToRotationMatrix())
    R_WaW = RollPitchYaw(*imu_rpy).ToRotationMatrix()  # waist in the (yaw-free) world
    p_WWa = np.array([0.01, 0.0, 0.45])
    u = {"imu_rpy": list(imu_rpy), "force_z_l": [60.0], "force_z_r": [90.0]}
    for side, y_m, x_m, tilt, cop in (("l", 0.0726, 0.0, edge_tilt_rad[0], cops[0]),
                                      ("r", -0.0726, stagger_m, edge_tilt_rad[1], cops[1])):
        R_S = R_P.multiply(RollPitchYaw(tilt, 0.0, 0.0).ToRotationMatrix())
        # The COP (a point of the sole plane) touches the plate at a point of the plate.
        on_plate = R_P.multiply(np.array([x_m + cop[0], y_m + cop[1], 0.0]))
        origin = on_plate - R_S.multiply(np.array([cop[0], cop[1], 0.0]))
        q = R_WaW.inverse().multiply(R_S).ToQuaternion()
        u[f"foot_orientation_{side}"] = [q.w(), q.x(), q.y(), q.z()]
        u[f"sole_position_{side}"] = list(R_WaW.inverse().multiply(origin - p_WWa))
        u[f"cop_{side}"] = list(cop)
    n = R_P.matrix()[:, 2]
    return u, np.array([math.atan2(-n[1], n[2]), math.atan2(n[0], n[2])])


def MixedScenes(count=6):
    """``count`` scenes on a plate turning about both axes: every third flat and centred, the
    others with both soles on a lateral edge (where the roll probe acts).
    """
    return [PlateScene(0.03 * k, 0.02 * k, (0.02, -0.01, 0.0))[0] if k % 3 else
            PlateScene(0.03 * k, 0.02 * k, (0.02, -0.01, 0.0), edge_tilt_rad=(0.0, 0.0),
                       cops=((0.0, 0.0), (0.0, 0.0)))[0] for k in range(count)]
