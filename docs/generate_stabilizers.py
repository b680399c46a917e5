"""The stabilisers side by side (``python docs/generate.py stabilizers``): the DCM stabiliser's
training and linear check, then every benchmark with the paper's stabiliser, the DCM stabiliser
and the paper's baselines — Experiments I–IV, the shipped standing sweeps, the fault suite, the
COMTEST bench and walking — each a table in ``docs/generated/stabilizers_*.md`` and a figure in
``docs/figures/stabilizers_*.png``, from runs under ``RESULTS/stabilizers/`` (the paper's
stabiliser's runs are the other sections' own, under ``RESULTS/experiments``, ``sweeps``,
``faults`` and ``comtest``).
"""

import json
import subprocess
from pathlib import Path

import generate as g
import numpy as np

#: The standing sweeps compared, and their figures' short names.
SWEEPS = {"slope_amplitude_frequency": "slope", "push_recovery": "push",
          "model_uncertainty": "model_uncertainty"}
#: The candidates' two gains, as the training spec's axes name them.
GAINS = ("controller.params.dcm_gain", "controller.params.cop_gain_rad_per_m_s")
#: The configurations of a comparison, in the tables' order.
CONFIGURATIONS = ("stabilised", "dcm")


def _Rows(folder: Path) -> list:
    from coman_drake.runs.sweep import LoadSweepResults

    return LoadSweepResults(folder).to_pylist()


def _Sweep(runner, spec: Path, out: Path, *extra):
    """Runs ``spec`` into ``out`` unless it finished there (marker ``sweep.done``)."""
    runner.Command(out / "sweep.done", "sweep", spec, "--out", out, "--workers", runner.workers,
                   "--quiet", *extra)
    if runner.run and not (out / "sweep.done").exists():
        (out / "sweep.done").write_text("")


def Choose(rows, keys=GAINS) -> tuple:
    """The training rule, fixed before any candidate ran: per candidate (the values of
    ``keys``) the falls and the mean of the cases' torso tilt maxima (deg); the winner has the
    fewest falls, then the smallest mean. Returns (the table's rows, the winner's values).
    """
    per = {}
    for r in rows:
        key = tuple(json.dumps(r[k]) for k in keys)
        per.setdefault(key, []).append(r)
    table = []
    for key, runs in per.items():
        falls = sum(bool(r["fell"]) for r in runs)
        tilt = [r["torso_tilt_max_deg"] for r in runs]
        standing = [r["torso_tilt_max_deg"] for r in runs if not r["fell"]]
        table.append({"values": [json.loads(v) for v in key], "runs": len(runs), "falls": falls,
                      "tilt_mean_deg": float(np.mean(tilt)), "tilt_worst_deg": float(max(tilt)),
                      "standing_tilt_mean_deg": float(np.mean(standing)) if standing else None})
    table.sort(key=lambda c: (c["falls"], c["tilt_mean_deg"]))
    return table, table[0]["values"]


def _CandidateRows(table, keys):
    return [[", ".join(f"`{k.split('.')[-1]}` {v}" for k, v in zip(keys, c["values"])),
             c["runs"], c["falls"], g.F(c["tilt_mean_deg"], 3), g.F(c["tilt_worst_deg"], 3),
             g.F(c["standing_tilt_mean_deg"], 3), "**chosen**" if i == 0 else ""] for i, c in enumerate(table)]


