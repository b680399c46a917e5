"""The two robot models side by side (``python docs/generate.py robots``): the identification of
Fig. 3 on each, Experiments I–V with their baselines, Experiment III at the paper's own 25°
release, the shipped standing sweeps, the fault suite on Experiment IV and the COMTEST bench —
each a table in ``docs/generated/robots_*.md`` (figures ``docs/figures/robots_*.png``), from runs
under ``RESULTS/robots/<model>/``: the identification and the experiments run here on both
models; the lower body's sweeps, fault suite and COMTEST bench are the other sections' own runs
(``RESULTS/sweeps``, ``faults``, ``comtest``), the whole body's the same commands with
``--robot whole_body``.
"""

from pathlib import Path

import generate as g

MODELS = ("lower_body", "whole_body")
LABELS = {"lower_body": "lower body (15.95 kg)", "whole_body": "whole body (31.45 kg)"}
#: The standing sweeps compared.
SWEEPS = ("slope_amplitude_frequency", "push_recovery", "model_uncertainty")
#: The paper's Exp. III impact: a 5 kg, 0.75 m pendulum released at 25° (1.15 m/s at impact).
PAPER_RELEASE_DEG = 25.0
#: The paper's fall of the naive-estimator robot after the impact (impact at 0.5 s, the fall
#: from 1.4 s in Fig. 12a), s.
PAPER_FALL_AFTER_IMPACT_S = 0.9


def _Dir(runner, model: str) -> Path:
    return runner.results / "robots" / model


def _Robot(model: str) -> list:
    return ["--robot", model]


# ---- identification -----------------------------------------------------------------------------

def SysId(runner) -> dict:
    """``coman-drake sysid`` on both models, with what each matches of K, ζ and B."""
    results = {}
    for model in MODELS:
        out = _Dir(runner, model) / "sysid"
        runner.Command(out / "metrics.json", "sysid", "--out", out, "--quiet", *_Robot(model))
        results[model] = g._Json(out / "metrics.json")
        g.Figure(out / "sysid.png", f"robots_sysid_{model}.png")

    def pct(v, ref):
        return f"{v:.4g} ({100 * (v - ref) / ref:+.1f} %)"

    rows = []
    for model, m in results.items():
        for axis, k, z, b in (("x", 2822.0, 0.27, 47.0), ("y", 217.0, 0.072, 3.5)):
            within = (abs(m[f"stiffness_{axis}_Nm_per_rad"] / k - 1) <= 0.15,
                      abs(m[f"damping_ratio_{axis}"] / z - 1) <= 0.30,
                      abs(m[f"damping_{axis}_Nms_per_rad"] / b - 1) <= 0.30)
            rows.append([LABELS[model], axis, g.F(m[f"force_{axis}_N"], 3),
                         pct(m[f"stiffness_{axis}_Nm_per_rad"], k),
                         pct(m[f"damping_ratio_{axis}"], z),
                         g.F(m[f"pendulum_inertia_{axis}_kgm2"], 3),
                         pct(m[f"damping_{axis}_Nms_per_rad"], b),
                         ", ".join(n for n, ok in zip(("K", "ζ", "B"), within) if ok) or "none"])
    g.Write("robots_sysid", "coman-drake sysid --robot MODEL",
            ["model", "axis", "push [N]", "K_s [N·m/rad] (paper 2822 / 217)",
             "ζ (paper 0.27 / 0.072)", "I about the pivot [kg·m²]",
             "B = 2ζ√(K_s I) [N·m·s/rad] (paper 47 / 3.5)",
             "within the bounds (K ±15 %, ζ and B ±30 %)"], rows)
    return results


# ---- experiments --------------------------------------------------------------------------------

def _ExperimentRuns(runner, model: str, name: str) -> Path:
    return _Dir(runner, model) / "experiments" / name


