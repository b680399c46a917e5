"""The ``coman-drake`` command line.

    coman-drake sysid --out DIR      identify stiffness and damping as in the paper's Fig. 3
    coman-drake stand --out DIR      stand with fixed references (optionally on a scenario)
    coman-drake run exp4 --out DIR   run a paper experiment in closed loop, with its baseline
    coman-drake linearize --out DIR  linearised stability of the reduced model and the full loop
    coman-drake sweep SPEC --out DIR many runs over scenario fields on Dask, rows to Parquet
    coman-drake envelope DIR         success-rate maps and largest survivable values of a sweep
    coman-drake faults --out DIR     exp4 and a walking run under each sensor fault, graded
    coman-drake walking DIR... --out OUT  walking families (and --runs): stabilised vs baseline

Run ``coman-drake COMMAND --help`` for the options of each command.
"""

import argparse
import dataclasses
import json
import os
import sys
import time
from pathlib import Path

import numpy as np
import yaml
from pydrake.geometry import Meshcat, MeshcatParams

from coman_drake import analysis
from coman_drake.diagram import AdmittanceParamsOf
from coman_drake.plotting import (
    PlotEnvelopeCurves,
    PlotEnvelopeMap,
    PlotExperiment,
    PlotFaultSuite,
    PlotStabilityMaps,
    PlotSupportPhaseModes,
    PlotSysId,
    PlotTorsoFeedbackLimits,
    PlotWalking,
    PlotWalkingFamily,
    PlotWalkingRates,
)
from coman_drake.robot.sensor_faults import PRESET_NAMES
from coman_drake.runs.envelope import Envelope
from coman_drake.runs.experiments import (
    EXPERIMENTS,
    ApplyBaseline,
    LoadExperiment,
    PaperOnly,
    RunExperiment,
)
from coman_drake.runs.faults import FAULT_CLASSES, RunFaultSuite, SuiteConfig, SuiteRuns
from coman_drake.runs.metrics import StrictJson
from coman_drake.runs.standing import RunStanding
from coman_drake.runs.sweep import (
    ExpandSweep,
    FinishedRunIds,
    LoadSweepResults,
    ParseSweepSpec,
    RunSweep,
)
from coman_drake.runs.sysid import PendulumInertia, RunIdentification, SysIdParams
from coman_drake.runs.walking_family import (
    RUN_NAME_KEY,
    FormatWalkingReport,
    PooledWalkingReport,
    RunCaseRows,
    WalkingFamilyReport,
)
from coman_drake.scenario import DumpScenario, LoadScenario, Scenario, ScenarioError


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


def _WriteJson(path: Path, value):
    """Writes ``value`` as strict JSON (no NaN or Infinity: ``StrictJson`` makes them null)."""
    path.write_text(json.dumps(StrictJson(value), indent=2, default=_json_default,
                               allow_nan=False))


def _load_file(path: str, what: str):
    """Loads and validates the scenario file ``path``; errors name ``what`` (the argument)."""
    if not Path(path).is_file():
        raise ScenarioError(f"{what} {path!r}: no such scenario file (missing or not a file)")
    try:
        return LoadScenario(Path(path))  # a Path: never read as YAML text
    except ScenarioError as e:
        raise ScenarioError(f"{what} {path!r}: {e}") from None


def _load_scenario(args):
    """The ``--scenario`` file, validated, or the default :class:`Scenario`."""
    path = getattr(args, "scenario", None)
    return Scenario() if path is None else _load_file(path, "--scenario")


def _override_duration(scenario, duration_s):
    """Sets ``scenario.duration_s`` to ``--duration`` (s, None: kept) and re-validates it.

    Raises:
        ValueError: ``--duration`` not a positive finite number, or a scenario that does not
            fit the new duration (a push or the analysis event after the run's end); the
            message names ``--duration`` and the field.
    """
    if duration_s is None:
        return scenario
    if not (np.isfinite(duration_s) and duration_s > 0.0):
        raise ValueError(f"--duration = {duration_s}: accepted range (0, inf) s")
    scenario.duration_s = duration_s
    try:
        return scenario.validate()
    except ScenarioError as e:
        raise ScenarioError(f"--duration {duration_s:g}: {e}") from None