def Training(runner, out: Path) -> dict:
    """The DCM stabiliser's training: the gains, then the sag offset; checks the shipped
    defaults are the rule's winners.
    """
    from coman_drake.controllers.dcm.kind import DcmParams

    specs = g.ROOT / "coman_drake" / "runs" / "sweeps"
    _Sweep(runner, specs / "stabilizer_training.yaml", out / "training")
    table, (gain, cop) = Choose(_Rows(out / "training"))
    header = ["candidate", "runs", "falls", "torso tilt max, mean of the cases (°)",
              "worst case (°)", "mean of the cases it stood (°, not in the rule)", ""]
    g.Write("stabilizers_training", "coman-drake sweep stabilizer_training.yaml (rows)", header,
            _CandidateRows(table, GAINS))
    _Sweep(runner, specs / "stabilizer_training_sag.yaml", out / "training_sag")
    sag_rows = _Rows(out / "training_sag")
    fixed = {(r[GAINS[0]], tuple(r[GAINS[1]])) for r in sag_rows}
    if fixed != {(gain, tuple(cop))}:
        raise RuntimeError(f"stabilizer_training_sag.yaml fixes the gains at {sorted(fixed)}, "
                           f"the training rule chose {gain}, {cop}: write the winner there")
    sag_table, (sag,) = Choose(sag_rows, ("controller.params.sag_compensation",))
    g.Write("stabilizers_training_sag", "coman-drake sweep stabilizer_training_sag.yaml (rows)",
            header, _CandidateRows(sag_table, ("controller.params.sag_compensation",)))
    defaults = DcmParams()
    shipped = (defaults.dcm_gain, list(defaults.cop_gain_rad_per_m_s), defaults.sag_compensation)
    if shipped != (gain, list(cop), sag):
        raise RuntimeError(f"DcmParams' defaults {shipped} are not the training's winners "
                           f"{(gain, cop, sag)}")
    return {"dcm_gain": gain, "cop_gain_rad_per_m_s": cop, "sag_compensation": sag}


def LinearCheck(out: Path):
    """The full loop linearised about quiet standing for every candidate (before any ran in
    simulation): the spectral radius without the neutral modes and the lightly damped modes.
    """
    from coman_drake.analysis.full_loop import LinearizeFullLoop
    from coman_drake.runs.sweep import ParseSweepSpec
    from coman_drake.scenario import Scenario

    path = out / "linear_check.json"
    if not path.exists():
        spec = ParseSweepSpec(g.ROOT / "coman_drake" / "runs" / "sweeps" /
                              "stabilizer_training.yaml")
        axes = {a.field: a.values for a in spec.axes}
        results = []
        for gain in axes[GAINS[0]]:
            for cop in axes[GAINS[1]]:
                scenario = Scenario()
                scenario.controller.kind = "dcm"
                scenario.controller.params = {"dcm_gain": gain, "cop_gain_rad_per_m_s": cop}
                r = LinearizeFullLoop(scenario.validate(), h=None)
                results.append({"dcm_gain": gain, "cop_gain_rad_per_m_s": cop,
                                "radius": r["spectral_radius_excluding_neutral"],
                                "sagittal": _Oscillatory(r["sagittal_modes"]),
                                "lateral": _Oscillatory(r["lateral_modes"])})
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(results, indent=1))
    rows = [[c["dcm_gain"], c["cop_gain_rad_per_m_s"], f"{c['radius']:.7f}",
             _Mode(c["sagittal"]), _Mode(c["lateral"])] for c in json.loads(path.read_text())]
    g.Write("stabilizers_linear_check", "LinearizeFullLoop of each training candidate",
            ["`dcm_gain`", "`cop_gain_rad_per_m_s`", "spectral radius (neutral modes out)",
             "sagittal COM mode: f, ζ", "lateral COM mode: f, ζ"], rows)


def _Oscillatory(modes):
    oscillating = [m for m in modes if m["frequency_hz"] > 0.05]
    return min(oscillating, key=lambda m: m["damping_ratio"]) if oscillating else None


def _Mode(m):
    return "–" if m is None else f"{m['frequency_hz']:.2f} Hz, {m['damping_ratio']:.2f}"


# ---- Experiments I–IV ---------------------------------------------------------------------------

def _Summary(name, m):
    text = g.ExperimentSummary(name, m)
    for missing in ("estimate error max –°", "estimate RMS error –°"):
        text = text.replace(missing, "no terrain estimate")
    if name in ("exp1", "exp3") and m.get("cop_at_sole_edge_fraction") is not None:
        text += f"; COP at a sole edge {100 * m['cop_at_sole_edge_fraction']:.0f} % of the loaded time"
    return text