def Experiments(runner) -> dict:
    """Experiments I–V with their paper baselines on both models (both run here, by the same
    code).
    """
    commands = []
    for name in g.EXPERIMENTS:
        for model in MODELS:
            out = _ExperimentRuns(runner, model, name)
            commands.append((out / "metrics.json",
                             ["run", name, "--out", out, "--quiet", *_Robot(model)]))
    runner.Many(commands)
    runs = {n: {m: g._Json(_ExperimentRuns(runner, m, n) / "metrics.json") for m in MODELS}
            for n in g.EXPERIMENTS}
    rows = []
    for name, per in runs.items():
        for model, m in per.items():
            rows.append([name if model == "lower_body" else "", LABELS[model],
                         g.ExperimentSummary(name, m),
                         f"{g.BASELINE_NAMES[name]}: {g.ExperimentSummary(name, m['baseline'])}",
                         g.PAPER[name] if model == "lower_body" else ""])
    g.Write("robots_experiments", "coman-drake run NAME [--robot whole_body] (its paper baseline "
            "beside it)", ["experiment", "model", "stabilised (shipped preset)",
                           "the paper's baseline", "paper"], rows)
    _PlotExperiments(runner)
    return runs


def _PlotExperiments(runner):
    g.PlotTorsoTilt({name: (f"{name} (baseline: {g.BASELINE_NAMES[name]})", [
        (f"{LABELS[model]}, {what}", _ExperimentRuns(runner, model, name) / file, style, colour)
        for model, colour in zip(MODELS, ("tab:blue", "tab:orange"))
        for file, style, what in (("log.npz", "-", "stabilised"),
                                  ("log_baseline.npz", "--", "baseline"))])
        for name in g.STANDING}, g.FIGURES / "robots_experiments.png")


def PaperImpact(runner) -> dict:
    """Experiment III at the paper's 25° release on both models, with and without the contact
    logic (the shipped exp3 otherwise: the pendulum's mass, length and impact angle are the
    paper's).
    """
    results = {}
    for model in MODELS:
        out = _Dir(runner, model) / "exp3_release_25deg"
        out.mkdir(parents=True, exist_ok=True)
        scenario = out / "exp3_release_25deg.yaml"
        scenario.write_text(f"base: exp3\nname: exp3-release-25deg\n"
                            f"pendulum: {{release_deg: {PAPER_RELEASE_DEG}}}\n")
        commands = [(out / "stabilised" / "metrics.json",
                     ["run", scenario, "--out", out / "stabilised", "--quiet", *_Robot(model)]),
                    (out / "no_contact_logic" / "metrics.json",
                     ["run", scenario, "--no-contact-logic", "--out", out / "no_contact_logic",
                      "--quiet", *_Robot(model)])]
        runner.Many(commands)
        results[model] = {k: g._Json(out / k / "metrics.json")
                          for k in ("stabilised", "no_contact_logic")}
    rows = []
    for model, per in results.items():
        for config, m in per.items():
            after = m.get("fall_time_after_event_s") if m.get("fell") else None
            rows.append([LABELS[model], "with the contact logic" if config == "stabilised"
                         else "naive estimator (α_t = α_f)", g.Outcome(m),
                         "–" if after is None else f"{after:.2f} s (paper about "
                         f"{PAPER_FALL_AFTER_IMPACT_S:g} s)",
                         g.F(m["foot_tilt_max_deg"], 3), g.F(m["estimate_error_max_deg"]),
                         g.F(m["torso_tilt_max_deg"], 3), g.F(m.get("com_outside_support_s"), 2)])
    g.Write("robots_exp3_release_25deg", "coman-drake run exp3_release_25deg.yaml --robot MODEL "
            "[--no-contact-logic] (base: exp3, pendulum.release_deg: 25)",
            ["model", "estimator", "outcome", "fall after the impact", "feet tilt max [°]",
             "estimate error max [°]", "torso tilt max [°]", "COM outside the support [s]"],
            rows)
    return results


# ---- sweeps, faults, COMTEST --------------------------------------------------------------------

def _SweepDir(runner, model: str, name: str) -> Path:
    if model == "lower_body":
        return runner.results / "sweeps" / name
    return _Dir(runner, model) / "sweeps" / name