def _prepare_out(out: str) -> Path:
    """The output directory ``--out``, resolved, created (with its parents) and writable.

    Called before any simulation, so that a bad ``--out`` costs no simulated time.

    Raises:
        ValueError: ``--out`` is empty, names an existing non-directory, cannot be created
            (e.g. a parent is a file or read-only) or is not writable; the message names
            ``--out``.
    """
    if not out:
        raise ValueError("--out '': must name a directory")
    try:
        path = Path(out).expanduser().resolve()
    except (OSError, RuntimeError) as e:
        raise ValueError(f"--out {out!r}: cannot resolve the path ({e})") from None
    if path.exists() and not path.is_dir():
        raise ValueError(f"--out {out!r}: exists and is not a directory")
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise ValueError(f"--out {out!r}: cannot create the directory "
                         f"({e.strerror or e})") from None
    if not os.access(path, os.W_OK | os.X_OK):
        raise ValueError(f"--out {out!r}: the directory is not writable")
    return path


def _one_line(error) -> str:
    """The message of ``error`` on one line (YAML errors span several)."""
    lines = [line.strip() for line in str(error).splitlines() if line.strip()]
    return "; ".join(lines) or type(error).__name__


def cmd_sysid(args):
    """Runs the identification and writes metrics.json, log.npz and sysid.png."""
    scenario = _load_scenario(args)
    params = SysIdParams(force_x_axis_N=args.force_x_axis, force_y_axis_N=args.force_y_axis)
    params.validate()
    out = _prepare_out(args.out)
    t0 = time.perf_counter()
    result = RunIdentification(scenario, params, progress=None if args.quiet else _progress)
    m = dict(result["metrics"])
    m["wall_time_s"] = time.perf_counter() - t0
    _WriteJson(out / "metrics.json", m)
    arrays = {}
    for axis, r in result["raw"].items():
        for k, v in r.items():
            arrays[f"{axis}/{k}"] = np.asarray(v)
    np.savez_compressed(out / "log.npz", **arrays)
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
    scenario = _override_duration(_load_scenario(args), args.duration)
    out = _prepare_out(args.out)
    metrics, log = RunStanding(scenario, progress=None if args.quiet else _progress)
    _WriteJson(out / "metrics.json", metrics)
    np.savez_compressed(out / "log.npz", **log)
    (out / "scenario.yaml").write_text(DumpScenario(scenario))
    print(json.dumps(metrics, indent=2, default=_json_default))
    return 0


