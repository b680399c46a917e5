#!/usr/bin/env python3
"""Real-time factors side by side: every case against its own bare plant, in one run.

Every case simulates the same discrete plant (robot + platform, 1 ms, SAP) for the same
duration, each run in its own subprocess (so that the peak memory, max RSS, is per case), the
cases interleaved and repeated (``--repeats``, at least 5: the machine's speed drifts) and the
median reported, in wall time and in CPU time (the process's own, ``time.process_time``):

- ``bare``: the MultibodyPlant alone, point contact, the joints held by the plant's own implicit
  PD servos (no Python system in the loop), on the platform tilting ±3° at 0.2 Hz;
- ``bare_hydro``: the same with hydroelastic soles;
- ``bare_ft``, ``bare_hydro_ft``: those bare plants with one Python probe that evaluates the
  plant's reaction forces (the foot F/T sensors' source) every tick, beside ``bare_probe`` and
  ``bare_hydro_probe``, the same probe reading nothing: the difference is the C++ cost of the
  F/T reactions alone, which the sensors pay every tick (a sensor cannot read less: the
  reactions come for every joint at once);
- ``loop``: plant, ComanSensors, SeriesElasticActuators, platform and push sources, fixed joint
  references, on the same platform (``RunStanding``: with its fall monitor and its logger of
  ten sensor signals every 10 ms; the actuators read the plant's joint state, so the sensors
  compute their kinematics only for the logger and the monitor, and sample the F/T every tick);
- ``closed``: Experiment IV, the whole stabiliser of Fig. 7 in the loop
  (``RunExperiment``), point contact;
- ``closed_hydro``: the same with hydroelastic soles (compared with ``bare_hydro``).

``--profile`` then prints the per-block µs per tick of the closed loop
(``benchmarks/profile_tick.py``), ``--sweep`` the sweep throughput on 1 and 2 workers
(``benchmarks/sweep.py``). ``--json FILE`` writes every figure. Targets: closed / bare ≥ 0.5,
loop / bare ≥ 0.7, closed_hydro / bare_hydro ≥ 0.5, sweep 2 / 1 workers ≥ 1.8.

    python benchmarks/realtime.py --duration 10 --repeats 5 --profile --sweep
"""

import argparse
import json
import resource
import statistics
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
#: The shortest run, s: ten log periods of the closed loop's metrics.
MIN_DURATION_S = 0.05
#: Every case, in the order they run within a repeat.
CASES = ("bare", "bare_hydro", "loop", "closed", "closed_hydro", "bare_probe", "bare_ft",
         "bare_hydro_probe", "bare_hydro_ft")
#: The cases run unless ``--cases`` names others (the probes are asked for by name).
DEFAULT_CASES = CASES[:5]
#: Each case's bare plant (the ratio's denominator) and label.
BARE_OF = {"loop": "bare", "closed": "bare", "closed_hydro": "bare_hydro",
           "bare_probe": "bare", "bare_ft": "bare", "bare_hydro_probe": "bare_hydro",
           "bare_hydro_ft": "bare_hydro"}
LABELS = {"bare": "bare plant, point contact (plant PD servos)",
          "bare_hydro": "bare plant, hydroelastic soles",
          "loop": "plant + sensors + SEA, fixed references",
          "closed": "Exp. IV closed loop, point contact",
          "closed_hydro": "Exp. IV closed loop, hydroelastic",
          "bare_probe": "bare, point + a Python probe per tick",
          "bare_ft": "bare, point + the probe reading F/T reactions",
          "bare_hydro_probe": "bare, hydroelastic + a Python probe per tick",
          "bare_hydro_ft": "bare, hydroelastic + the probe reading F/T"}


def _scenario(duration_s):
    from coman_drake.robot.platform import AxisMotion, PlatformParams
    from coman_drake.scenario import Scenario
    motion = AxisMotion(type="sinusoid", amplitude_deg=3.0, frequency_hz=0.2)
    return Scenario(duration_s=duration_s, platform=PlatformParams(roll=motion, pitch=motion))


def _Timed(simulate, duration_s):
    """(wall s, CPU s) of ``simulate()``."""
    wall, cpu = time.perf_counter(), time.process_time()
    simulate()
    return time.perf_counter() - wall, time.process_time() - cpu


