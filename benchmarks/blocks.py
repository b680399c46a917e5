#!/usr/bin/env python3
"""Wall time per tick of each Fig. 7 block, and of the four chained in one diagram.

Each block gets a context with fixed, realistic inputs (quiet standing); each tick changes an input
slightly (so the caches recompute, as in a simulation), evaluates the periodic discrete update and
reads every output port. The chain is the four blocks connected as in Fig. 7 (estimator →
admittance + attitude → COM IK), ticked the same way. Prints median and maximum µs per tick.
Target (issue 3): the four together under 150 µs per tick on this machine.
"""

import argparse
import time

import numpy as np
from pydrake.systems.framework import DiagramBuilder

from coman_drake import (
    AdmittanceController,
    AdmittanceParams,
    AttitudeCompensation,
    ComInverseKinematics,
    TerrainEstimator,
    TerrainEstimatorParams,
)
from coman_drake.model import MakeComanPlant

PERIOD_S = 0.001
IDENT = np.array([1.0, 0.0, 0.0, 0.0])

#: Quiet-standing inputs per port name.
INPUTS = {
    "imu_rpy": np.zeros(3), "foot_orientation_l": IDENT, "foot_orientation_r": IDENT,
    "cop_l": np.array([0.01, 0.0]), "cop_r": np.array([0.01, 0.0]),
    "force_z_l": np.array([78.0]), "force_z_r": np.array([78.0]),
    "equilibrium": np.zeros(2), "terrain_inclination": np.zeros(2),
    "wrench_l": np.array([0.0, -0.8, 0.0, 0.0, 0.0, 78.0]),
    "wrench_r": np.array([0.0, -0.8, 0.0, 0.0, 0.0, 78.0]),
    "sensor_position_l": np.array([0.0, 0.0726, 0.025]),
    "sensor_position_r": np.array([0.0, -0.0726, 0.025]),
    "com_position": np.array([0.0, 0.0, 0.35]), "torso_orientation": IDENT,
    "foot_pose_l": np.array([1.0, 0, 0, 0, 0.0, 0.0726, 0.0]),
    "foot_pose_r": np.array([1.0, 0, 0, 0, 0.0, -0.0726, 0.0]),
}


def _time_ticks(system, context, ports, jitter_port, n):
    """Ticks n times; returns per-tick wall times in µs."""
    base = INPUTS[jitter_port.get_name()].copy()
    times = np.empty(n)
    outputs = [system.get_output_port(i) for i in range(system.num_output_ports())]
    for k in range(n):
        v = base.copy()
        v[0] += 1e-4 * np.sin(0.01 * k)
        t0 = time.perf_counter()
        jitter_port.FixValue(context, v)
        xd = system.EvalUniquePeriodicDiscreteUpdate(context)
        for o in outputs:
            o.Eval(context)
        del xd  # the state is kept: open loop, the consistent admittance law is not stable
        times[k] = (time.perf_counter() - t0) * 1e6
    return times


def _bench_block(system, n):
    context = system.CreateDefaultContext()
    ports = [system.get_input_port(i) for i in range(system.num_input_ports())]
    for p in ports:
        p.FixValue(context, INPUTS[p.get_name()])
    jitter = next(p for p in ports if p.get_name() in ("wrench_l", "com_position", "equilibrium",
                                                       "imu_rpy"))
    return _time_ticks(system, context, ports, jitter, n)


def _bench_chain(n):
    b = DiagramBuilder()
    te = b.AddNamedSystem("terrain_estimator", TerrainEstimator(TerrainEstimatorParams(), PERIOD_S))
    ad = b.AddNamedSystem("admittance", AdmittanceController(AdmittanceParams(), PERIOD_S))
    at = b.AddNamedSystem("attitude", AttitudeCompensation(PERIOD_S))
    ik = b.AddNamedSystem("com_ik", ComInverseKinematics(MakeComanPlant(), PERIOD_S))
    b.Connect(te.GetOutputPort("equilibrium"), ad.GetInputPort("equilibrium"))
    b.Connect(te.GetOutputPort("terrain_inclination"), ad.GetInputPort("terrain_inclination"))
    b.Connect(te.GetOutputPort("equilibrium"), at.GetInputPort("equilibrium"))
    b.Connect(ad.GetOutputPort("com_position"), ik.GetInputPort("com_position"))
    b.Connect(at.GetOutputPort("torso_orientation"), ik.GetInputPort("torso_orientation"))
    exported = {}
    for sys_ in (te, ad, ik):
        for i in range(sys_.num_input_ports()):
            port = sys_.get_input_port(i)
            name = port.get_name()
            if name in ("equilibrium", "terrain_inclination", "com_position",
                        "torso_orientation"):
                continue
            exported[name] = b.ExportInput(port, name)
    b.ExportOutput(ik.GetOutputPort("joint_position_reference"), "joint_position_reference")
    d = b.Build()
    context = d.CreateDefaultContext()
    for name in exported:
        d.GetInputPort(name).FixValue(context, INPUTS[name])
    return _time_ticks(d, context, None, d.GetInputPort("wrench_l"), n)


def main():
    """Prints the per-tick timings."""
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--ticks", type=int, default=3000, help="ticks per block (default 3000)")
    n = ap.parse_args().ticks
    blocks = {
        "TerrainEstimator": TerrainEstimator(TerrainEstimatorParams(), PERIOD_S),
        "AdmittanceController": AdmittanceController(AdmittanceParams(), PERIOD_S),
        "AttitudeCompensation": AttitudeCompensation(PERIOD_S),
        "ComInverseKinematics": ComInverseKinematics(MakeComanPlant(), PERIOD_S),
    }
    print(f"wall time per tick (update + all outputs), {n} ticks, µs")
    print(f"{'block':28s} {'median':>8s} {'max':>9s}")
    total = 0.0
    for name, s in blocks.items():
        t = _bench_block(s, n)[50:]
        total += np.median(t)
        print(f"{name:28s} {np.median(t):8.1f} {t.max():9.1f}")
    print(f"{'sum of the four medians':28s} {total:8.1f}")
    t = _bench_chain(n)[50:]
    print(f"{'four chained (one diagram)':28s} {np.median(t):8.1f} {t.max():9.1f}   "
          f"(target < 150)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