def cmd_run(args):
    """Runs an experiment (exp1..exp5) or a YAML scenario in closed loop, with its baseline."""
    if args.experiment in EXPERIMENTS:
        scenario = LoadExperiment(args.experiment)
        baseline = EXPERIMENTS[args.experiment][1]
    elif args.experiment.endswith((".yaml", ".yml")):
        scenario = _load_file(args.experiment, "experiment")
        baseline = None
    else:
        raise ValueError(f"experiment {args.experiment!r}: accepted {sorted(EXPERIMENTS)} or a "
                         "path to a .yaml scenario")
    scenario = _override_duration(scenario, args.duration)
    if args.sensing is not None:
        scenario.sensing = dataclasses.replace(scenario.sensing, preset=args.sensing)
    if args.sensing_seed is not None:
        scenario.sensing = dataclasses.replace(scenario.sensing, seed=args.sensing_seed)
    if args.paper_only:
        scenario = PaperOnly(scenario)
    for flag in ("no_stabilizer", "no_contact_logic", "no_adaptation"):
        if getattr(args, flag):
            scenario = ApplyBaseline(scenario, flag)
            baseline = None  # the user asked for one configuration
    scenario.validate()
    out = _prepare_out(args.out)
    meshcat = None
    if args.meshcat:
        meshcat = Meshcat(MeshcatParams(host="localhost"))
    progress = None if args.quiet else _progress
    metrics, log = RunExperiment(scenario, meshcat=meshcat, progress=progress)
    runs = [(scenario.name, log, metrics)]
    result = dict(metrics)
    if baseline and not args.no_baseline:
        base = ApplyBaseline(scenario, baseline)
        base_metrics, base_log = RunExperiment(base, progress=progress)
        runs.append((base.name, base_log, base_metrics))
        result["baseline"] = base_metrics
        np.savez_compressed(out / "log_baseline.npz", **base_log)
    _WriteJson(out / "metrics.json", result)
    np.savez_compressed(out / "log.npz", **log)
    (out / "scenario.yaml").write_text(DumpScenario(scenario))
    plot = PlotWalking if scenario.walking.enabled else PlotExperiment
    plot(runs, out / f"{scenario.name}.png", title=f"{scenario.name}: {scenario.description}")
    if meshcat is not None:
        (out / "replay.html").write_text(meshcat.StaticHtml())
    def fmt(v, unit=""):
        return "n/a" if v is None else f"{v:.3g}{unit}"
    for label, _, m in runs:
        if m["fell"]:
            after = m.get("fall_time_after_event_s")
            ended = (f"FELL at {m['fall_time_s']:.2f} s" + (
                f" ({after:.2f} s after {m['fall_event']})" if after is not None else "") +
                f": {m['fall_reason']}")
        elif m.get("diverged"):
            ended = f"DIVERGED at {m['divergence_time_s']:.3f} s: {m['divergence_reason']}"
        else:
            ended = "no fall"
        print(f"{label}: {ended}; torso tilt max {fmt(m['torso_tilt_max_deg'], '°')}, estimate "
              f"error RMS/max {fmt(m['estimate_error_rms_deg'], '°')}/"
              f"{fmt(m['estimate_error_max_deg'], '°')} (raw foot inclination max "
              f"{fmt(m.get('foot_inclination_error_max_deg'), '°')}), foot tilt max "
              f"{fmt(m['foot_tilt_max_deg'], '°')}, settle {fmt(m['settle_time_s'], ' s')}, "
              f"support margin min {fmt(m['support_margin_min_m'], ' m')} (no support "
              f"{fmt(m.get('no_support_s'), ' s')}), RTF {fmt(m['realtime_factor'])}")
        if "steps" in m:
            print(f"{label}: {m['steps']} steps measured ({m['steps_planned']} planned, swing "
                  f"clearance min/mean {fmt(m['swing_clearance_min_m'], ' m')}/"
                  f"{fmt(m['swing_clearance_mean_m'], ' m')}), GRF z cycle-to-cycle oscillation "
                  f"{fmt(m['grf_z_oscillation_N'], ' N')} (gait amplitude "
                  f"{fmt(m['grf_z_gait_amplitude_N'], ' N')}; about the neighbouring step "
                  f"pairs {fmt(m.get('grf_z_oscillation_local_N'), ' N')}, the plate's tilt "
                  f"alone {fmt(m.get('grf_z_oscillation_plate_N'), ' N')}), torso roll range "
                  f"{[round(v, 2) for v in m['torso_roll_range_deg']]}°, pitch range "
                  f"{[round(v, 2) for v in m['torso_pitch_range_deg']]}°")
            cop_x = m.get("cop_x_range_m")
            print(f"{label}: net COP x range "
                  f"{'n/a' if cop_x is None else [round(v, 3) for v in cop_x]} m, COP at a "
                  f"sole edge {fmt(m.get('cop_at_sole_edge_fraction'))} of the loaded samples")
    print(f"wrote {out}/metrics.json, log.npz, scenario.yaml, {scenario.name}.png")
    return 0


