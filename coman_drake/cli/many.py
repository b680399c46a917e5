"""The commands over many runs: ``sweep``, ``envelope``, ``walking``, ``faults``."""

import dataclasses
import json
import os
from pathlib import Path

from coman_drake.cli._common import (
    _AddClusterArguments,
    _AddControllerArgument,
    _AddRobotArgument,
    _Controller,
    _existing_file,
    _ListRuns,
    _prepare_out,
    _progress,
    _WriteJson,
)
from coman_drake.plotting import (
    PlotEnvelopeCurves,
    PlotEnvelopeMap,
    PlotFaultSuite,
    PlotWalkingFamily,
    PlotWalkingRates,
)
from coman_drake.runs.envelope import Envelope, SweepRows
from coman_drake.runs.experiments import (
    EXPERIMENTS,
    RunExperiment,
)
from coman_drake.runs.faults import FAULT_CLASSES, RunFaultSuite, SuiteConfig, SuiteRuns
from coman_drake.runs.sweep import (
    ExpandSweep,
    FinishedRunIds,
    LoadSweepResults,
    ParseSweepSpec,
    RunSweep,
)
from coman_drake.runs.walking_family import (
    RUN_NAME_KEY,
    FormatWalkingReport,
    PooledWalkingReport,
    RunCaseRows,
    WalkingFamilyReport,
)
from coman_drake.scenario import LoadScenario


def cmd_sweep(args):
    """Runs a sweep spec on Dask (a local cluster or --scheduler) and writes DIR/runs/*.parquet."""
    spec = ParseSweepSpec(_existing_file(args.spec, "SPEC"))
    spec.paper_only = spec.paper_only or args.paper_only
    spec.controller = _Controller(args) or spec.controller
    spec.robot = args.robot or spec.robot
    if args.no_baseline:
        spec.baselines = []
    if args.workers is not None and args.workers < 1:
        raise ValueError(f"--workers = {args.workers}: accepted an integer >= 1")
    runs = ExpandSweep(spec)  # every scenario checked before anything runs
    if args.dry_run:
        finished = _ListRuns(runs, args.out, lambda run: (
            f"baseline={run.baseline}  seed={run.seed}  " + "  ".join(
                f"{k}={v:g}" if isinstance(v, float) else f"{k}={v}"
                for k, v in run.values.items())))
        probe = dataclasses.replace(runs[0].scenario, duration_s=1.0)
        probe.pushes = [p for p in probe.pushes if p.start_s < 1.0]
        probe.analysis = dataclasses.replace(probe.analysis, event_time_s=-1.0)
        metrics, _ = RunExperiment(probe)
        rtf = metrics["realtime_factor"] or 1.0
        todo = [r for r in runs if r.run_id not in finished]
        cpu = sum(r.scenario.duration_s for r in todo) / rtf
        print(f"{len(runs)} runs ({len(todo)} to do); measured real-time factor {rtf:.2f} → "
              f"about {cpu / 60:.1f} CPU minutes ({cpu / 60 / (args.workers or os.cpu_count() or 1):.1f}"
              f" min on {args.workers or os.cpu_count() or 1} workers)")
        return 0
    out = _prepare_out(args.out)
    summary = RunSweep(spec, out, workers=args.workers, scheduler=args.scheduler,
                       progress=None if args.quiet else _progress)
    print(f"{spec.name}: {summary['total']} runs, {summary['skipped']} already finished, "
          f"{summary['done']} run now ({summary['failed']} failed); rows in {out / 'runs'}")
    return 0