def Sweeps(runner) -> dict:
    """The shipped standing sweeps on both models; each model's envelope."""
    rows, envelopes = [], {}
    for name in SWEEPS:
        spec = g.ROOT / "coman_drake" / "runs" / "sweeps" / f"{name}.yaml"
        for model in MODELS:
            out = _SweepDir(runner, model, name)
            extra = [] if model == "lower_body" else _Robot(model)
            runner.Command(out / "sweep.done", "sweep", spec, "--out", out, "--workers",
                           runner.workers, "--quiet", *extra)
            if runner.run and not (out / "sweep.done").exists():
                (out / "sweep.done").write_text("")
            runner.Command(out / "envelope.json", "envelope", out)
            env = envelopes[(name, model)] = g._Json(out / "envelope.json")
            for config, o in sorted(env["overall"].items()):
                rows.append([name, LABELS[model], config, o["runs"],
                             f"{100 * o['success_rate']:.0f} %",
                             f"{100 * o['wilson95'][0]:.0f}–{100 * o['wilson95'][1]:.0f} %"])
    # The model-uncertainty Monte Carlo about the whole body's own calibration (the shipped
    # spec's servo ranges are about the lower body's).
    name = "model_uncertainty_whole_body"
    out = _Dir(runner, "whole_body") / "sweeps" / name
    runner.Command(out / "sweep.done", "sweep", g.ROOT / "coman_drake" / "runs" / "sweeps" /
                   f"{name}.yaml", "--out", out, "--workers", runner.workers, "--quiet")
    if runner.run and not (out / "sweep.done").exists():
        (out / "sweep.done").write_text("")
    runner.Command(out / "envelope.json", "envelope", out)
    env = envelopes[(name, "whole_body")] = g._Json(out / "envelope.json")
    for config, o in sorted(env["overall"].items()):
        rows.append([name, LABELS["whole_body"], config, o["runs"],
                     f"{100 * o['success_rate']:.0f} %",
                     f"{100 * o['wilson95'][0]:.0f}–{100 * o['wilson95'][1]:.0f} %"])
    g.Write("robots_sweeps", "coman-drake sweep NAME.yaml [--robot whole_body]; coman-drake "
            "envelope DIR (envelope.json)", ["sweep", "model", "configuration", "runs", "success",
                                             "95 % interval"], rows)
    return envelopes


def Faults(runner) -> dict:
    """The fault suite on Experiment IV on both models (the lower body's is the suite's own
    run; the whole body runs its exp4 half, stabilised only).
    """
    folders = {"lower_body": runner.results / "faults",
               "whole_body": _Dir(runner, "whole_body") / "faults"}
    runner.Command(folders["whole_body"] / "faults.json", "faults", "--experiments", "exp4",
                   "--no-baseline", "--out", folders["whole_body"], "--workers", runner.workers,
                   "--quiet", *_Robot("whole_body"))
    worst = {}
    for model, folder in folders.items():
        for r in g._Json(folder / "faults.json")["largest_survived"]:
            if r["experiment"] == "exp4":
                worst[(r["fault"], model, r["configuration"])] = r
    faults = list(dict.fromkeys(f for f, _, _ in worst))

    def Cell(r):
        if r is None:
            return "–"
        text = "none" if r["largest_survived"] is None else f"{r['largest_survived']:g}"
        return text + (" (all)" if r["all_survived"] else "")

    columns = (("lower_body", "stabilised"), ("lower_body", "no_contact_logic"),
               ("whole_body", "stabilised"))
    rows = []
    for f in faults:
        any_row = next(r for (ff, _, _), r in worst.items() if ff == f)
        rows.append([f, any_row["unit"], ", ".join(f"{v:g}" for v in any_row["tried"])]
                    + [Cell(worst.get((f, m, c))) for m, c in columns])
    g.Write("robots_faults", "coman-drake faults (the lower body's suite) and coman-drake faults "
            "--experiments exp4 --no-baseline --robot whole_body (faults.json)",
            ["fault on exp4", "unit", "levels", "lower body: stabilised",
             "lower body: baseline (no contact logic)", "whole body: stabilised"], rows,
            note="Each cell: the most severe level survived (no fall, no divergence); "
            "\"(all)\": every level.")
    return worst