def cmd_linearize(args):
    """Linearises the reduced model of Fig. 2 and the whole closed loop; writes the results."""
    if args.map_grid < 2:
        raise ValueError(f"--map-grid = {args.map_grid}: needs >= 2 grid points per gain axis")
    out = _prepare_out(args.out)
    progress = None if args.quiet else _progress
    result = {"reduced": {}, "discretization": args.discretization}
    r = analysis.ReducedEigenvalues(*analysis.STANDING_GAINS, discretization=args.discretization)
    for axis in ("x", "y"):
        ev = np.asarray(r[axis]["eigenvalues"])
        result["reduced"][axis] = {"eigenvalues": [[float(z.real), float(z.imag)] for z in ev],
                                   "spectral_radius": float(r[axis]["spectral_radius"]),
                                   "desired_poles_z": [[float(z.real), float(z.imag)]
                                                       for z in np.asarray(r[axis]["desired_poles_z"])]}
    w = analysis.WrongActionSpectralRadius(axis="y", discretization=args.discretization)
    result["wrong_action_spectral_radius"] = float(w["wrong_action"])
    result["held_estimate_spectral_radius"] = float(w["held_estimate"])
    # The foot-tilt mode alone (the spectral radii above also contain a fast mode of the plant
    # of eq. (1), see analysis.WrongActionSpectralRadius).
    result["wrong_action_tilt_mode"] = w["wrong_action_tilt_mode"]
    result["held_estimate_tilt_mode"] = w["held_estimate_tilt_mode"]
    # The walking law per support phase on the reduced model (issue 16 M): exp5's law, the
    # one-foot stiffness and damping identified on the training baselines, the walking pose's
    # inertia from the model.
    walk = LoadExperiment("exp5")
    com_filter = walk.controller.com_filter
    phases = analysis.SupportPhaseModes(AdmittanceParamsOf(walk), com_filter.cutoff_hz,
                                        equilibrium_match_hz=com_filter.cutoff_hz
                                        if com_filter.match_equilibrium else 0.0,
                                        inertia_kgm2=list(PendulumInertia(walk)))
    result["support_phases_exp5"] = phases
    PlotSupportPhaseModes(phases, out / "support_phases.png")
    if progress:
        progress("reduced model done; linearising the full closed loop")
    full = analysis.LinearizeFullLoop()
    result["full"] = {k: full[k] for k in (
        "state_dim", "spectral_radius", "spectral_radius_autodiff", "spectral_radius_fd",
        "spectral_radius_excluding_neutral", "neutral_modes", "autodiff_vs_fd_rel_err",
        "autodiff_vs_fd_rel_err_by_system", "jacobian_source", "autodiff_workarounds",
        "dominant_modes", "sagittal_modes", "lateral_modes")}
    if progress:
        progress("full loop done; the IMU torso feedback's gain limit (issue 16 O)")
    # The IMU torso loop's gain limit per axis on the full loop about quiet standing with exp5's
    # controller (issue 16 O): the shipped pitch gain is half of it (a gain margin of 2).
    standing = analysis.StandingLoopScenario(walk)
    result["torso_feedback_exp5"] = {
        axis: analysis.TorsoFeedbackGainLimit(standing, axis) for axis in ("x", "y")}
    PlotTorsoFeedbackLimits(result["torso_feedback_exp5"], out / "torso_feedback.png",
                            walk.controller.torso_feedback.gain_xy)
    if progress:
        progress("fitting a simulated release against the linearisation")
    fit = analysis.FitReleaseDamping()
    result["full"]["release_fit"] = {k: fit[k] for k in (
        "damping_ratio", "damping_ratio_rel_err", "slow_pole_per_s")}
    np.savez_compressed(out / "full_loop_jacobians.npz", A_autodiff=full["A_autodiff"],
                        A_fd=full["A_fd"], labels=np.array(full["labels"]))
    n = args.map_grid
    for axis in ("x", "y"):
        if progress:
            progress(f"stability maps about {axis}")
        kd, bd = analysis.MAP_GRIDS[axis]
        PlotStabilityMaps(out / f"stability_maps_{axis}.png", axis=axis,
                          discretization=args.discretization,
                          desired_stiffness_grid=np.linspace(kd[0], kd[-1], n),
                          desired_damping_grid=np.linspace(bd[0], bd[-1], n))
    _WriteJson(out / "linearization.json", result)
    print(f"reduced spectral radius x / y: {result['reduced']['x']['spectral_radius']:.5f} / "
          f"{result['reduced']['y']['spectral_radius']:.5f}; wrong action "
          f"{result['wrong_action_spectral_radius']:.5f} vs held estimate "
          f"{result['held_estimate_spectral_radius']:.5f}")
    best = phases["best_authority"]
    print("exp5's law on one foot (reduced model): slowest decay "
          + ", ".join(f"{a} {phases['single_support_paper'][a]['decay_rate_1_per_s']:.2f} 1/s"
                      for a in ("x", "y"))
          + f" (both feet: {phases['double_support']['x']['decay_rate_1_per_s']:.2f}, "
          f"{phases['double_support']['y']['decay_rate_1_per_s']:.2f} 1/s); the fastest "
          f"one-foot authority {best['x']:.2f} / {best['y']:.2f} about x / y")
    torso = result["torso_feedback_exp5"]
    print("IMU torso feedback, full loop about quiet standing with exp5's controller: gain limit "
          + ", ".join(f"{a} {torso[a]['limit']:.2f} ({torso[a]['unstable_mode']['frequency_hz']:.1f}"
                      " Hz)" if torso[a]["limit"] is not None
                      else f"{a} above {analysis.FEEDBACK_GAIN_MAX:g}"
                      for a in ("x", "y"))
          + f"; half of it (gain margin {analysis.GAIN_MARGIN:g}): "
          + " / ".join(f"{torso[a]['recommended']:.2f}" for a in ("x", "y")))
    print(f"full loop ({full['state_dim']} states): spectral radius "
          f"{full['spectral_radius']:.10f} ({len(full['neutral_modes'])} neutral modes at 1), "
          f"{full['spectral_radius_excluding_neutral']:.8f} without them; AutoDiff vs FD "
          f"relative error {full['autodiff_vs_fd_rel_err']:.3g}")
    print(f"wrote {out}/linearization.json, stability_maps_x.png, stability_maps_y.png, "
          "support_phases.png, torso_feedback.png, full_loop_jacobians.npz")
    return 0