def _AddProbe(builder, plant, read_reactions: bool):
    """A Python system with a periodic event every 1 ms that evaluates the plant's reaction
    forces (``read_reactions``) or nothing: what a sensor reading the F/T reactions adds.
    """
    from pydrake.common.value import AbstractValue
    from pydrake.multibody.math import SpatialForce
    from pydrake.systems.framework import EventStatus, LeafSystem

    class Probe(LeafSystem):
        def __init__(self):
            super().__init__()
            self._port = self.DeclareAbstractInputPort(
                "reaction_forces", AbstractValue.Make([SpatialForce()]))
            self.DeclarePeriodicPublishEvent(0.001, 0.0, self._Read)

        def _Read(self, context):
            if read_reactions:
                self._port.Eval(context)
            return EventStatus.Succeeded()

    probe = builder.AddSystem(Probe())
    builder.Connect(plant.get_reaction_forces_output_port(), probe.get_input_port())


def run_bare(duration_s, contact="point", probe=None):
    """The plant alone, joints held by the plant's own PD servos: (wall s, CPU s).

    ``probe``: None, "empty" or "reactions" (:func:`_AddProbe`).
    """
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
    sc.contact.model = contact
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
    if probe is not None:
        _AddProbe(builder, plant, probe == "reactions")
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    pc = plant.GetMyMutableContextFromRoot(context)
    SetStandingState(plant, pc, q, PlatformPose(0.0, 0.0), robot)
    sim = Simulator(diagram, context)
    sim.Initialize()
    return _Timed(lambda: sim.AdvanceTo(duration_s), duration_s)


def run_loop(duration_s):
    """The package's model: plant + sensors + SEA, fixed references: (wall s, CPU s) of the
    whole run (build, simulation, metrics).
    """
    from coman_drake.runs.standing import RunStanding
    times = {}

    def Run():
        times["metrics"] = RunStanding(_scenario(duration_s))[0]

    wall, cpu = _Timed(Run, duration_s)
    if times["metrics"]["fell"]:
        raise RuntimeError(f"the robot fell: {times['metrics']['fall_reason']}")
    # the simulation's own share: the run's RTF is simulated s per simulation wall s
    sim_wall = duration_s / times["metrics"]["realtime_factor"]
    return sim_wall, cpu * sim_wall / wall


def run_closed(duration_s, contact="point"):
    """Experiment IV in closed loop: (wall s, CPU s) of the simulation."""
    from coman_drake.runs.experiments import LoadExperiment, RunExperiment
    sc = LoadExperiment("exp4")
    sc.duration_s = duration_s
    sc.contact.model = contact
    times = {}

    def Run():
        times["metrics"] = RunExperiment(sc)[0]

    wall, cpu = _Timed(Run, duration_s)
    if times["metrics"]["fell"]:
        raise RuntimeError(f"the robot fell: {times['metrics']['fall_reason']}")
    sim_wall = duration_s / times["metrics"]["realtime_factor"]
    return sim_wall, cpu * sim_wall / wall


def _Case(case, duration_s) -> dict:
    """One run of ``case`` in a subprocess: its RTFs (wall, CPU) and peak memory."""
    out = subprocess.run([sys.executable, __file__, "--case", case, "--duration",
                          str(duration_s)], capture_output=True, text=True)
    if out.returncode != 0:
        raise RuntimeError(f"case {case}: {out.stderr.strip().splitlines()[-1:]}")
    return json.loads(out.stdout.strip().splitlines()[-1])


def _Progress(message):
    print(message, file=sys.stderr, flush=True)


def Measure(cases, duration_s, repeats, progress=_Progress) -> dict:
    """Every case ``repeats`` times, interleaved; per case the runs and their medians."""
    runs = {case: [] for case in cases}
    for k in range(repeats):
        for case in cases:
            runs[case].append(_Case(case, duration_s))
            progress(f"  repeat {k + 1}/{repeats}: {case:12s} RTF wall "
                     f"{runs[case][-1]['rtf_wall']:.3f}, CPU {runs[case][-1]['rtf_cpu']:.3f}")
    result = {}
    for case, values in runs.items():
        result[case] = {key: statistics.median(v[key] for v in values)
                        for key in ("rtf_wall", "rtf_cpu", "peak_memory_MB")}
        result[case]["runs"] = values
    for case, bare in BARE_OF.items():
        if case in result and bare in result:
            for key in ("rtf_wall", "rtf_cpu"):
                result[case][f"ratio_{key}"] = result[case][key] / result[bare][key]
    return result