def Experiments(runner, out: Path) -> dict:
    """Experiments I–IV: the paper's stabiliser (the shipped preset and alone), the DCM's, the
    paper's baseline.
    """
    base = runner.results / "experiments"
    commands = []
    for name in g.STANDING:
        commands.append((out / "experiments" / name / "metrics.json",
                         ["run", name, "--controller", "dcm", "--no-baseline", "--out",
                          out / "experiments" / name, "--quiet"]))
        commands.append((base / "shipped" / name / "metrics.json",
                         ["run", name, "--out", base / "shipped" / name, "--quiet"]))
        commands.append((base / "paper" / name / "metrics.json",
                         ["run", name, "--paper-only", "--out", base / "paper" / name, "--quiet"]))
    runner.Many(commands)
    runs = {n: {"stabilised": g._Json(base / "shipped" / n / "metrics.json"),
                "paper alone": g._Json(base / "paper" / n / "metrics.json"),
                "dcm": g._Json(out / "experiments" / n / "metrics.json")} for n in g.STANDING}
    g.Write("stabilizers_experiments", "coman-drake run NAME [--paper-only | --controller dcm "
            "--no-baseline]",
            ["experiment", "the paper's acceptance", "paper's stabiliser (shipped preset)",
             "paper's stabiliser alone", "DCM stabiliser", "paper's baseline"],
            [[n, g.PAPER[n], _Summary(n, r["stabilised"]), _Summary(n, r["paper alone"]),
              _Summary(n, r["dcm"]),
              f"{g.BASELINE_NAMES[n]}: {_Summary(n, r['stabilised']['baseline'])}"]
             for n, r in runs.items()])
    _PlotExperiments(base, out)
    return runs


def _PlotExperiments(base: Path, out: Path):
    g.PlotTorsoTilt({name: (f"{name} (the paper's baseline: {g.BASELINE_NAMES[name]})", [
        ("paper's stabiliser", base / "shipped" / name / "log.npz", "-", None),
        ("paper's alone", base / "paper" / name / "log.npz", ":", None),
        ("DCM", out / "experiments" / name / "log.npz", "-", None),
        ("paper's baseline", base / "shipped" / name / "log_baseline.npz", "--", None)])
        for name in g.STANDING}, g.FIGURES / "stabilizers_experiments.png")


# ---- sweeps, faults -----------------------------------------------------------------------------

def Sweeps(runner, out: Path) -> dict:
    """The shipped standing sweeps with the DCM stabiliser beside the paper's runs of them;
    returns each sweep's envelope.
    """
    rows, envelopes = [], {}
    for name, short in SWEEPS.items():
        paper = runner.results / "sweeps" / name
        dcm = out / "sweeps" / name
        spec = g.ROOT / "coman_drake" / "runs" / "sweeps" / f"{name}.yaml"
        _Sweep(runner, spec, paper)
        _Sweep(runner, spec, dcm, "--controller", "dcm", "--no-baseline")
        runner.Command(dcm / "envelope.json", "envelope", dcm, paper)
        env = envelopes[name] = g._Json(dcm / "envelope.json")
        g.Figure(dcm / "envelope_map.png", f"stabilizers_sweep_{short}.png")
        for config in ("stabilised", "dcm") + tuple(sorted(set(env["overall"]) -
                                                           set(CONFIGURATIONS))):
            o = env["overall"].get(config)
            if o is None:
                continue
            edges = "; ".join(f"`{field.split('.')[-1] if '[' not in field else field}` "
                              + _Edges(per[config])
                              for field, per in env["axes"].items() if config in per)
            rows.append([name, _Label(config), o["runs"], f"{100 * o['success_rate']:.0f} %",
                         f"{100 * o['wilson95'][0]:.0f}–{100 * o['wilson95'][1]:.0f} %",
                         edges or "–"])
    g.Write("stabilizers_sweeps", "coman-drake sweep NAME.yaml [--controller dcm --no-baseline];"
            " coman-drake envelope DCM_DIR PAPER_DIR", ["sweep", "configuration", "runs",
                                                        "success", "95 % interval",
                                                        "survivable range per axis"], rows)
    return envelopes


def _Edges(curve):
    """An axis's survivable range, or why there is none."""
    lo, hi = curve["smallest_survivable"], curve["largest_survivable"]
    if lo is None and hi is None:
        return "none (fails at the value nearest 0)"
    return f"{lo} … {hi}"


def _Label(config):
    return {"stabilised": "paper's stabiliser", "dcm": "DCM stabiliser"}.get(
        config, f"paper's baseline ({config})")


