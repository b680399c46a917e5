#!/usr/bin/env python3
"""Real-time factor of standing on the tilting platform: sensors + SEA in the loop vs bare plant.

Both cases simulate the same discrete plant (robot + platform, 1 ms, SAP, point contact) for the
same duration on the platform tilting ±3° at 0.2 Hz about both axes, each in its own subprocess
so that the peak memory (max RSS) is measured per case:

- ``bare``: the MultibodyPlant alone; the robot's joints held by the plant's own implicit PD
  servos (no Python system in the loop).
- ``loop``: the model of this package — plant, ComanSensors, SeriesElasticActuators, platform
  source and push source, fixed joint references.
- ``closed`` (with ``--closed-loop``): Experiment IV, the full stabiliser of Fig. 7 in the loop
  (``coman_drake.runs.experiments.RunExperiment``), for the same duration, point contact; and with
  ``--hydroelastic`` also the same with hydroelastic soles.

Prints both real-time factors (simulated s per wall s), their ratio and the peak memory.
"""

import argparse
import json
import resource
import subprocess
import sys
import time


def _scenario(duration_s):
    from coman_drake.robot.platform import AxisMotion, PlatformParams
    from coman_drake.scenario import Scenario
    motion = AxisMotion(type="sinusoid", amplitude_deg=3.0, frequency_hz=0.2)
    return Scenario(duration_s=duration_s, platform=PlatformParams(roll=motion, pitch=motion))


def run_bare(duration_s):
    """The plant alone, joints held by the plant's own PD servos."""
    import numpy as np
    from pydrake.multibody.parsing import Parser
    from pydrake.multibody.plant import AddMultibodyPlant
    from pydrake.multibody.tree import PdControllerGains
    from pydrake.systems.analysis import Simulator
    from pydrake.systems.framework import DiagramBuilder
    from pydrake.systems.primitives import ConstantVectorSource

    from coman_drake.diagram import (
        PlantConfig,
        PlatformMotionSource,
        PlatformPose,
        _contact_properties,
    )
    from coman_drake.robot.model import (
        LEG_JOINT_NAMES,
        AddComan,
        MakeComanPlant,
        ModelFile,
        SetStandingState,
        StandingJointPositions,
    )

    sc = _scenario(duration_s)
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlant(PlantConfig(sc), builder)
    robot = AddComan(plant, "coman")
    (platform,) = Parser(plant).AddModels(ModelFile("tilting_platform.urdf"))
    for name in LEG_JOINT_NAMES:
        plant.GetJointActuatorByName(f"{name}_motor", robot).set_controller_gains(
            PdControllerGains(p=500.0, d=5.0))
    for name in ("platform_roll", "platform_pitch"):
        plant.GetJointActuatorByName(f"{name}_motor", platform).set_controller_gains(
            PdControllerGains(p=sc.platform.kp_Nm_per_rad, d=sc.platform.kd_Nms_per_rad))
    _contact_properties(plant, scene_graph, robot, platform, sc.contact)
    plant.Finalize()
    q = StandingJointPositions(MakeComanPlant())
    src = builder.AddSystem(ConstantVectorSource(np.concatenate([q, np.zeros(12)])))
    builder.Connect(src.get_output_port(), plant.get_desired_state_input_port(robot))
    motion = builder.AddSystem(PlatformMotionSource(sc.platform))
    builder.Connect(motion.get_output_port(), plant.get_desired_state_input_port(platform))
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    pc = plant.GetMyMutableContextFromRoot(context)
    SetStandingState(plant, pc, q, PlatformPose(0.0, 0.0), robot)
    sim = Simulator(diagram, context)
    sim.Initialize()
    t0 = time.perf_counter()
    sim.AdvanceTo(duration_s)
    return duration_s / (time.perf_counter() - t0)


def run_loop(duration_s):
    """The package's model: plant + sensors + SEA, fixed references."""
    from coman_drake.runs.standing import RunStanding
    metrics, _ = RunStanding(_scenario(duration_s))
    if metrics["fell"]:
        raise RuntimeError(f"the robot fell: {metrics['fall_reason']}")
    return metrics["realtime_factor"]


def run_closed(duration_s, contact="point"):
    """Experiment IV in closed loop."""
    from coman_drake.runs.experiments import LoadExperiment, RunExperiment
    sc = LoadExperiment("exp4")
    sc.duration_s = duration_s
    sc.contact.model = contact
    metrics, _ = RunExperiment(sc)
    if metrics["fell"]:
        raise RuntimeError(f"the robot fell: {metrics['fall_reason']}")
    return metrics["realtime_factor"]


def main():
    """Runs both cases in subprocesses and prints the comparison."""
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--duration", type=float, default=10.0, help="simulated time, s (default 10)")
    ap.add_argument("--closed-loop", action="store_true",
                    help="also Experiment IV with the whole stabiliser (point contact)")
    ap.add_argument("--hydroelastic", action="store_true",
                    help="with --closed-loop: also Experiment IV with hydroelastic soles")
    ap.add_argument("--case", choices=("bare", "loop", "closed", "closed_hydro"),
                    help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.case:
        runs = {"bare": run_bare, "loop": run_loop, "closed": run_closed,
                "closed_hydro": lambda d: run_closed(d, "hydroelastic")}
        rtf = runs[args.case](args.duration)
        peak_mb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
        print(json.dumps({"case": args.case, "realtime_factor": rtf, "peak_memory_MB": peak_mb}))
        return 0
    results = {}
    cases = ["bare", "loop"] + (["closed"] if args.closed_loop else []) + \
        (["closed_hydro"] if args.closed_loop and args.hydroelastic else [])
    for case in cases:
        out = subprocess.run([sys.executable, __file__, "--case", case, "--duration",
                              str(args.duration)], capture_output=True, text=True, check=True)
        results[case] = json.loads(out.stdout.strip().splitlines()[-1])
    b, lp = results["bare"], results["loop"]
    print(f"{args.duration:.0f} s of standing on the platform tilting ±3° at 0.2 Hz (1 ms, SAP, "
          "point contact)")
    print(f"  bare plant (plant PD servos):     RTF {b['realtime_factor']:6.2f}   peak "
          f"{b['peak_memory_MB']:6.0f} MB")
    print(f"  plant + sensors + SEA (Python):   RTF {lp['realtime_factor']:6.2f}   peak "
          f"{lp['peak_memory_MB']:6.0f} MB")
    print(f"  ratio loop / bare:                {lp['realtime_factor'] / b['realtime_factor']:.2f}")
    for case, label in (("closed", "Exp. IV closed loop, point contact"),
                        ("closed_hydro", "Exp. IV closed loop, hydroelastic")):
        if case in results:
            c = results[case]
            print(f"  {label + ':':33s} RTF {c['realtime_factor']:6.2f}   peak "
                  f"{c['peak_memory_MB']:6.0f} MB   ratio to bare "
                  f"{c['realtime_factor'] / b['realtime_factor']:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
