"""``coman-drake comtest run`` (the COMTEST bench on the simulated platform) and ``coman-drake
comtest score`` (one recorded trial, simulated, hardware or human, scored by the same code).
"""

import json
import os

from coman_drake._internal import comtest
from coman_drake.bench.comtest import (
    AXES,
    CONFIGURATIONS,
    PROTOCOLS,
    BenchConfig,
    BenchRuns,
    MinSamples,
    RunBench,
    ScoreResponse,
)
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
from coman_drake.plotting.comtest import IndicatorTable, PlotComtestBode, PlotScoredTrial


def _Names(text: str, what: str, accepted) -> list:
    names = [n.strip() for n in text.split(",") if n.strip()]
    bad = [n for n in names if n not in accepted]
    if not names or bad:
        raise ValueError(f"{what} {text!r}: accepted a comma-separated list of {list(accepted)}")
    return names


def _Amplitudes(text):
    if text is None:
        return None
    try:
        values = [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        values = []
    if not values or not all(0 < v <= 30 for v in values):
        raise ValueError(f"--amplitudes {text!r}: accepted a comma-separated list of numbers in "
                         "(0, 30] deg peak to peak")
    return values


def _Summary(summary: dict) -> dict:
    """What ``comtest_summary.json`` keeps: counts, wall times, the prediction's checks."""
    checks = {f"{axis}/{configuration}": {
        "neutral_share": p["neutral_share"],
        "plate_tracking_gain_range": [float(min(abs(p["plate_frf"]))),
                                      float(max(abs(p["plate_frf"])))]}
        for (axis, configuration), p in summary["predictions"].items()}
    return {k: summary[k] for k in ("total", "skipped", "done", "failed", "wall_time_s")} | {
        "prediction_checks": checks}


def cmd_comtest_run(args):
    """Runs the COMTEST bench: every trial (protocol × axis × amplitude × configuration) on Dask
    through the sweep machinery (one Parquet row per trial in OUT/runs/, resumable), scores each
    as the benchmark does, and predicts the PRTS FRF by linearising the loop.
    """
    if args.workers is not None and args.workers < 1:
        raise ValueError(f"--workers = {args.workers}: accepted an integer >= 1")
    config = BenchConfig(protocols=_Names(args.protocols, "--protocols", PROTOCOLS),
                         axes=_Names(args.axes, "--axes", AXES),
                         amplitudes_pp_deg=_Amplitudes(args.amplitudes),
                         configurations=_Names(args.configurations, "--configurations",
                                               CONFIGURATIONS),
                         sensing=args.sensing, sensing_seed=args.sensing_seed,
                         paper_only=args.paper_only,
                         controller=_Controller(args), robot=args.robot).validate()
    runs = BenchRuns(config)  # every scenario checked before anything runs
    if args.dry_run:
        finished = _ListRuns(runs, args.out, lambda run: (
            f"{run.values['protocol']:13s} {run.values['axis']:5s} "
            f"{run.values['amplitude_pp_deg']:5g} deg  {run.values['configuration']}  "
            f"({run.scenario.duration_s:.1f} s)"))
        todo = sum(r.scenario.duration_s for r in runs if r.run_id not in finished)
        print(f"{len(runs)} trials; {todo / 60:.1f} simulated minutes to run "
              f"on {args.workers or os.cpu_count() or 1} workers")
        return 0
    out = _prepare_out(args.out)
    summary = RunBench(out, config, workers=args.workers, scheduler=args.scheduler,
                       progress=None if args.quiet else _progress)
    records = summary["records"]
    _WriteJson(out / "comtest.json", records)
    _WriteJson(out / "comtest_summary.json", _Summary(summary))
    for axis in config.axes:
        if "prts" in config.protocols:
            PlotComtestBode(records, axis, out / f"comtest_bode_{axis}.png")
    tables = [f"## {name}\n\n{IndicatorTable(records, protocol)}"
              for protocol, name in (("raised_cosine", "Raised cosine"), ("sinusoid", "Sinusoid"))
              if protocol in config.protocols]
    if tables:
        (out / "comtest.md").write_text("\n".join(tables))
    fell = sum(1 for r in records if r["fell"])
    print(f"comtest: {summary['total']} trials, {summary['skipped']} already finished, "
          f"{summary['done']} run now ({summary['failed']} failed, {fell} fell); "
          f"trials {summary['wall_time_s']['trials']:.0f} s, total "
          f"{summary['wall_time_s']['total']:.0f} s wall; records in {out / 'comtest.json'}")
    return 0


def cmd_comtest_score(args):
    """Scores one recorded trial (CSV: a header row, then time in s from 0 and sway in deg at
    100 Hz, aligned with the stimulus file's samples) against the protocol's standard stimulus,
    with the code that scores the simulated trials; writes OUT/comtest.json (and, for the PRTS,
    OUT/comtest.png).
    """
    path = _existing_file(args.trial, "TRIAL")
    if not 0 < args.amplitude_pp_deg <= 30:
        raise ValueError(f"--amplitude-pp-deg = {args.amplitude_pp_deg}: accepted range (0, 30]")
    _, sway = comtest.ReadTrialCsv(path, min_rows=MinSamples(args.protocol))
    score = ScoreResponse(args.protocol, args.amplitude_pp_deg, sway, args.axis)
    out = _prepare_out(args.out)
    record = {"trial": str(path), "protocol": args.protocol, "axis": args.axis,
              "amplitude_pp_deg": args.amplitude_pp_deg, "samples": int(len(sway)), **score}
    _WriteJson(out / "comtest.json", record)
    if args.protocol == "prts":
        PlotScoredTrial(score, out / "comtest.png", title=f"{path.name}, "
                        f"{args.amplitude_pp_deg:g}° p-p PRTS")
        line = "gain " + " ".join(f"{g:.2f}" for g in score["gain"])
        if score["human_likeness"] is not None:
            line += f"; human likeness {score['human_likeness']:.3f}"
    else:
        line = json.dumps({k: v for k, v in score.items() if isinstance(v, (int, float))})
    print(f"comtest score: {path.name}: {line}; written {out / 'comtest.json'}")
    return 0


def AddCommands(sub):
    """Adds ``comtest`` (with ``run`` and ``score``) to the subparsers ``sub``."""
    top = sub.add_parser("comtest", help="the Eurobench COMTEST bench: run it on the simulated "
                         "platform, or score a recorded trial",
                         description="The Eurobench COMTEST benchmark (posture control on a "
                         "tilting support): `run` the bench, `score` a recorded trial.")
    commands = top.add_subparsers(dest="comtest_command", metavar="COMMAND", required=True)
    p = commands.add_parser("run", help="run and score every trial of the bench",
                            description=cmd_comtest_run.__doc__ + " Writes comtest.json (one "
                            "record per trial), comtest_summary.json, comtest_bode_<axis>.png "
                            "and comtest.md (the transient and sinusoid indicators).")
    p.add_argument("--out", required=True, help="output directory (rows in OUT/runs/)")
    p.add_argument("--protocols", default=",".join(PROTOCOLS),
                   help=f"comma-separated, of {list(PROTOCOLS)} (default: all)")
    p.add_argument("--axes", default=",".join(AXES),
                   help="comma-separated, of pitch (the protocol's) and roll (default: both)")
    p.add_argument("--amplitudes", default=None,
                   help="peak-to-peak amplitudes, deg, comma-separated, for every protocol "
                   "(default: 0.5,1,2,4,8,16 for the PRTS, 1,4,16 for the others)")
    p.add_argument("--configurations", default=",".join(CONFIGURATIONS),
                   help="comma-separated, of stabilised (as shipped) and the paper's baselines "
                   "no_adaptation, no_stabilizer (default: all three)")
    p.add_argument("--sensing", choices=("ideal", "coman"), default="ideal",
                   help="sensing preset of every trial (default ideal)")
    p.add_argument("--sensing-seed", type=int, default=0, help="seed of the sensing noise")
    _AddClusterArguments(p)
    _AddControllerArgument(p)
    _AddRobotArgument(p)
    p.add_argument("--dry-run", action="store_true", help="list the trials; run nothing")
    p.add_argument("--quiet", action="store_true", help="no progress messages")
    p.set_defaults(func=cmd_comtest_run)

    p = commands.add_parser("score", help="score one recorded trial (CSV: time s, sway deg)",
                            description=cmd_comtest_score.__doc__)
    p.add_argument("trial", metavar="TRIAL.csv", help="the recorded trial")
    p.add_argument("--protocol", choices=list(PROTOCOLS), default="prts",
                   help="the trial's protocol (default prts)")
    p.add_argument("--amplitude-pp-deg", type=float, default=1.0,
                   help="the stimulus's peak-to-peak amplitude, deg (default 1)")
    p.add_argument("--axis", choices=list(AXES), default="pitch",
                   help="the tilt axis (the human reference is about pitch; default pitch)")
    p.add_argument("--out", required=True, help="output directory")
    p.set_defaults(func=cmd_comtest_score)


__all__ = ["AddCommands"]
