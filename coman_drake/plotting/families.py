"""Figures of many runs: sweep envelopes, the fault suite, the walking families."""

import numpy as np
from matplotlib.figure import Figure  # (no pyplot state: Agg renders the PNG)

from coman_drake.runs.envelope import STABILISED, SuccessRates
from coman_drake.runs.walking_family import CaseLabel


def PlotEnvelopeMap(rows, success, axes_pair, path, title=""):
    """Success-rate maps over two swept axes, one panel per configuration (stabilised beside
    each baseline), the same colour scale, the 50 % boundary drawn; other axes pooled.
    """
    rates = SuccessRates(rows, success, list(axes_pair))
    configs = sorted(rates, key=lambda c: (c != STABILISED, c))
    xs = sorted({k[0] for r in rates.values() for k in r})
    ys = sorted({k[1] for r in rates.values() for k in r})
    fig = Figure(figsize=(4.6 * len(configs) + 1.0, 4.2))
    axes = fig.subplots(1, len(configs), squeeze=False)[0]
    mesh = None
    for ax, config in zip(axes, configs):
        grid = np.full((len(ys), len(xs)), np.nan)
        for (x, y), (rate, _) in rates[config].items():
            grid[ys.index(y), xs.index(x)] = rate
        mesh = ax.pcolormesh(np.arange(len(xs) + 1) - 0.5, np.arange(len(ys) + 1) - 0.5, grid,
                             vmin=0.0, vmax=1.0, cmap="RdYlGn", shading="flat")
        if len(xs) > 1 and len(ys) > 1 and np.nanmin(grid) < 0.5 < np.nanmax(grid):
            ax.contour(np.arange(len(xs)), np.arange(len(ys)), grid, levels=[0.5],
                       colors="k", linewidths=2)
        for (x, y), (rate, n) in rates[config].items():
            ax.text(xs.index(x), ys.index(y), f"{rate:.0%}\n{n}", ha="center", va="center",
                    fontsize=7)
        ax.set_xticks(range(len(xs)), [f"{v:g}" for v in xs])
        ax.set_yticks(range(len(ys)), [f"{v:g}" for v in ys])
        ax.set_xlabel(axes_pair[0])
        ax.set_ylabel(axes_pair[1])
        ax.set_title(config)
    fig.colorbar(mesh, ax=list(axes), label="success rate (no fall, no divergence)")
    fig.suptitle(title + " (black: 50 % boundary; cell: rate, runs)")
    fig.savefig(path, dpi=110)
    return path