def Faults(runner, out: Path) -> dict:
    """The fault suite on Experiment IV: the DCM's runs beside the paper's stabiliser's and
    its baseline's (the paper's suite); the walking half is refused for the DCM (it does not
    walk).
    """
    paper = runner.results / "faults"
    dcm = out / "faults"
    runner.Command(paper / "faults.json", "faults", "--out", paper, "--workers", runner.workers,
                   "--quiet")
    runner.Command(dcm / "faults.json", "faults", "--controller", "dcm", "--experiments", "exp4",
                   "--no-baseline", "--out", dcm, "--workers", runner.workers, "--quiet")
    worst = {}
    for label, folder in (("paper", paper), ("dcm", dcm)):
        for r in g._Json(folder / "faults.json")["largest_survived"]:
            if r["experiment"] != "exp4":
                continue
            config = "dcm" if label == "dcm" else r["configuration"]
            worst[(r["fault"], config)] = r
    faults = list(dict.fromkeys(f for f, _ in worst))
    configs = ("stabilised", "dcm", "no_contact_logic")

    def Cell(r):
        if r is None:
            return "–"
        text = "none" if r["largest_survived"] is None else f"{r['largest_survived']:g}"
        return text + (" (all)" if r["all_survived"] else "")

    rows = [[f, worst[(f, "stabilised")]["unit"],
             ", ".join(f"{v:g}" for v in worst[(f, "stabilised")]["tried"])]
            + [Cell(worst.get((f, c))) for c in configs] for f in faults]
    g.Write("stabilizers_faults", "coman-drake faults (exp4) and coman-drake faults --controller "
            "dcm --experiments exp4 --no-baseline (faults.json)",
            ["fault on exp4", "unit", "levels", "paper's stabiliser: most severe survived",
             "DCM stabiliser", "paper's baseline (no contact logic)"], rows)
    _PlotFaults(worst, faults, configs)
    return worst


def _PlotFaults(worst, faults, configs):
    from matplotlib.figure import Figure

    fig = Figure(figsize=(11, 4))
    ax = fig.subplots()
    width = 0.8 / len(configs)
    for k, config in enumerate(configs):
        share = [len(worst[(f, config)]["survived"]) / len(worst[(f, config)]["tried"])
                 if (f, config) in worst else np.nan for f in faults]
        ax.bar(np.arange(len(faults)) + (k - 1) * width, share, width, label=_Label(config))
    ax.set_xticks(np.arange(len(faults)), faults, rotation=40, ha="right", fontsize=8)
    ax.set_ylabel("levels survived (share)")
    ax.set_title("Experiment IV under each sensor fault: the share of its graded levels survived",
                 fontsize=10)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(g.FIGURES / "stabilizers_faults.png", dpi=100)


# ---- COMTEST, walking ---------------------------------------------------------------------------

def Comtest(runner, out: Path) -> list:
    """The COMTEST bench with the DCM stabiliser beside the paper's stabiliser's trials and its
    baselines'.
    """
    from coman_drake.plotting.comtest import IndicatorTable

    paper = runner.results / "comtest"
    dcm = out / "comtest"
    runner.Command(paper / "comtest_summary.json", "comtest", "run", "--out", paper,
                   "--workers", runner.workers, "--quiet")
    runner.Command(dcm / "comtest_summary.json", "comtest", "run", "--controller", "dcm",
                   "--configurations", "stabilised", "--out", dcm, "--workers", runner.workers,
                   "--quiet")
    records = g._Json(paper / "comtest.json")
    for r in g._Json(dcm / "comtest.json"):
        records.append(dict(r, configuration="dcm"))
    order = {c: i for i, c in enumerate(("stabilised", "dcm", "no_adaptation", "no_stabilizer"))}
    prts = sorted((r for r in records if r["protocol"] == "prts"),
                  key=lambda r: (r["axis"], r["amplitude_pp_deg"], order[r["configuration"]]))
    source = "coman-drake comtest run [--controller dcm --configurations stabilised]"
    g.Write("stabilizers_comtest", source,
            ["axis", "configuration", "amplitude (° p-p)", "outcome",
             "gain at 0.05 / 0.55 / 1.35 Hz", "phase (°) there", "min coherence ≤ 1.35 Hz",
             "min coherence", "human likeness", "estimated sway's gain there"],
            [g._PrtsRow(r) for r in prts])
    for protocol in ("raised_cosine", "sinusoid"):
        (g.GENERATED / f"stabilizers_comtest_{protocol}.md").write_text(
            f"<!-- generated by docs/generate.py from: {source} -->\n\n"
            + IndicatorTable(records, protocol))
    for axis in ("pitch", "roll"):
        _PlotComtest(records, axis, g.FIGURES / f"stabilizers_comtest_{axis}.png")
    return records