def cmd_sweep(args):
    """Runs a sweep spec on Dask (a local cluster or --scheduler) and writes DIR/runs/*.parquet."""
    spec = ParseSweepSpec(_existing_file(args.spec, "SPEC"))
    spec.paper_only = spec.paper_only or args.paper_only
    if args.workers is not None and args.workers < 1:
        raise ValueError(f"--workers = {args.workers}: accepted an integer >= 1")
    runs = ExpandSweep(spec)  # every scenario checked before anything runs
    if args.dry_run:
        finished = FinishedRunIds(args.out) if Path(args.out).is_dir() else set()
        for run in runs:
            mark = "done" if run.run_id in finished else "todo"
            print(f"{run.run_id}  {mark}  baseline={run.baseline}  seed={run.seed}  "
                  + "  ".join(f"{k}={v:g}" if isinstance(v, float) else f"{k}={v}"
                              for k, v in run.values.items()))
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
    config = SuiteConfig(experiments=list(args.experiments), paper_only=args.paper_only)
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
        finished = FinishedRunIds(args.out) if Path(args.out).is_dir() else set()
        for run in runs:
            v = run.values
            print(f"{run.run_id}  {'done' if run.run_id in finished else 'todo'}  "
                  f"{v['experiment']}  {v['fault']}  {v['severity']} {v['severity_unit']}  "
                  f"baseline={run.baseline}")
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
    env = Envelope(out)
    spec = ParseSweepSpec(out / "sweep.yaml")
    rows = LoadSweepResults(out).to_pylist()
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
    reports, families = [], []
    out = _prepare_out(args.out)
    for d in args.dirs:
        if d.endswith((".yaml", ".yml")):  # a family spec: run it first (resumable)
            spec = ParseSweepSpec(_existing_file(d, "SPEC"))
            spec.paper_only = spec.paper_only or args.paper_only
            path = out / spec.name
            RunSweep(spec, path, workers=args.workers, scheduler=args.scheduler,
                     progress=None if args.quiet else _progress)
        else:
            path = _FinishedSweepDir(d)
        spec = ParseSweepSpec(path / "sweep.yaml")
        rows = LoadSweepResults(path).to_pylist()
        reports.append(WalkingFamilyReport(rows, name=spec.name, spec=spec))
        families.append((spec.name, rows, spec))
    if args.runs:
        rows, names = [], []
        for d in args.runs:
            case = _RunDirCase(d)
            if case[0][RUN_NAME_KEY] in names:
                raise ValueError(f"--runs {d!r}: a second run of {case[0][RUN_NAME_KEY]!r}")
            names.append(case[0][RUN_NAME_KEY])
            rows += case
        name = "runs: " + ", ".join(names)
        reports.append(WalkingFamilyReport(rows, name=name))
        families.append((name, rows))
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


def _existing_file(path: str, what: str) -> Path:
    if not Path(path).is_file():
        raise ValueError(f"{what} {path!r}: no such file")
    return Path(path)


def _AddPaperOnlyArgument(p):
    """``--paper-only``: the paper's controller alone (kind ``paper``, no extension)."""
    p.add_argument("--paper-only", action="store_true",
                   help="the paper's controller alone: controller.kind paper with no extension "
                   "(the metrics then list extensions: [])")


