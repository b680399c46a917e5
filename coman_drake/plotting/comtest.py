"""Figures and tables of the COMTEST bench (``coman_drake.bench.comtest``): the Bode figure of the
PRTS trials per axis (gain, phase, coherence against frequency; a curve per amplitude and
configuration, the linearisation's prediction and the human reference beside), a scored trial's
own Bode figure, and the transient and sinusoid indicators as a table.
"""

import numpy as np
from matplotlib import colormaps
from matplotlib.figure import Figure  # (no pyplot state: Agg renders the PNG)

from coman_drake._internal import comtest

#: Line style of each configuration.
_STYLE = {"stabilised": "-", "no_adaptation": "--", "no_stabilizer": ":"}


def _HumanMean():
    """(frequencies, gain, phase_deg) of the human reference's mean FRF."""
    ref = comtest.LoadHumanReference()
    frf = np.asarray(ref.mean_frf)
    return np.asarray(ref.frequencies_hz), np.abs(frf), np.degrees(np.unwrap(np.angle(frf)))


def _BodeAxes(fig):
    axes = fig.subplots(3, 1, sharex=True)
    axes[0].set_ylabel("gain (sway / tilt)")
    axes[1].set_ylabel("phase (deg)")
    axes[2].set_ylabel("coherence")
    axes[2].set_xlabel("frequency (Hz)")
    axes[2].set_ylim(0.0, 1.05)
    for ax in axes:
        ax.set_xscale("log")
        ax.grid(True, which="both", alpha=0.3)
    return axes


def _DrawHuman(axes):
    f, gain, phase = _HumanMean()
    axes[0].plot(f, gain, "o-", color="tab:red", lw=2.5, ms=4, alpha=0.6,
                 label=f"human mean ({comtest.HUMAN_REFERENCE_LABEL})")
    axes[1].plot(f, phase, "o-", color="tab:red", lw=2.5, ms=4, alpha=0.6)


def PlotComtestBode(records, axis: str, path, human: bool = None, title: str = ""):
    """The Bode figure of the scored PRTS trials about ``axis``: per configuration (line style)
    and amplitude (colour) the measured gain, phase and coherence; per configuration the
    linearisation's prediction (black, the same style); the human reference's mean (about pitch,
    the reference's axis; ``human`` forces it on or off). Fallen trials are listed in the title.
    """
    prts = [r for r in records if r["protocol"] == "prts" and r["axis"] == axis]
    amplitudes = sorted({r["amplitude_pp_deg"] for r in prts})
    cmap = colormaps["viridis"]
    colour = {a: cmap(i / max(1, len(amplitudes) - 1)) for i, a in enumerate(amplitudes)}
    fig = Figure(figsize=(8.5, 9.0))
    axes = _BodeAxes(fig)
    predicted = {}
    for r in prts:
        style = _STYLE.get(r["configuration"], "-.")
        if r.get("predicted_gain") is not None:
            predicted[r["configuration"]] = (r["frequencies_hz"], r["predicted_gain"],
                                             r["predicted_phase_deg"])
        if not r.get("scored"):
            continue
        label = f"{r['configuration']}, {r['amplitude_pp_deg']:g}° p-p"
        f = r["frequencies_hz"]
        axes[0].plot(f, r["gain"], style, color=colour[r["amplitude_pp_deg"]], label=label)
        axes[1].plot(f, r["phase_deg"], style, color=colour[r["amplitude_pp_deg"]])
        axes[2].plot(f, r["coherence"], style, color=colour[r["amplitude_pp_deg"]])
    for configuration, (f, gain, phase) in predicted.items():
        style = _STYLE.get(configuration, "-.")
        axes[0].plot(f, gain, style, color="k", lw=2.2, label=f"{configuration}, linearised")
        axes[1].plot(f, phase, style, color="k", lw=2.2)
    if human if human is not None else axis == "pitch":
        _DrawHuman(axes)
    fallen = [f"{r['configuration']} {r['amplitude_pp_deg']:g}°" for r in prts if r.get("fell")]
    axes[0].set_title((title or f"COMTEST PRTS about {axis}")
                      + (f"; fell (not scored): {', '.join(fallen)}" if fallen else ""),
                      fontsize=9)
    axes[0].legend(fontsize=6, ncol=2, loc="best")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    return path


def PlotScoredTrial(score: dict, path, title: str = "scored trial"):
    """The Bode figure of one scored PRTS recording (``bench.comtest.ScoreResponse``), with its
    95 % gain bounds and the human reference's mean.
    """
    fig = Figure(figsize=(7.5, 8.0))
    axes = _BodeAxes(fig)
    f = np.asarray(score["frequencies_hz"])
    gain, bound = np.asarray(score["gain"]), np.asarray(score["gain_bound"], dtype=float)
    axes[0].errorbar(f, gain, yerr=bound, fmt="o-", color="tab:blue", capsize=3,
                     label="this trial (95 % bounds)")
    axes[1].plot(f, score["phase_deg"], "o-", color="tab:blue")
    axes[2].plot(f, score["coherence"], "o-", color="tab:blue")
    _DrawHuman(axes)
    human = score.get("human_likeness")
    axes[0].set_title(title + (f"; human likeness {human:.2f}" if human is not None else ""),
                      fontsize=9)
    axes[0].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    return path


def _Cell(value, digits=3):
    if value is None or (isinstance(value, float) and not np.isfinite(value)):
        return "–"
    return f"{value:.{digits}g}" if isinstance(value, (int, float)) else str(value)


#: The columns of the indicator table: (protocol, key, header).
_INDICATORS = {
    "raised_cosine": [("delay_time_s", "delay (s)"), ("rise_time_s", "rise (s)"),
                      ("peak_time_s", "peak (s)"), ("overshoot_pct", "overshoot (%)"),
                      ("settling_time_s", "settling (s)"), ("final_value_deg", "final (deg)")],
    "sinusoid": [("pp_gain", "p-p gain"), ("gain", "gain"),
                 ("phase_deg", "phase (deg)"), ("power_ratio", "power ratio")],
}


def IndicatorTable(records, protocol: str) -> str:
    """A markdown table of the transient (``raised_cosine``) or sinusoid indicators of the
    records, one row per trial (fallen trials marked).
    """
    columns = _INDICATORS[protocol]
    lines = ["| axis | configuration | amplitude (deg p-p) | "
             + " | ".join(h for _, h in columns) + " |",
             "|---|---|---|" + "---|" * len(columns)]
    for r in records:
        if r["protocol"] != protocol:
            continue
        cells = ([_Cell(r.get(k)) for k, _ in columns] if r.get("scored")
                 else ["fell"] + [""] * (len(columns) - 1))
        lines.append(f"| {r['axis']} | {r['configuration']} | {r['amplitude_pp_deg']:g} | "
                     + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


__all__ = ["IndicatorTable", "PlotComtestBode", "PlotScoredTrial"]