#: A colour per configuration of the COMTEST comparison.
COLOURS = {"stabilised": "tab:blue", "dcm": "tab:green", "no_adaptation": "tab:red",
           "no_stabilizer": "tab:grey"}


def _PlotComtest(records, axis, path, amplitude=1.0):
    """The PRTS's gain, phase and coherence at ``amplitude`` ° p-p about ``axis``: one colour
    per configuration, the simulated trial solid, the linearised loop's prediction dashed.
    """
    from matplotlib.figure import Figure

    fig = Figure(figsize=(8, 8))
    axes = fig.subplots(3, 1, sharex=True)
    for r in records:
        if (r["protocol"] != "prts" or r["axis"] != axis or r["amplitude_pp_deg"] != amplitude
                or not r.get("scored")):
            continue
        c, f = COLOURS.get(r["configuration"], "k"), r["frequencies_hz"]
        label = _Label(r["configuration"])
        axes[0].semilogx(f, r["gain"], "o-", color=c, ms=3, label=label)
        axes[1].semilogx(f, r["phase_deg"], "o-", color=c, ms=3)
        axes[2].semilogx(f, r["coherence"], "o-", color=c, ms=3)
        if r.get("predicted_gain") is not None:
            axes[0].semilogx(f, r["predicted_gain"], "--", color=c, lw=1, label=label
                             + ", linearised")
            axes[1].semilogx(f, r["predicted_phase_deg"], "--", color=c, lw=1)
    for ax, name in zip(axes, ("gain (sway / tilt)", "phase (°)", "coherence")):
        ax.set_ylabel(name)
        ax.grid(alpha=0.3, which="both")
    axes[2].set_xlabel("frequency (Hz)")
    axes[2].set_ylim(0, 1.05)
    axes[0].set_title(f"COMTEST PRTS about {axis}, {amplitude:g}° p-p", fontsize=10)
    axes[0].legend(fontsize=7, ncol=2)
    fig.tight_layout()
    fig.savefig(path, dpi=100)


def Walking(runner, out: Path) -> list:
    """Walking: what the runners answer when asked to walk the DCM stabiliser (measured by
    running them: they refuse before anything runs).
    """
    rows = []
    sweeps = g.ROOT / "coman_drake" / "runs" / "sweeps"
    for what, argv in (("exp5 (run)", ["run", "exp5", "--controller", "dcm", "--out",
                                       out / "walking_run"]),
                       ("walking families", ["walking", sweeps / "walking_train_constant.yaml",
                                             "--controller", "dcm", "--out",
                                             out / "walking_families"])):
        result = subprocess.run(["coman-drake"] + [str(a) for a in argv], cwd=g.ROOT,
                                capture_output=True, text=True)
        message = (result.stderr.strip().splitlines() or ["(no message)"])[-1]
        rows.append([what, f"exit {result.returncode}", message.replace("|", "/")])
    g.Write("stabilizers_walking", "coman-drake run exp5 --controller dcm; coman-drake walking "
            "walking_train_constant.yaml --controller dcm", ["asked", "answer", "message"], rows)
    return rows


# ---- where each wins --------------------------------------------------------------------------

def _First(t, mask):
    return float(t[np.argmax(mask)]) if np.any(mask) else None