def _AddClusterArguments(p):
    """``--workers N | --scheduler ADDRESS``: where a command's runs go (Dask)."""
    where = p.add_mutually_exclusive_group()
    where.add_argument("--workers", type=int,
                       help="worker processes of the local Dask cluster (default: CPU count)")
    where.add_argument("--scheduler", help="address of a running Dask scheduler, e.g. "
                       "tcp://127.0.0.1:8786 (started with `dask scheduler`)")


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

    p = sub.add_parser("run", help="run an experiment (exp1..exp5) or a YAML scenario in closed "
                       "loop", description=cmd_run.__doc__ + " Writes metrics.json, log.npz, "
                       "the effective scenario and a paper-style figure; the experiment's paper "
                       "baseline is run beside it unless a baseline flag or --no-baseline is "
                       "given.")
    p.add_argument("experiment", help="exp1 .. exp4, exp5, exp5-sagittal, exp5-lateral or FILE.yaml")
    p.add_argument("--out", required=True, help="output directory")
    p.add_argument("--duration", type=float, help="override the scenario's duration, s")
    p.add_argument("--no-stabilizer", action="store_true",
                   help="baseline: admittance controller off (θ_d = q0)")
    p.add_argument("--no-contact-logic", action="store_true",
                   help="baseline: naive estimator (α_t = α_f, no X∩Y∩F logic)")
    p.add_argument("--no-adaptation", action="store_true",
                   help="baseline: equilibrium not steered by the estimate (q0 = 0)")
    p.add_argument("--no-baseline", action="store_true", help="do not run the paper's baseline")
    p.add_argument("--sensing", choices=PRESET_NAMES,
                   help="sensing preset: ideal (the truth, on time) or coman (the robot's "
                   "sensors: noise, resolution, range, delay; README 'Realistic sensing'); "
                   "default: the scenario's sensing.preset")
    p.add_argument("--sensing-seed", type=int, help="seed of the sensor noise (default: the "
                   "scenario's sensing.seed)")
    p.add_argument("--meshcat", action="store_true",
                   help="visualise in Meshcat (localhost) and write replay.html")
    _AddPaperOnlyArgument(p)
    p.add_argument("--quiet", action="store_true", help="no progress messages")
    p.set_defaults(func=cmd_run)

    p = sub.add_parser("linearize", help="linearised stability: reduced model and full loop",
                       description=cmd_linearize.__doc__ + " The reduced model of Fig. 2 with the "
                       "paper's standing gains (eigenvalues beside the desired spring-damper's, "
                       "the wrong action of Fig. 5, stability maps over gains, periods and "
                       "delays), exp5's walking law per support phase on it (both feet; one "
                       "foot with the identified one-foot stiffness, and the one-foot authority "
                       "that returns it to rest fastest), the whole closed loop about quiet "
                       "standing (AutoDiff and finite differences) and, on it, the gain limit "
                       "of the IMU torso feedback per axis.")
    p.add_argument("--out", required=True, help="output directory")
    p.add_argument("--discretization", default="measured",
                   choices=("consistent", "paper", "measured_rate", "measured"),
                   help="admittance discretisation for the reduced model (default: measured, "
                   "as in the closed loop)")
    p.add_argument("--map-grid", type=int, default=8,
                   help="grid points per gain axis of the stability maps, >= 2 (default 8)")
    p.add_argument("--quiet", action="store_true", help="no progress messages")
    p.set_defaults(func=cmd_linearize)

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
    _AddPaperOnlyArgument(p)
    p.set_defaults(func=cmd_sweep)

    p = sub.add_parser("envelope", help="success-rate maps of a sweep's results",
                       description=cmd_envelope.__doc__ + " Stabilised beside each baseline on "
                       "one colour scale with the 50 % boundary; per axis the largest value at "
                       "which at least half the runs succeed; Monte Carlo success rates with "
                       "95 % Wilson intervals.")
    p.add_argument("dir", help="the --out directory of `coman-drake sweep`")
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
    _AddPaperOnlyArgument(p)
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
    _AddPaperOnlyArgument(p)
    p.set_defaults(func=cmd_faults)

    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help()
        return 2
    try:
        return args.func(args)
    # Configuration errors (ScenarioError is a ValueError): one line naming the argument or
    # field, exit code 2, no traceback.
    except (ValueError, yaml.YAMLError, FileNotFoundError) as e:
        print(f"coman-drake: error: {_one_line(e)}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
