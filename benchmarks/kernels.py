#!/usr/bin/env python3
"""The compiled kernels: their compile time on a cold cache and on a warm one, and µs per call
beside what they replace, in one run.

- **compile**: a fresh process with an empty numba cache (``NUMBA_CACHE_DIR`` a new temporary
  folder) builds the COM IK block and takes one tick: the time of that first tick is the
  compilation of the kinematics kernel and the Newton solve; a second fresh process with the
  same (now warm) cache measures loading them.
- **kinematics**: ``TreeKinematics.EvaluateInto`` (COM, both sole poses and the 15 × 15
  Jacobian) against the plant's ``SetPositions`` + ``CalcCenterOfMassPositionInWorld`` + two
  ``CalcPoseInWorld`` + the three Jacobians.
- **COM IK tick**: the block's discrete update at a moving target, µs per call.

    python benchmarks/kernels.py
"""

import json
import os
import subprocess
import sys
import tempfile
import time

FIRST_TICK = r"""
import json, time
import numpy as np
t0 = time.perf_counter()
from coman_drake.stabilizer.com_inverse_kinematics import ComInverseKinematics
block = ComInverseKinematics()
context = block.CreateDefaultContext()
block.GetInputPort("com_position").FixValue(context, [0.01, 0.0, 0.33])
block.GetInputPort("torso_orientation").FixValue(context, [1.0, 0.0, 0.0, 0.0])
for name, y in (("foot_pose_l", 0.07), ("foot_pose_r", -0.07)):
    if block.HasInputPort(name):
        block.GetInputPort(name).FixValue(context, [1.0, 0, 0, 0, 0.0, y, 0.0])
built = time.perf_counter()
block.EvalUniquePeriodicDiscreteUpdate(context)
print(json.dumps({"import_and_build_s": built - t0, "first_tick_s": time.perf_counter() - built}))
"""


def _FirstTick(cache_dir):
    env = dict(os.environ, NUMBA_CACHE_DIR=cache_dir)
    out = subprocess.run([sys.executable, "-c", FIRST_TICK], env=env, capture_output=True,
                         text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def _PerCall(f, n):
    f()
    t0 = time.perf_counter()
    for _ in range(n):
        f()
    return (time.perf_counter() - t0) / n * 1e6


def main():
    import numpy as np
    from pydrake.multibody.tree import JacobianWrtVariable

    from coman_drake.robot.kinematics_kernel import TreeKinematics
    from coman_drake.robot.model import LegJoints, MakeComanPlant
    from coman_drake.stabilizer.com_inverse_kinematics import ComInverseKinematics

    with tempfile.TemporaryDirectory() as cache:
        cold, warm = _FirstTick(cache), _FirstTick(cache)
    print("compile (a fresh process's first COM IK tick):")
    print(f"  cold numba cache: {cold['first_tick_s']:.2f} s   warm cache: "
          f"{warm['first_tick_s']:.3f} s")

    plant = MakeComanPlant()
    context = plant.CreateDefaultContext()
    kinematics = TreeKinematics(plant, LegJoints(plant), ("l_sole", "r_sole"))
    qx = np.concatenate([[1.0, 0.0, 0.0, 0.0], [0.0, 0.0, 0.35], np.full(12, 0.1)])
    J = np.zeros((15, 16))
    world, kV = plant.world_frame(), JacobianWrtVariable.kV
    soles = [plant.GetFrameByName(f) for f in ("l_sole", "r_sole")]
    zero = np.zeros(3)

    def Drake():
        plant.SetPositions(context, qx)
        plant.CalcCenterOfMassPositionInWorld(context)
        for f in soles:
            f.CalcPoseInWorld(context)
        plant.CalcJacobianCenterOfMassTranslationalVelocity(context, kV, world, world)
        for f in soles:
            plant.CalcJacobianSpatialVelocity(context, kV, f, zero, world, world)

    kernel_us = _PerCall(lambda: kinematics.EvaluateInto(qx, J, 1), 20000)
    drake_us = _PerCall(Drake, 5000)
    print("kinematics (COM, two sole poses, 15 × 15 Jacobian):")
    print(f"  compiled kernel {kernel_us:7.1f} µs   the plant's calls {drake_us:7.1f} µs   "
          f"ratio {drake_us / kernel_us:.1f}")

    block = ComInverseKinematics()
    block_context = block.CreateDefaultContext()
    block.GetInputPort("torso_orientation").FixValue(block_context, [1.0, 0.0, 0.0, 0.0])
    for name, y in (("foot_pose_l", 0.07), ("foot_pose_r", -0.07)):
        if block.HasInputPort(name):
            block.GetInputPort(name).FixValue(block_context, [1.0, 0, 0, 0, 0.0, y, 0.0])
    k = [0]

    def Tick():
        k[0] += 1
        block.GetInputPort("com_position").FixValue(
            block_context, [0.01 * np.sin(0.001 * k[0]), 0.0, 0.33])
        state = block.EvalUniquePeriodicDiscreteUpdate(block_context)
        block_context.SetDiscreteState(state)

    print(f"COM IK tick (a moving target): {_PerCall(Tick, 3000):7.1f} µs")
    return 0


if __name__ == "__main__":
    sys.exit(main())