def cmd_faults(args):
    """Runs the sensor-fault suite (coman_drake.runs.faults) and writes its table and figure."""
    if args.workers is not None and args.workers < 1:
        raise ValueError(f"--workers = {args.workers}: accepted an integer >= 1")
    config = SuiteConfig(experiments=list(args.experiments), paper_only=args.paper_only,
                         controller=_Controller(args), robot=args.robot)
    if args.classes:
        config.classes = list(args.classes)
    if args.no_baseline:
        config.baseline = None
    if args.duration is not None:
        if not args.duration > 0:
            raise ValueError(f"--duration = {args.duration}: accepted range (0, 3600] s")
        config.duration_s = {e: float(args.duration) for e in config.experiments}
    if args.fault_start is not None:
        config.fault_start_s = float(args.fault_start)
    runs = SuiteRuns(config)  # every scenario checked before anything runs
    if args.dry_run:
        _ListRuns(runs, args.out, lambda run: (
            f"{run.values['experiment']}  {run.values['fault']}  {run.values['severity']} "
            f"{run.values['severity_unit']}  baseline={run.baseline}"))
        print(f"{len(runs)} runs")
        return 0
    out = _prepare_out(args.out)
    summary = RunFaultSuite(out, config, workers=args.workers, scheduler=args.scheduler,
                            progress=None if args.quiet else _progress)
    PlotFaultSuite(summary["table"], out / "faults.png")
    print(f"faults: {summary['total']} runs, {summary['skipped']} already finished, "
          f"{summary['done']} run now ({summary['failed']} failed); table in {out / 'faults.md'}")
    return 0


def _FinishedSweepDir(d: str) -> Path:
    """``d`` as a Path, refused unless it is a `coman-drake sweep` output with finished runs."""
    path = Path(d)
    if not (path / "sweep.yaml").is_file():
        raise ValueError(f"DIR {d!r}: no sweep.yaml (not a `coman-drake sweep` output)")
    if not FinishedRunIds(path):
        raise ValueError(f"DIR {d!r}: no finished runs under runs/")
    return path


def _RunDirCase(d: str) -> list:
    """The two rows (``RunCaseRows``) of the `coman-drake run` output ``d``, refused unless it
    is one of a walking scenario with its no-stabilizer baseline beside it.
    """
    path = Path(d)
    if not (path / "metrics.json").is_file():
        raise ValueError(f"--runs {d!r}: no metrics.json (not a `coman-drake run` output)")
    try:
        metrics = json.loads((path / "metrics.json").read_text())
    except json.JSONDecodeError as e:
        raise ValueError(f"--runs {d!r}: metrics.json is not JSON ({e})") from None
    scenario = LoadScenario(path / "scenario.yaml") if (path / "scenario.yaml").is_file() else None
    try:
        return RunCaseRows(metrics, scenario=scenario)
    except ValueError as e:
        raise ValueError(f"--runs {d!r}: {e}") from None


def cmd_envelope(args):
    """Success-rate maps and curves of a finished (or partial) sweep; writes envelope.json."""
    out = _FinishedSweepDir(args.dir)
    more = [_FinishedSweepDir(d) for d in args.more]
    env = Envelope(out, *more)
    spec, rows = SweepRows(out, *more)
    grid = env["grid_axes"]
    if args.axes:
        unknown = [a for a in args.axes if a not in grid]
        if unknown:
            raise ValueError(f"--axes {unknown}: accepted two of the swept grid axes {grid}")
        pair = args.axes
    else:
        pair = grid[:2]
    written = [out / "envelope.json"]
    if len(pair) == 2:
        written.append(PlotEnvelopeMap(rows, spec.success, pair, out / "envelope_map.png",
                                       title=spec.name))
    if grid:
        written.append(PlotEnvelopeCurves(env, out / "envelope_curves.png"))
    _WriteJson(out / "envelope.json", env)
    for config, o in sorted(env["overall"].items()):
        low, high = o["wilson95"]
        print(f"{config}: success {o['success_rate']:.0%} of {o['runs']} runs (95 % interval "
              f"{low:.0%}-{high:.0%})")
    for field, per in env["axes"].items():
        for config, curve in sorted(per.items()):
            print(f"{field}, {config}: survivable from {curve['smallest_survivable']} to "
                  f"{curve['largest_survivable']}")
    print("wrote " + ", ".join(str(p) for p in written))
    return 0


