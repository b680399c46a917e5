"""The ``coman-drake`` command line.

    coman-drake sysid --out DIR      identify stiffness and damping as in the paper's Fig. 3
    coman-drake stand --out DIR      stand with fixed references (optionally on a scenario)

Run ``coman-drake COMMAND --help`` for the options of each command.
"""

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np


def _progress(msg):
    print(msg, file=sys.stderr, flush=True)


def _json_default(o):
    if isinstance(o, (np.floating, np.integer)):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, np.bool_):
        return bool(o)
    raise TypeError(type(o))


def _load_scenario(args):
    from coman_drake.scenario import LoadScenario, Scenario
    return LoadScenario(args.scenario) if getattr(args, "scenario", None) else Scenario()


def cmd_sysid(args):
    """Runs the identification and writes metrics.json, log.npz and sysid.png."""
    from coman_drake.plotting import PlotSysId
    from coman_drake.sysid import RunIdentification, SysIdParams

    scenario = _load_scenario(args)
    params = SysIdParams(force_x_axis_N=args.force_x_axis, force_y_axis_N=args.force_y_axis)
    params.validate()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    result = RunIdentification(scenario, params, progress=None if args.quiet else _progress)
    m = dict(result["metrics"])
    m["wall_time_s"] = time.perf_counter() - t0
    (out / "metrics.json").write_text(json.dumps(m, indent=2, default=_json_default))
    arrays = {}
    for axis, r in result["raw"].items():
        for k, v in r.items():
            arrays[f"{axis}/{k}"] = np.asarray(v)
    np.savez_compressed(out / "log.npz", **arrays)
    from coman_drake.scenario import DumpScenario
    (out / "scenario.yaml").write_text(DumpScenario(scenario))
    PlotSysId(result, out / "sysid.png")
    print(f"stiffness x / y: {m['stiffness_x_Nm_per_rad']:.0f} / {m['stiffness_y_Nm_per_rad']:.0f}"
          f" N·m/rad (paper 2822 / 217)")
    print(f"damping ratio x / y: {m['damping_ratio_x']:.3f} / {m['damping_ratio_y']:.3f}"
          f" (paper 0.27 / 0.072)")
    print(f"viscous damping x / y: {m['damping_x_Nms_per_rad']:.1f} / "
          f"{m['damping_y_Nms_per_rad']:.2f} N·m·s/rad (paper 47 / 3.5)")
    print(f"wrote {out / 'metrics.json'}, {out / 'log.npz'}, {out / 'sysid.png'}")
    return 0


def cmd_stand(args):
    """Stands with fixed references on the scenario's platform; reports falls and slip."""
    from coman_drake.standing import RunStanding

    scenario = _load_scenario(args)
    if args.duration is not None:
        scenario.duration_s = args.duration
        scenario.validate()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    metrics, log = RunStanding(scenario, progress=None if args.quiet else _progress)
    (out / "metrics.json").write_text(json.dumps(metrics, indent=2, default=_json_default))
    np.savez_compressed(out / "log.npz", **log)
    from coman_drake.scenario import DumpScenario
    (out / "scenario.yaml").write_text(DumpScenario(scenario))
    print(json.dumps(metrics, indent=2, default=_json_default))
    return 0


def main(argv=None) -> int:
    """Entry point of ``coman-drake``."""
    parser = argparse.ArgumentParser(
        prog="coman-drake",
        description="COMAN balance on a changing slope (Li et al., Auton. Robots 2016) in Drake.")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")

    p = sub.add_parser("sysid", help="identify whole-robot stiffness and damping (paper Fig. 3)",
                       description=cmd_sysid.__doc__ + " The robot holds fixed joint "
                       "references; an external force at the COM pushes it slowly sideways, "
                       "then forwards, and is released.")
    p.add_argument("--out", required=True, help="output directory")
    p.add_argument("--scenario", help="YAML scenario (robot, contact) to identify; default: "
                   "the package defaults")
    p.add_argument("--force-x-axis", type=float, default=20.0,
                   help="peak lateral push for the x-axis test, N (default 20)")
    p.add_argument("--force-y-axis", type=float, default=20.0,
                   help="peak forward push for the y-axis test, N (default 20)")
    p.add_argument("--quiet", action="store_true", help="no progress messages")
    p.set_defaults(func=cmd_sysid)

    p = sub.add_parser("stand", help="stand with fixed references (no stabiliser)",
                       description=cmd_stand.__doc__)
    p.add_argument("--out", required=True, help="output directory")
    p.add_argument("--scenario", help="YAML scenario file (default: flat, still platform)")
    p.add_argument("--duration", type=float, help="override the scenario's duration, s")
    p.add_argument("--quiet", action="store_true", help="no progress messages")
    p.set_defaults(func=cmd_stand)

    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help()
        return 2
    try:
        return args.func(args)
    except ValueError as e:  # configuration errors: a clear message, no traceback
        print(f"coman-drake: error: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