def PlotEnvelopeCurves(envelope, path):
    """Success rate against each swept axis (others pooled), per configuration, with the largest
    survivable value marked.
    """
    fields = envelope["grid_axes"]
    fig = Figure(figsize=(5.0 * max(1, len(fields)), 3.8))
    axes = fig.subplots(1, max(1, len(fields)), squeeze=False)[0]
    for ax, field in zip(axes, fields):
        for config, curve in sorted(envelope["axes"][field].items()):
            line, = ax.plot(curve["values"], curve["success_rate"], "o-", label=config)
            for edge in ("smallest_survivable", "largest_survivable"):
                if curve[edge] is not None and curve[edge] not in (min(curve["values"]),
                                                                    max(curve["values"])):
                    ax.axvline(curve[edge], color=line.get_color(), ls="--", lw=1)
        ax.axhline(0.5, color="0.5", lw=0.8)
        ax.set_ylim(-0.05, 1.05)
        ax.set_xlabel(field)
        ax.set_ylabel("success rate")
        ax.legend(fontsize=8)
    fig.suptitle(f"{envelope['name']}: success rate per axis (dashed: the envelope's edges)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    return path


def PlotFaultSuite(table, path=None):
    """The fault suite (``coman_drake.runs.faults``): per fault class, the torso tilt maximum
    against the severity level, per experiment and configuration (filled: stabilised; open:
    the baseline); a red cross marks a fall or a divergence. Returns the Figure (saved to
    ``path`` if given).
    """
    classes = []
    for r in table["rows"]:
        if r["fault"] not in classes:
            classes.append(r["fault"])
    n = max(1, len(classes))
    cols = min(4, n)
    rows_n = int(np.ceil(n / cols))
    fig = Figure(figsize=(4.0 * cols, 3.0 * rows_n))
    axes = fig.subplots(rows_n, cols, squeeze=False).ravel()
    colours = {"exp4": "C0", "exp5": "C2"}
    for ax, fault in zip(axes, classes):
        mine = [r for r in table["rows"] if r["fault"] == fault]
        levels = []
        for r in mine:
            if r["severity"] not in levels:
                levels.append(r["severity"])
        for (experiment, config) in sorted({(r["experiment"], r["baseline"] or "stabilised")
                                            for r in mine}):
            pts = [r for r in mine if r["experiment"] == experiment
                   and (r["baseline"] or "stabilised") == config]
            x = [levels.index(r["severity"]) for r in pts]
            y = [r["torso_tilt_max_deg"] if r["torso_tilt_max_deg"] is not None else np.nan
                 for r in pts]
            colour = colours.get(experiment, "C1")
            ax.plot(x, y, "o-" if config == "stabilised" else "s--", color=colour,
                    mfc=colour if config == "stabilised" else "none",
                    label=f"{experiment} {config}")
            bad = [(xi, yi) for xi, yi, r in zip(x, y, pts) if r["fell"] or r["diverged"]
                   or r["status"] != "ok"]
            if bad:
                ax.plot([b[0] for b in bad], [35.0 if not np.isfinite(b[1]) else b[1]
                                              for b in bad], "x", color="red", ms=9, mew=2)
        ax.set_xticks(range(len(levels)))
        ax.set_xticklabels([str(v) for v in levels], fontsize=8)
        ax.set_yscale("log")
        ax.set_ylim(0.1, 60.0)
        ax.axhline(2.0, color="0.6", lw=0.8)  # exp4's torso acceptance (paper: ≈ 2°)
        unit = mine[0]["severity_unit"]
        ax.set_title(fault, fontsize=9)
        ax.set_xlabel(unit, fontsize=8)
        ax.set_ylabel("torso tilt max (deg)", fontsize=8)
    for ax in axes[len(classes):]:
        ax.set_visible(False)
    if classes:
        axes[0].legend(fontsize=7)
    fig.suptitle("Sensor faults: torso tilt max per severity (red x: fell or diverged; grey: 2°)")
    fig.tight_layout()
    if path is not None:
        fig.savefig(path, dpi=110)
    return fig


def PlotWalkingFamily(reports, path=None):
    """Walking families (``runs.walking_family.WalkingFamilyReport``, one per family), case by case:
    the stabilised / baseline ratio of ``grf_z_oscillation_N`` and of the edge-loading fraction
    (log scale; grey line at 1, dotted at the acceptance's median 0.8; a black tick: the ratio
    of the variability about the neighbouring step pairs, ``grf_local_ratio``, a diagnostic that
    a slow drift does not enter), and the stabilised torso's
    pitch and roll ranges (deg; dotted at ±5° and ±10°). A case where either run did not walk to
    the end has no ratio: a red cross marks a stabilised fall, an open one a baseline fall.
    Returns the Figure (saved to ``path`` if given).
    """
    reports = list(reports)
    fig = Figure(figsize=(max(6.0, 0.32 * sum(len(r["cases"]) for r in reports) + 3.0), 8.0))
    ax_r, ax_e, ax_t = fig.subplots(3, 1, sharex=True)
    x0, ticks, labels = 0, [], []
    for k, report in enumerate(reports):
        colour = f"C{k}"
        cases = report["cases"]
        x = np.arange(x0, x0 + len(cases))
        for xi, c in zip(x, cases):
            if c["grf_ratio"] is not None:
                ax_r.bar(xi, c["grf_ratio"], color=colour, width=0.7)
            if c.get("grf_local_ratio") is not None:  # the same with a slow drift removed
                ax_r.plot([xi - 0.35, xi + 0.35], [c["grf_local_ratio"]] * 2, color="k", lw=2)
            if c["edge_ratio"] is not None:
                ax_e.bar(xi, c["edge_ratio"], color=colour, width=0.7)
            for ax in (ax_r, ax_e):
                if c["outcome"] != "walked":
                    ax.plot(xi, 1.0, "x", color="red", ms=9, mew=2)
                elif c["baseline_outcome"] != "walked":
                    ax.plot(xi, 1.0, "o", mfc="none", color="red", ms=8)
            for rng, dx, marker in ((c["torso_pitch_range_deg"], -0.15, "C0"),
                                    (c["torso_roll_range_deg"], 0.15, "C3")):
                if rng is not None:  # a fallen run's range (pale) includes the fall itself
                    ax_t.plot([xi + dx, xi + dx], rng, color=marker, lw=3,
                              alpha=1.0 if c["outcome"] == "walked" else 0.25)
        ax_r.text(x0, 3.2, report["name"] or f"family {k}", fontsize=8, color=colour)
        ticks += list(x)
        labels += [CaseLabel(c) for c in cases]  # the seed, or a single run's name
        x0 += len(cases) + 1
    for ax in (ax_r, ax_e):
        ax.set_yscale("log")
        ax.set_ylim(0.2, 5.0)
        ax.axhline(1.0, color="0.5", lw=0.8)
        ax.axhline(0.8, color="0.5", lw=0.8, ls=":")
        ax.set_yticks([0.25, 0.5, 0.8, 1.0, 2.0, 4.0])
        ax.set_yticklabels(["0.25", "0.5", "0.8", "1", "2", "4"])
        ax.minorticks_off()
    ax_r.set_ylabel("GRF variability ratio\nstabilised / baseline (-)")
    ax_r.set_ylim(0.2, 9.0)  # room for the legend above the family names
    ax_r.plot([], [], color="k", lw=2, label="about the neighbouring step pairs (diagnostic)")
    ax_r.legend(fontsize=7, loc="upper right")
    ax_e.set_ylabel("edge-loading ratio\nstabilised / baseline (-)")
    for limit, colour in ((5.0, "C0"), (10.0, "C3")):
        ax_t.axhline(limit, color=colour, lw=0.8, ls=":")
        ax_t.axhline(-limit, color=colour, lw=0.8, ls=":")
    ax_t.plot([], [], color="C0", lw=3, label="torso pitch range")
    ax_t.plot([], [], color="C3", lw=3, label="torso roll range")
    ax_t.legend(fontsize=7, loc="upper right")
    ax_t.set_ylabel("stabilised torso (deg)")
    ax_t.set_xticks(ticks)
    ax_t.set_xticklabels(labels, fontsize=7)
    for tick in ax_t.get_xticklabels():  # a single run's name is longer than a seed
        if len(tick.get_text()) > 5:
            tick.set_rotation(30)
            tick.set_horizontalalignment("right")
    ax_t.set_xlabel("case (seed, or a single run); red x: the stabilised robot fell, red o: the "
                    "baseline fell; pale: the range of a run that fell")
    fig.suptitle("Walking families: stabilised against the paper's baseline, case by case")
    fig.tight_layout()
    if path is not None:
        fig.savefig(path, dpi=110)
    return fig


def PlotWalkingRates(reports, path=None):
    """Walking families' outcomes against the plate's largest commanded rate.

    One panel for the stabilised robot and one for the paper's baseline. Each case sits at the
    plate's peak rate about x (roll) and about y (pitch), deg/s
    (``platform_peak_rate_deg_s``, from the family's sweep spec). A green dot is a run that
    walked to the end, a red cross one that fell or diverged, labelled with the steps the plant
    made. Marker shapes tell the families apart. Cases without a rate are left out.

    Returns:
        the Figure (saved to ``path`` if given).

    Raises:
        ValueError: no case of any report has a rate (the report was made without the spec).
    """
    reports = list(reports)
    cases = [(k, c) for k, r in enumerate(reports) for c in r["cases"]
             if c.get("platform_peak_rate_deg_s") is not None]
    if not cases:
        raise ValueError("no case has platform_peak_rate_deg_s: make the reports with the "
                         "families' sweep specs (WalkingFamilyReport(..., spec=...))")
    markers = "osD^v<>"
    fig = Figure(figsize=(11.0, 5.0))
    axes = fig.subplots(1, 2, sharex=True, sharey=True)
    for ax, (outcome, steps, title) in zip(axes, (("outcome", "steps", "stabilised"),
                                                  ("baseline_outcome", "baseline_steps",
                                                   "no stabiliser (the paper's baseline)"))):
        for k, c in cases:
            x, y = c["platform_peak_rate_deg_s"]
            walked = c[outcome] == "walked"
            ax.plot(x, y, markers[k % len(markers)] if walked else "x",
                    color="green" if walked else "red", ms=7, mew=2,
                    mfc="green" if walked else "none")
            if not walked:
                ax.annotate(f"{c[steps] if c[steps] is not None else '?'}", (x, y),
                            textcoords="offset points", xytext=(5, 3), fontsize=7, color="red")
        ax.set_title(title)
        ax.set_xlabel("plate's peak rate about x, roll (deg/s)")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("plate's peak rate about y, pitch (deg/s)")
    for k, r in enumerate(reports):
        axes[1].plot([], [], markers[k % len(markers)], color="green",
                     label=f"{r['name'] or f'family {k}'}: walked")
    axes[1].plot([], [], "x", color="red", mew=2, label="fell (steps measured)")
    axes[1].legend(fontsize=7, loc="lower right")
    fig.suptitle("Walking families: outcome against how fast the plate turns")
    fig.tight_layout()
    if path is not None:
        fig.savefig(path, dpi=110)
    return fig


__all__ = ["PlotEnvelopeMap", "PlotEnvelopeCurves", "PlotFaultSuite", "PlotWalkingFamily", "PlotWalkingRates"]