def cmd_walking(args):
    """Judges walking families (sweeps of walking scenarios run beside the no-stabiliser baseline):
    per case, the stabilised / baseline ratio of the vertical-force variability and of the edge
    loading, the torso's ranges and both outcomes; per family, the acceptance items. A family
    given as its spec is run first (on Dask, resumable, into OUT/<spec name>). Writes
    OUT/walking.json, walking.md and walking.png, and walking_rates.png (each case's outcome
    against the plate's peak rate about x and y, from the sweep specs).
    With ``--runs``, single `coman-drake run` outputs of walking scenarios (each with its
    no-stabilizer baseline beside it, e.g. exp5, exp5-sagittal, exp5-lateral) form one more
    group, judged on its own and in the pooled reading with the families.
    """
    if not args.dirs and not args.runs:
        raise ValueError("walking: give at least one sweep DIR or SPEC, or one --runs RUN_DIR")
    # Everything given is checked before anything is written or run.
    given = [("spec", ParseSweepSpec(_existing_file(d, "SPEC"))) if d.endswith((".yaml", ".yml"))
             else ("dir", _FinishedSweepDir(d)) for d in args.dirs]
    run_cases, names = [], []
    for d in args.runs:
        case = _RunDirCase(d)
        if case[0][RUN_NAME_KEY] in names:
            raise ValueError(f"--runs {d!r}: a second run of {case[0][RUN_NAME_KEY]!r}")
        names.append(case[0][RUN_NAME_KEY])
        run_cases += case
    out = _prepare_out(args.out)
    reports, families = [], []
    for kind, item in given:
        if kind == "spec":  # a family spec: run it first (resumable)
            item.paper_only = item.paper_only or args.paper_only
            item.controller = _Controller(args) or item.controller
            item.robot = args.robot or item.robot
            path = out / item.name
            RunSweep(item, path, workers=args.workers, scheduler=args.scheduler,
                     progress=None if args.quiet else _progress)
        else:
            path = item
        spec = ParseSweepSpec(path / "sweep.yaml")
        rows = LoadSweepResults(path).to_pylist()
        reports.append(WalkingFamilyReport(rows, name=spec.name, spec=spec))
        families.append((spec.name, rows, spec))
    if run_cases:
        name = "runs: " + ", ".join(names)
        reports.append(WalkingFamilyReport(run_cases, name=name))
        families.append((name, run_cases))
    # With several families, also all their cases at once, beside the per-family reading.
    pooled = PooledWalkingReport(families) if len(families) > 1 else None
    _WriteJson(out / "walking.json", {"families": reports, "pooled": pooled})
    text = "\n".join(FormatWalkingReport(r) for r in reports)
    if pooled is not None:
        text += ("\nThe cases of every family above judged together (a looser reading than "
                 "per family):\n\n" + FormatWalkingReport(pooled))
    (out / "walking.md").write_text(text)
    PlotWalkingFamily(reports, out / "walking.png")
    rated = any(c["platform_peak_rate_deg_s"] is not None for r in reports for c in r["cases"])
    if rated:
        PlotWalkingRates(reports, out / "walking_rates.png")
    for r in reports + ([pooled] if pooled is not None else []):
        s = r["summary"]
        ratio = "–" if s["grf_ratio_median"] is None else f"{s['grf_ratio_median']:.2f}"
        missed = [k for k, ok in s["items"].items() if not ok]
        verdict = "met" if s["met"] else f"missed ({', '.join(missed)})"
        print(f"{r['name']}: {s['cases']} cases; lost where the baseline walks "
              f"{s['fell_where_baseline_walks']}; GRF ratio median {ratio}; acceptance {verdict}")
    written = "walking.json, walking.md, walking.png" + (", walking_rates.png" if rated else "")
    print(f"wrote {out}/{written}")
    return 0


