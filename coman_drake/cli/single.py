"""The commands that run one configuration: ``sysid``, ``stand``, ``run``, ``linearize``."""

import dataclasses
import json
import time

import numpy as np
from pydrake.geometry import Meshcat, MeshcatParams

from coman_drake import analysis
from coman_drake.cli._common import (
    _AddControllerArgument,
    _AddRobotArgument,
    _Controller,
    _json_default,
    _load_file,
    _load_scenario,
    _override_duration,
    _prepare_out,
    _progress,
    _WithRobotArgument,
    _WriteJson,
)
from coman_drake.diagram import AdmittanceParamsOf
from coman_drake.plotting import (
    PlotExperiment,
    PlotStabilityMaps,
    PlotSupportPhaseModes,
    PlotSysId,
    PlotTorsoFeedbackLimits,
    PlotWalking,
)
from coman_drake.robot.sensor_faults import PRESET_NAMES
from coman_drake.runs.experiments import (
    EXPERIMENTS,
    ApplyBaseline,
    LoadExperiment,
    PaperOnly,
    RunExperiment,
    WithController,
)
from coman_drake.runs.standing import RunStanding
from coman_drake.runs.sysid import PendulumInertia, RunIdentification, SysIdParams
from coman_drake.scenario import DumpScenario, Scenario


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
    scenario = _WithRobotArgument(scenario, args)
    scenario = _override_duration(scenario, args.duration)
    if args.sensing is not None:
        scenario.sensing = dataclasses.replace(scenario.sensing, preset=args.sensing)
    if args.sensing_seed is not None:
        scenario.sensing = dataclasses.replace(scenario.sensing, seed=args.sensing_seed)
    if args.paper_only:
        scenario = PaperOnly(scenario)
    kind = _Controller(args)
    if kind is not None:
        scenario = WithController(scenario, kind)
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
    # The walking law per support phase on the reduced model: exp5's law, the
    # one-foot stiffness and damping identified on the training baselines, the walking pose's
    # inertia from the model.
    walk = _WithRobotArgument(LoadExperiment("exp5"), args)
    standing_scenario = None if args.robot is None else _WithRobotArgument(Scenario(), args)
    com_filter = walk.controller.com_filter
    phases = analysis.SupportPhaseModes(AdmittanceParamsOf(walk), com_filter.cutoff_hz,
                                        equilibrium_match_hz=com_filter.cutoff_hz
                                        if com_filter.match_equilibrium else 0.0,
                                        inertia_kgm2=list(PendulumInertia(walk)))
    result["support_phases_exp5"] = phases
    PlotSupportPhaseModes(phases, out / "support_phases.png")
    if progress:
        progress("reduced model done; linearising the full closed loop")
    full = analysis.LinearizeFullLoop(standing_scenario)
    result["full"] = {k: full[k] for k in (
        "state_dim", "spectral_radius", "spectral_radius_autodiff", "spectral_radius_fd",
        "spectral_radius_excluding_neutral", "neutral_modes", "autodiff_vs_fd_rel_err",
        "autodiff_vs_fd_rel_err_by_system", "jacobian_source", "autodiff_workarounds",
        "dominant_modes", "sagittal_modes", "lateral_modes")}
    if progress:
        progress("full loop done; the IMU torso feedback's gain limit")
    # The IMU torso loop's gain limit per axis on the full loop about quiet standing with exp5's
    # controller: the shipped pitch gain is half of it (a gain margin of 2).
    standing = analysis.StandingLoopScenario(walk)
    result["torso_feedback_exp5"] = {
        axis: analysis.TorsoFeedbackGainLimit(standing, axis) for axis in ("x", "y")}
    PlotTorsoFeedbackLimits(result["torso_feedback_exp5"], out / "torso_feedback.png",
                            walk.controller.torso_feedback.gain_xy)
    if progress:
        progress("fitting a simulated release against the linearisation")
    fit = analysis.FitReleaseDamping(standing_scenario)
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


def AddCommands(sub):
    """Adds ``sysid``, ``stand``, ``run`` and ``linearize`` to the subparsers ``sub``."""
    p = sub.add_parser("sysid", help="identify whole-robot stiffness and damping (paper Fig. 3)",
                       description=cmd_sysid.__doc__ + " The robot holds fixed joint "
                       "references; an external force at the COM pushes it slowly sideways, "
                       "then forwards, and is released.")
    p.add_argument("--out", required=True, help="output directory")
    p.add_argument("--scenario", help="YAML scenario (robot, contact) to identify; default: "
                   "the package defaults")
    p.add_argument("--force-x-axis", type=float, default=None,
                   help="peak lateral push for the x-axis test, N (default: the model's, 20 on "
                   "the lower body, 12.7 on the whole body: the same quasi-static deflection)")
    p.add_argument("--force-y-axis", type=float, default=None,
                   help="peak forward push for the y-axis test, N (default: the model's, 20 on "
                   "the lower body, 4.3 on the whole body)")
    p.add_argument("--quiet", action="store_true", help="no progress messages")
    _AddRobotArgument(p)
    p.set_defaults(func=cmd_sysid)

    p = sub.add_parser("stand", help="stand with fixed references (no stabiliser)",
                       description=cmd_stand.__doc__)
    p.add_argument("--out", required=True, help="output directory")
    p.add_argument("--scenario", help="YAML scenario file (default: flat, still platform)")
    p.add_argument("--duration", type=float, help="override the scenario's duration, s")
    p.add_argument("--quiet", action="store_true", help="no progress messages")
    _AddRobotArgument(p)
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
                   "sensors: noise, resolution, range, delay; docs: sensing); "
                   "default: the scenario's sensing.preset")
    p.add_argument("--sensing-seed", type=int, help="seed of the sensor noise (default: the "
                   "scenario's sensing.seed)")
    p.add_argument("--meshcat", action="store_true",
                   help="visualise in Meshcat (localhost) and write replay.html")
    _AddControllerArgument(p)
    _AddRobotArgument(p)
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
    _AddRobotArgument(p)
    p.set_defaults(func=cmd_linearize)

