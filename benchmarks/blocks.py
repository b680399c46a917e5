#!/usr/bin/env python3
"""Wall time per tick of each Python block of the loop, and of the four Fig. 7 blocks chained.

Each block gets a context with fixed, realistic inputs (quiet standing); each tick changes an input
slightly (so the caches recompute, as in a simulation), evaluates the periodic discrete update and
reads every output port. The chain is the four Fig. 7 blocks connected as in Fig. 7 (estimator →
admittance + attitude → COM IK), ticked the same way. The sensors (ComanSensors) and the actuators
(SeriesElasticActuators) get their inputs from a standing robot on the platform (the plant's
outputs, fixed); per tick the sensors read every output a controller block or a logger reads
(not the two no controller block reads). Prints median and maximum µs per tick.

``--cold`` evicts the CPU caches before every tick (outside the timed region), as the contact
solver and the other blocks do in the closed loop: those timings are 2–3× the warm ones and are
the ones that add up to the closed loop's tick. Target: the four Fig. 7 blocks together
under 150 µs per tick (warm) on this machine.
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
from coman_drake.robot.model import MakeComanPlant
from coman_drake.robot.series_elastic_actuators import COMPLIANT_INDICES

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
#: Sensor outputs nothing in the closed loop reads (computed on demand).
_UNREAD_SENSOR_OUTPUTS = ("imu_angular_velocity", "support_pose_in_waist")

_EVICT = np.zeros(4 << 20)  # 32 MB


def _evict_caches():
    _EVICT[::8] += 1.0  # touches every 64-byte line


def _time_ticks(system, context, outputs, jitter_port, base, n, cold=False, jitter_index=0):
    """Ticks n times; returns per-tick wall times in µs."""
    times = np.empty(n)
    for k in range(n):
        v = base.copy()
        v[jitter_index] += 1e-4 * np.sin(0.01 * k)
        if cold:
            _evict_caches()
        t0 = time.perf_counter()
        jitter_port.FixValue(context, v)
        xd = system.EvalUniquePeriodicDiscreteUpdate(context)
        for o in outputs:
            o.Eval(context)
        del xd  # the state is kept: open loop, the consistent admittance law is not stable
        times[k] = (time.perf_counter() - t0) * 1e6
    return times


def _all_outputs(system):
    return [system.get_output_port(i) for i in range(system.num_output_ports())]


def _bench_block(system, n, cold):
    context = system.CreateDefaultContext()
    ports = [system.get_input_port(i) for i in range(system.num_input_ports())]
    for p in ports:
        p.FixValue(context, INPUTS[p.get_name()])
    jitter = next(p for p in ports if p.get_name() in ("wrench_l", "com_position", "equilibrium",
                                                       "imu_rpy"))
    return _time_ticks(system, context, _all_outputs(system), jitter,
                       INPUTS[jitter.get_name()], n, cold)


def _standing_robot():
    """(sensors, actuators, their input values) of the robot standing on the still platform."""
    from pydrake.systems.analysis import Simulator

    from coman_drake.diagram import MakeComanOnPlatform, SetInitialState
    from coman_drake.scenario import Scenario
    scenario = Scenario()
    diagram = MakeComanOnPlatform(scenario)
    context = diagram.CreateDefaultContext()
    q = SetInitialState(diagram, context, scenario)
    diagram.GetInputPort("coman.position_reference").FixValue(context, q)
    simulator = Simulator(diagram, context)
    simulator.Initialize()
    simulator.AdvanceTo(0.05)
    blocks = {}
    for name in ("sensors", "actuators"):
        system = diagram.GetSubsystemByName(name)
        sub = system.GetMyContextFromRoot(context)
        values = [system.get_input_port(i).EvalAbstract(sub).Clone()
                  for i in range(system.num_input_ports())]
        blocks[name] = (system, values)
    return blocks


def _bench_fixed(system, values, jitter_name, outputs, n, cold, jitter_index):
    context = system.CreateDefaultContext()
    for i, value in enumerate(values):
        system.get_input_port(i).FixValue(context, value)
    jitter = system.GetInputPort(jitter_name)
    base = np.array(jitter.Eval(context), copy=True)
    return _time_ticks(system, context, outputs, jitter, base, n, cold, jitter_index)


def _bench_chain(n, cold):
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
    return _time_ticks(d, context, _all_outputs(d), d.GetInputPort("wrench_l"),
                       INPUTS["wrench_l"], n, cold)


def CppSeaLinearPart(params, period_s):
    """The actuators' arithmetic without their hold of non-finite commands, in Drake's C++
    systems: one discrete ``LinearSystem`` (the compliant motors' exact ZOH step, the spring and
    servo torques) and a ``Saturation`` (±torque_limit_Nm); inputs ``position_reference`` (12)
    and ``joint_state`` (24), output ``joint_torque`` (12). What the SEA block would cost as C++
    (its hold — a non-finite command replaced by the last finite one and counted — has no Drake
    primitive: decision record 0055).
    """
    from pydrake.systems.primitives import LinearSystem, Multiplexer, Saturation

    from coman_drake.robot.series_elastic_actuators import (
        COMPLIANT_INDICES,
        STIFF_INDICES,
        MotorDiscretization,
    )
    n, m = 12, len(COMPLIANT_INDICES)
    A, B = np.zeros((2 * m, 2 * m)), np.zeros((2 * m, 3 * n))  # x = [θ_m, θ̇_m], u = [θ_r, q, v]
    C, D = np.zeros((n, 2 * m)), np.zeros((n, 3 * n))
    ks, bs = params.spring_stiffness_Nm_per_rad, params.spring_damping_Nms_per_rad
    for k, i in enumerate(COMPLIANT_INDICES):
        Ad, Bd, Cm, Dm = MotorDiscretization(params, period_s, i)
        A[np.ix_([k, m + k], [k, m + k])] = Ad
        B[np.ix_([k, m + k], [i, n + i])] = Bd
        C[i, [k, m + k]] = ks * Cm  # τ = k_s (θ̄_m − q) − b_s q̇
        D[i, [i, n + i, 2 * n + i]] = ks * Dm[0], ks * (Dm[1] - 1.0), -bs
    for i in STIFF_INDICES:  # τ = k_p (θ_r − q) − k_d q̇
        D[i, [i, n + i, 2 * n + i]] = (params.stiff_kp_Nm_per_rad, -params.stiff_kp_Nm_per_rad,
                                       -params.stiff_kd_Nms_per_rad)
    b = DiagramBuilder()
    mux = b.AddSystem(Multiplexer([n, 2 * n]))
    linear = b.AddSystem(LinearSystem(A, B, C, D, period_s))
    limit = np.full(n, params.torque_limit_Nm)
    saturation = b.AddSystem(Saturation(-limit, limit))
    b.Connect(mux.get_output_port(), linear.get_input_port())
    b.Connect(linear.get_output_port(), saturation.get_input_port())
    b.ExportInput(mux.get_input_port(0), "position_reference")
    b.ExportInput(mux.get_input_port(1), "joint_state")
    b.ExportOutput(saturation.get_output_port(), "joint_torque")
    return b.Build(), linear


def main():
    """Prints the per-tick timings."""
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--ticks", type=int, default=3000, help="ticks per block (default 3000)")
    ap.add_argument("--cold", action="store_true",
                    help="evict the CPU caches before every tick (as in the closed loop)")
    args = ap.parse_args()
    n, cold = args.ticks, args.cold
    blocks = {
        "TerrainEstimator": TerrainEstimator(TerrainEstimatorParams(), PERIOD_S),
        "AdmittanceController": AdmittanceController(AdmittanceParams(), PERIOD_S),
        "AttitudeCompensation": AttitudeCompensation(PERIOD_S),
        "ComInverseKinematics": ComInverseKinematics(MakeComanPlant(), PERIOD_S),
    }
    print(f"wall time per tick (update + all outputs), {n} ticks, µs"
          + (", caches evicted before each tick" if cold else ""))
    print(f"{'block':28s} {'median':>8s} {'max':>9s}")
    total = 0.0
    for name, s in blocks.items():
        t = _bench_block(s, n, cold)[50:]
        total += np.median(t)
        print(f"{name:28s} {np.median(t):8.1f} {t.max():9.1f}")
    print(f"{'sum of the four medians':28s} {total:8.1f}")
    t = _bench_chain(n, cold)[50:]
    print(f"{'four chained (one diagram)':28s} {np.median(t):8.1f} {t.max():9.1f}   "
          f"(target < 150)")
    robot = _standing_robot()
    sensors, values = robot["sensors"]
    read = [p for p in _all_outputs(sensors) if p.get_name() not in _UNREAD_SENSOR_OUTPUTS]
    # Jitter the waist height (plant state index 6: positions [robot quaternion, xyz, ...]).
    t = _bench_fixed(sensors, values, "plant_state", read, n, cold, 6)[50:]
    print(f"{'ComanSensors':28s} {np.median(t):8.1f} {t.max():9.1f}   "
          "(outputs read in the loop; the F/T update's plant solve excluded)")
    actuators, values = robot["actuators"]
    t = _bench_fixed(actuators, values, "joint_state", _all_outputs(actuators), n, cold, 0)[50:]
    print(f"{'SeriesElasticActuators':28s} {np.median(t):8.1f} {t.max():9.1f}")
    cpp, linear = CppSeaLinearPart(actuators.params(), PERIOD_S)
    t = _bench_fixed(cpp, values, "joint_state", _all_outputs(cpp), n, cold, 0)[50:]
    # The same torques from the same motor state (the Python block's, as SetInitialState set it).
    py_context, cpp_context = actuators.CreateDefaultContext(), cpp.CreateDefaultContext()
    for system, context in ((actuators, py_context), (cpp, cpp_context)):
        for i, value in enumerate(values):
            system.get_input_port(i).FixValue(context, value)
    motor = np.linspace(-0.2, 0.3, 12)
    actuators.SetMotorState(py_context, motor, 0.1 * motor)
    compliant = list(COMPLIANT_INDICES)
    linear.GetMyMutableContextFromRoot(cpp_context).SetDiscreteState(
        np.concatenate([motor[compliant], 0.1 * motor[compliant]]))
    gap = np.max(np.abs(actuators.GetOutputPort("joint_torque").Eval(py_context)
                        - cpp.GetOutputPort("joint_torque").Eval(cpp_context)))
    print(f"{'  the same, C++ (no hold)':28s} {np.median(t):8.1f} {t.max():9.1f}   "
          f"(LinearSystem + Saturation; torques equal to {gap:.0e} N·m)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
