"""Standing with fixed joint references (no stabiliser): the model's baseline behaviour."""


import numpy as np
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from coman_drake.diagram import AddComanOnPlatform, SetInitialState
from coman_drake.runs.monitor import FallMonitor, SimulateMonitored
from coman_drake.runs.stacked_log import StackedLog
from coman_drake.scenario import Scenario


def _in_plate(pose_W, plate_W):
    """Positions of sole frames in the plate frame, from logged [q, p] poses (N, 7)."""
    out = np.zeros((len(pose_W), 3))
    for i, (s, P) in enumerate(zip(pose_W, plate_W)):
        w, x, y, z = P[:4]
        R = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                      [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                      [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])
        out[i] = R.T @ (s[4:] - P[4:])
    return out


def RunStanding(scenario: Scenario, progress=None, log_period_s=0.01):
    """Simulates the robot holding its standing references on the scenario's platform.

    Returns:
        (metrics, log): metrics with ``fell``, ``fall_reason``, ``fall_time_s``, ``duration_s``,
        ``realtime_factor``, ``torso_tilt_max_deg``, ``sole_slip_max_m`` (largest displacement of
        either sole frame in the plate's plane since t = 0), ``force_z_sum_mean_N``; log with the
        logged signals and their time vector ``t``.
    """
    scenario.validate()
    builder = DiagramBuilder()
    parts = AddComanOnPlatform(builder, scenario)
    ref = builder.AddNamedSystem("references", ConstantVectorSource(parts.standing_q))
    builder.Connect(ref.get_output_port(), parts.actuators.GetInputPort("position_reference"))
    names = ("true_sole_pose_l_W", "true_sole_pose_r_W", "true_platform_pose_W",
             "true_torso_tilt", "force_z_l", "force_z_r", "true_platform_angles", "true_com_B",
             "cop_l", "cop_r")
    logged = StackedLog(builder, {n: parts.sensor(n) for n in names}, log_period_s)
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    SetInitialState(diagram, context, scenario, parts.standing_q)
    sim = Simulator(diagram, context)
    monitor = FallMonitor(diagram, parts.sensors)
    sim.set_monitor(monitor)
    sim.Initialize()
    wall = SimulateMonitored(sim, monitor, scenario.duration_s, chunk_s=1.0, progress=progress,
                             label="stand")
    log = logged.Read(context)
    slip = 0.0
    for side in ("l", "r"):
        p = _in_plate(log[f"true_sole_pose_{side}_W"], log["true_platform_pose_W"])
        slip = max(slip, float(np.max(np.linalg.norm(p[:, :2] - p[0, :2], axis=1))))
    fz = log["force_z_l"][:, 0] + log["force_z_r"][:, 0]
    settled = log["t"] > 0.5
    metrics = {
        "fell": monitor.fell, "fall_reason": monitor.reason if monitor.fell else "",
        "fall_time_s": monitor.time_s if monitor.fell else None,
        "diverged": monitor.diverged,
        "divergence_reason": monitor.reason if monitor.diverged else "",
        "duration_s": float(context.get_time()),
        "realtime_factor": float(context.get_time() / wall) if wall > 0 else None,
        "torso_tilt_max_deg": float(np.degrees(np.max(log["true_torso_tilt"]))),
        "sole_slip_max_m": slip,
        "force_z_sum_mean_N": float(np.mean(fz[settled])) if settled.any() else None,
    }
    return metrics, log


__all__ = ["RunStanding"]