def _EdgeFacts(name, out: Path, runs) -> str:
    """What the DCM's log shows in an experiment whose feet tilt about an edge."""
    log = np.load(out / "experiments" / name / "log.npz")
    t, m, paper = log["t"], runs[name]["dcm"], runs[name]["stabilised"]
    clamped = np.any(log["zmp_clamped"] > 0.5, axis=1)
    tilt = np.degrees(np.max(log["true_foot_tilt"], axis=1))
    first_clamp, first_tilt = _First(t, clamped), _First(t, tilt > 2.0)
    ankle = np.degrees(np.max(np.abs(log["ankle_offsets"])))
    end = m["fall_time_s"] if m.get("fell") else t[-1]
    share = float(np.mean(clamped[t >= (first_clamp or end)])) if first_clamp else 0.0
    text = (f"**{name}**: the DCM stabiliser: {g.Outcome(m)}. Its desired ZMP first reached the "
            f"support box's edge (clamped) at {g.F(first_clamp, 3)} s, a foot first tilted more "
            f"than 2° at {g.F(first_tilt, 3)} s; from the first clamp on the ZMP was clamped "
            f"{100 * share:.0f} % of the time and foot damping turned the ankles up to "
            f"{g.F(ankle, 2)}°. The paper's stabiliser: {g.Outcome(paper)}; its contact logic "
            f"ignored the tilting foot (estimate error max "
            f"{g.F(paper.get('estimate_error_max_deg'), 2)}° while the feet tilted "
            f"{g.F(paper.get('foot_tilt_max_deg'), 2)}°).")
    return text


#: The diagnosis case: a backward push on flat ground that the paper's stabiliser and the robot
#: without a stabiliser stand and the DCM stabiliser does not (a case of the push sweep).
DIAGNOSIS = """base: {base}
pushes:
- {{start_s: 5.0, duration_s: 0.2, shape: half_sine, force_N: [-40.0, 0.0, 0.0]}}
controller: {{kind: {kind}}}
"""


def Diagnosis(runner, out: Path) -> str:
    """The push sweep's flat −40 N case run again with logs, both stabilisers: what the DCM's
    log shows as its feet tip about the heels.
    """
    folder = out / "diagnosis"
    folder.mkdir(parents=True, exist_ok=True)
    base = g.ROOT / "coman_drake" / "runs" / "sweeps" / "push_base.yaml"
    commands = []
    for kind in ("paper", "dcm"):
        scenario = folder / f"push_back_{kind}.yaml"
        scenario.write_text(DIAGNOSIS.format(base=base, kind=kind))
        commands.append((folder / kind / "metrics.json", ["run", scenario, "--no-baseline",
                                                          "--out", folder / kind, "--quiet"]))
    runner.Many(commands)
    paper, dcm = (g._Json(folder / k / "metrics.json") for k in ("paper", "dcm"))
    log = np.load(folder / "dcm" / "log.npz")
    t = log["t"]
    after = t >= 5.0
    tilt = np.degrees(np.max(log["true_foot_tilt"], axis=1))
    clamp = _First(t[after], np.any(log["zmp_clamped"][after] > 0.5, axis=1))
    tips = _First(t[after], tilt[after] > 1.0)
    xi, zmp_d = log["dcm_G"][:, 0], log["zmp_desired_G"][:, 0]
    window = after & (t <= (tips or 5.0) + 0.5)
    return (f"**A backward push of 40 N on flat ground** (a case of the push sweep, run again "
            f"with logs): the paper's stabiliser: {g.Outcome(paper)}; the DCM stabiliser: "
            f"{g.Outcome(dcm)}. In the DCM's log its desired ZMP is clamped at the heels' edge "
            f"from {g.F(clamp, 3)} s, the feet begin to tip about the heels at {g.F(tips, 3)} s "
            f"(up to {g.F(float(np.max(tilt[window])), 2)}° in the next 0.5 s), and as they "
            f"tip the ankles' midpoint — the origin of its gravity-aligned frame — moves with "
            f"them, so the estimated DCM swings from {g.F(float(np.min(xi[window])), 2)} m "
            f"to {g.F(float(np.max(xi[window])), 2)} m and the desired ZMP from the heels to "
            f"{g.F(float(np.max(zmp_d[window])), 2)} m, towards the toes, while foot damping "
            f"turns the ankles up to {g.F(float(np.degrees(np.max(np.abs(log['ankle_offsets'][window])))), 2)}°: "
            "the LIPM's flat-foot support is gone and the stabiliser reads the tipping as the "
            "body's own motion.")