def Comtest(runner) -> list:
    """The COMTEST bench on both models (the whole body's stabilised configuration)."""
    folders = {"lower_body": runner.results / "comtest",
               "whole_body": _Dir(runner, "whole_body") / "comtest"}
    runner.Command(folders["whole_body"] / "comtest_summary.json", "comtest", "run",
                   "--configurations", "stabilised", "--out", folders["whole_body"], "--workers",
                   runner.workers, "--quiet", *_Robot("whole_body"))
    records = []
    for model, folder in folders.items():
        records += [dict(r, model=model) for r in g._Json(folder / "comtest.json")]
    prts = sorted((r for r in records if r["protocol"] == "prts"),
                  key=lambda r: (r["axis"], r["amplitude_pp_deg"], r["configuration"],
                                 MODELS.index(r["model"])))
    rows = [[LABELS[r["model"]]] + g._PrtsRow(r) for r in prts]
    fell = [[r["protocol"], r["axis"], f"{r['amplitude_pp_deg']:g}", r["configuration"],
             LABELS[r["model"]]] for r in records if r.get("fell")]
    source = ("coman-drake comtest run (the lower body's bench) and coman-drake comtest run "
              "--configurations stabilised --robot whole_body (comtest.json)")
    g.Write("robots_comtest", source,
            ["model", "axis", "configuration", "amplitude (° p-p)", "outcome",
             "gain at 0.05 / 0.55 / 1.35 Hz", "phase (°) there", "min coherence ≤ 1.35 Hz",
             "min coherence", "human likeness", "estimated sway's gain there"], rows)
    g.Write("robots_comtest_falls", source,
            ["protocol", "axis", "amplitude (° p-p)", "configuration", "model"],
            fell or [["–", "–", "–", "–", "no trial fell"]])
    return records


def Linearize(runner) -> dict:
    """The full closed loop linearised about quiet standing on both models, and the IMU torso
    feedback's gain limit with exp5's controller (``coman-drake linearize [--robot MODEL]``;
    the lower body's is the ``linearize`` section's run).
    """
    folders = {"lower_body": runner.results / "linearize",
               "whole_body": _Dir(runner, "whole_body") / "linearize"}
    runner.Command(folders["whole_body"] / "linearization.json", "linearize", "--out",
                   folders["whole_body"], "--quiet", *_Robot("whole_body"))
    results = {m: g._Json(f / "linearization.json") for m, f in folders.items()}
    rows = []
    for model, r in results.items():
        full, torso = r["full"], r["torso_feedback_exp5"]
        rows.append([LABELS[model], full["state_dim"],
                     f"{full['spectral_radius_excluding_neutral']:.8f}",
                     g.F(full["autodiff_vs_fd_rel_err"], 2),
                     g.F(max(full["autodiff_vs_fd_rel_err_by_system"].values()), 2),
                     " / ".join(g.F(torso[a]["limit"], 3) for a in ("x", "y"))])
    g.Write("robots_linearize", "coman-drake linearize [--robot whole_body] (linearization.json)",
            ["model", "states", "spectral radius without the 4 neutral modes",
             "AutoDiff vs finite differences (relative)", "worst system's",
             "torso feedback gain limit x / y (exp5's controller; shipped pitch gain 1.28)"],
            rows)
    return results


def Robots(runner):
    """Every part of the comparison (module docstring), each part skipped with its reason when
    its runs are missing under ``--no-run``.
    """
    SysId(runner)
    Experiments(runner)
    PaperImpact(runner)
    Sweeps(runner)
    Comtest(runner)
    Faults(runner)
    Linearize(runner)


if __name__ == "__main__":  # pragma: no cover - run through docs/generate.py
    raise SystemExit("run: python docs/generate.py robots")