def AddCommands(sub):
    """Adds ``sweep``, ``envelope``, ``walking`` and ``faults`` to the subparsers ``sub``."""
    p = sub.add_parser("sweep", help="run a sweep spec (many runs) on Dask, rows to Parquet",
                       description=cmd_sweep.__doc__ + " The spec (YAML: base, duration_s, axes, "
                       "repeats, seed, baselines, success) is expanded into runs, each with a "
                       "stable id; finished runs are skipped when the same spec is run again "
                       "(a run that raised, status 'error', is run again).")
    p.add_argument("spec", help="sweep spec YAML (e.g. coman_drake/runs/sweeps/*.yaml)")
    p.add_argument("--out", required=True, help="output directory (rows in OUT/runs/)")
    _AddClusterArguments(p)
    p.add_argument("--dry-run", action="store_true",
                   help="list the runs and estimate the CPU time; run nothing")
    p.add_argument("--quiet", action="store_true", help="no progress messages")
    p.add_argument("--no-baseline", action="store_true",
                   help="stabilised runs only: the spec's baselines left out")
    _AddControllerArgument(p)
    _AddRobotArgument(p)
    p.set_defaults(func=cmd_sweep)

    p = sub.add_parser("envelope", help="success-rate maps of a sweep's results",
                       description=cmd_envelope.__doc__ + " Stabilised beside each baseline on "
                       "one colour scale with the 50 % boundary; per axis the largest value at "
                       "which at least half the runs succeed; Monte Carlo success rates with "
                       "95 % Wilson intervals.")
    p.add_argument("dir", help="the --out directory of `coman-drake sweep` (envelope.json and "
                   "the figures are written there)")
    p.add_argument("more", nargs="*", metavar="MORE",
                   help="--out directories of the same spec run with another stabiliser "
                   "(--controller) or --no-baseline, read beside DIR: one configuration per "
                   "stabiliser")
    p.add_argument("--axes", nargs=2, metavar=("X", "Y"),
                   help="the two grid axes of the map (default: the first two)")
    p.set_defaults(func=cmd_envelope)

    p = sub.add_parser("walking", help="walking families: stabilised vs baseline, case by "
                       "case, against the walking acceptance", description=cmd_walking.__doc__)
    p.add_argument("dirs", nargs="*", metavar="DIR|SPEC",
                   help="--out directories of `coman-drake sweep` over walking specs "
                   "(e.g. walking_train_*), one family each; or the specs themselves "
                   "(SPEC.yaml: run first, into OUT/<spec name>, resuming what is there)")
    p.add_argument("--runs", nargs="+", default=[], metavar="RUN_DIR",
                   help="--out directories of `coman-drake run` of walking scenarios with their "
                   "baseline beside them (e.g. exp5, exp5-sagittal, exp5-lateral): one more "
                   "group, also in the pooled reading")
    p.add_argument("--out", required=True, help="output directory")
    _AddClusterArguments(p)
    _AddControllerArgument(p)
    _AddRobotArgument(p)
    p.add_argument("--quiet", action="store_true", help="no progress messages")
    p.set_defaults(func=cmd_walking)

    p = sub.add_parser("faults", help="the sensor-fault suite: exp4 and a walking run under each "
                       "fault class at graded severity", description=cmd_faults.__doc__ +
                       " Classes: " + ", ".join(FAULT_CLASSES) + ". Each stabilised exp4 run is "
                       "beside the paper's naive-estimator baseline (no X∩Y∩F logic); the walking "
                       "run takes every other severity. Runs on Dask like a sweep (resumable); "
                       "writes faults.json, faults.md and faults.png.")
    p.add_argument("--out", required=True, help="output directory (rows in OUT/runs/)")
    p.add_argument("--experiments", nargs="+", default=["exp4", "exp5"],
                   choices=sorted(EXPERIMENTS), help="bases (default: exp4 exp5)")
    p.add_argument("--classes", nargs="+", choices=list(FAULT_CLASSES),
                   help="fault classes (default: all)")
    p.add_argument("--duration", type=float,
                   help="run length for every experiment, s (default: exp4 15, exp5 16)")
    p.add_argument("--fault-start", type=float, default=None,
                   help="when the faults start, s (default 6.0)")
    p.add_argument("--no-baseline", action="store_true", help="stabilised runs only")
    _AddClusterArguments(p)
    p.add_argument("--dry-run", action="store_true", help="list the runs; run nothing")
    p.add_argument("--quiet", action="store_true", help="no progress messages")
    _AddControllerArgument(p)
    _AddRobotArgument(p)
    p.set_defaults(func=cmd_faults)