def Facts(out: Path, runs, envelopes, worst, records, diagnosis: str):
    """The comparison's findings as sentences of measured numbers
    (``docs/generated/stabilizers_facts.md``).
    """
    lines = []
    e4, e2 = runs["exp4"], runs["exp2"]
    lines.append(
        f"- **Standing on the turning plate (exp4)**: torso tilt max {g.F(e4['dcm']['torso_tilt_max_deg'])}°"
        f" with the DCM stabiliser, {g.F(e4['stabilised']['torso_tilt_max_deg'])}° with the paper's "
        f"(shipped), {g.F(e4['paper alone']['torso_tilt_max_deg'])}° with the paper's alone: both "
        "designs get the slope, the DCM's from the IMU's gravity and the legs' kinematics without "
        "an estimator.")
    lines.append(
        f"- **Push and release (exp2)**: the DCM stabiliser {g.Settle(e2['dcm'])} (torso tilt max "
        f"{g.F(e2['dcm']['torso_tilt_max_deg'])}°), the paper's {g.Settle(e2['stabilised'])} "
        f"(torso {g.F(e2['stabilised']['torso_tilt_max_deg'])}°).")
    for name in ("exp1", "exp3"):
        lines.append("- " + _EdgeFacts(name, out, runs))
    lines.append("- " + diagnosis)
    for name, env in envelopes.items():
        overall = env["overall"]
        lines.append(f"- **Sweep {name}**: success " + ", ".join(
            f"{_Label(c)} {100 * o['success_rate']:.0f} % of {o['runs']}"
            for c, o in sorted(overall.items(), key=lambda x: (x[0] != "stabilised",
                                                               x[0] != "dcm", x[0]))) + ".")
    faults = sorted({f for f, _ in worst})
    for config in ("stabilised", "dcm", "no_contact_logic"):
        held = [f for f in faults if worst.get((f, config), {}).get("all_survived")]
        lines.append(f"- **Faults on exp4, {_Label(config)}**: every level survived in "
                     f"{len(held)} of {len(faults)} classes" + (
                         "; not all in " + ", ".join(f for f in faults if f not in held)
                         if len(held) < len(faults) else "") + ".")
    for config in ("stabilised", "dcm"):
        fell = [f"{r['protocol']} {r['axis']} {r['amplitude_pp_deg']:g}°" for r in records
                if r["configuration"] == config and r.get("fell")]
        parts = []
        for axis in ("pitch", "roll"):
            one = [r for r in records if r["protocol"] == "prts" and r["configuration"] == config
                   and r["amplitude_pp_deg"] == 1.0 and r["axis"] == axis and r.get("scored")]
            if not one:
                continue
            r, f = one[0], one[0]["frequencies_hz"]
            pick = [min(range(len(f)), key=lambda i: abs(f[i] - x)) for x in (0.05, 0.55, 1.35)]
            parts.append(f"about {axis} the sway gain " + " / ".join(
                g.F(r["gain"][i], 2) for i in pick) + " at " + " / ".join(
                g.F(f[i], 3) for i in pick) + " Hz" + (
                f", human likeness {g.F(r.get('human_likeness'), 3)}"
                if r.get("human_likeness") is not None else ""))
        lines.append(f"- **COMTEST, {_Label(config)}** (PRTS, 1° p-p): " + "; ".join(parts)
                     + f"; fell in {len(fell)} of the trials"
                     + (f" ({', '.join(fell)})" if fell else "") + ".")
    (g.GENERATED / "stabilizers_facts.md").write_text(
        "<!-- generated by docs/generate.py from: the runs of the stabilizers section -->\n\n"
        + "\n".join(lines) + "\n")


def Stabilizers(runner):
    """Every part of the comparison (module docstring)."""
    out = runner.results / "stabilizers"
    Training(runner, out)
    LinearCheck(out)
    runs = Experiments(runner, out)
    envelopes = Sweeps(runner, out)
    worst = Faults(runner, out)
    records = Comtest(runner, out)
    Walking(runner, out)
    Facts(out, runs, envelopes, worst, records, Diagnosis(runner, out))