def main():
    """Runs the cases (interleaved, in subprocesses) and prints the comparison."""
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--duration", type=float, default=10.0, help="simulated time, s (default 10)")
    ap.add_argument("--repeats", type=int, default=5,
                    help="interleaved runs per case, the median reported (default 5, >= 1)")
    ap.add_argument("--cases", default=",".join(DEFAULT_CASES),
                    help=f"comma-separated, of {list(CASES)} (default: "
                         f"{','.join(DEFAULT_CASES)})")
    ap.add_argument("--profile", action="store_true",
                    help="also the closed loop's per-block µs per tick (profile_tick.py)")
    ap.add_argument("--sweep", action="store_true",
                    help="also the sweep throughput on 1 and 2 workers (sweep.py)")
    ap.add_argument("--json", help="write every figure to this JSON file")
    ap.add_argument("--case", choices=CASES, help=argparse.SUPPRESS)
    args = ap.parse_args()
    if not args.duration >= MIN_DURATION_S:
        ap.error(f"--duration = {args.duration}: accepted >= {MIN_DURATION_S} s (the closed "
                 "loop's metrics need logged samples)")
    if args.repeats < 1:
        ap.error(f"--repeats = {args.repeats}: accepted an integer >= 1")
    if args.case:
        runs = {"bare": run_bare, "bare_hydro": lambda d: run_bare(d, "hydroelastic"),
                "loop": run_loop, "closed": run_closed,
                "closed_hydro": lambda d: run_closed(d, "hydroelastic"),
                "bare_probe": lambda d: run_bare(d, probe="empty"),
                "bare_ft": lambda d: run_bare(d, probe="reactions"),
                "bare_hydro_probe": lambda d: run_bare(d, "hydroelastic", probe="empty"),
                "bare_hydro_ft": lambda d: run_bare(d, "hydroelastic", probe="reactions")}
        wall, cpu = runs[args.case](args.duration)
        peak_mb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
        print(json.dumps({"case": args.case, "rtf_wall": args.duration / wall,
                          "rtf_cpu": args.duration / cpu, "peak_memory_MB": peak_mb}))
        return 0
    cases = [c.strip() for c in args.cases.split(",") if c.strip()]
    unknown = [c for c in cases if c not in CASES]
    if unknown:
        ap.error(f"--cases {unknown}: accepted {list(CASES)}")
    result = Measure(cases, args.duration, args.repeats)
    print(f"{args.duration:g} s on the platform tilting (1 ms, SAP); median of {args.repeats} "
          "interleaved runs per case")
    print(f"  {'case':44s} {'RTF wall':>9s} {'RTF CPU':>8s} {'ratio wall':>10s} "
          f"{'ratio CPU':>9s} {'peak MB':>8s}")
    for case in cases:
        r = result[case]
        ratio = (f"{r['ratio_rtf_wall']:10.2f} {r['ratio_rtf_cpu']:9.2f}"
                 if "ratio_rtf_wall" in r else f"{'1':>10s} {'1':>9s}")
        print(f"  {LABELS[case]:44s} {r['rtf_wall']:9.3f} {r['rtf_cpu']:8.3f} {ratio} "
              f"{r['peak_memory_MB']:8.0f}")
    for plain, probe, ft in (("bare", "bare_probe", "bare_ft"),
                             ("bare_hydro", "bare_hydro_probe", "bare_hydro_ft")):
        if probe in result and ft in result:  # µs per 1 ms tick (the simulated step)
            per_tick = {c: 1e3 / result[c]["rtf_wall"] for c in (plain, probe, ft)
                        if c in result}
            result[ft]["reactions_us_per_tick"] = per_tick[ft] - per_tick[probe]
            print(f"  {ft}: the F/T reactions cost {per_tick[ft] - per_tick[probe]:.0f} µs per "
                  f"tick (probe reading them − probe reading nothing)"
                  + (f"; the bare step {per_tick[plain]:.0f} µs" if plain in per_tick else ""))
    for case, target in (("closed", 0.5), ("loop", 0.7), ("closed_hydro", 0.5)):
        if "ratio_rtf_wall" in result.get(case, {}):
            got = result[case]["ratio_rtf_wall"]
            print(f"  {case} / {BARE_OF[case]}: {got:.2f} (target >= {target}: "
                  f"{'met' if got >= target else 'missed'})")
    if args.sweep:
        sys.path.insert(0, str(HERE))
        import sweep as sweep_bench

        r = sweep_bench.MeasureAll(6, 3.0, 3, progress=_Progress)
        result["sweep"] = r
        print(f"  sweep throughput (6 runs of 3 s, median of 3 rounds): 1 worker "
              f"{r['dask_1']:.2f}, 2 workers {r['dask_2']:.2f} runs/min, ratio "
              f"{r['dask_ratio']:.2f} (target >= 1.8); the same runs on a plain process pool "
              f"(no Dask): ratio {r['pool_ratio']:.2f}")
    if args.profile:
        out = subprocess.run([sys.executable, str(HERE / "profile_tick.py"), "--duration",
                              str(args.duration)], capture_output=True, text=True, check=True)
        result["profile"] = out.stdout
        print(out.stdout)
    if args.json:
        Path(args.json).write_text(json.dumps(result, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
