"""Paper-style figures (matplotlib, Agg backend; every axis labelled with its unit): the runs' (Figs. 3,
8-18 style), the stability maps of the reduced loop and the release fits of the analysis.
"""

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402 (no pyplot state: Agg renders the PNG)

from coman_drake.analysis.common import (  # noqa: E402
    AXES,
    MAP_DELAYS_TICKS,
    MAP_PERIODS_S,
    STANDING_GAINS,
    WALKING_GAINS,
    AxisIndex,
)
from coman_drake.analysis.reduced_model import ReducedPendulumParams  # noqa: E402
from coman_drake.analysis.stability_maps import MAP_GRIDS, StabilityMap  # noqa: E402
from coman_drake.runs.envelope import STABILISED, SuccessRates  # noqa: E402
from coman_drake.runs.metrics import NetCop  # noqa: E402
from coman_drake.runs.walking_family import CaseLabel  # noqa: E402
from coman_drake.stabilizer.admittance_controller import AdmittanceParams  # noqa: E402


def _Ended(metrics) -> str:
    """A legend's " (fell at … s)" / " (diverged at … s)"; "" for a run that went to its end."""
    if metrics.get("fell"):
        return f" (fell at {metrics['fall_time_s']:.1f} s)"
    if metrics.get("diverged"):
        return f" (diverged at {metrics['divergence_time_s']:.1f} s)"
    return ""


def PlotSysId(result, path):
    """Fig. 3 of the paper from an identification result: (a) torque vs deflection with the
    fitted line per axis; (b) the free oscillation after release with its fitted envelope.
    """
    m = result["metrics"]
    fig, axes = plt.subplots(2, 2, figsize=(11, 7.5))
    for col, axis in enumerate(("x", "y")):
        r = result["raw"][axis]
        th = r["theta_rad"] - r["theta0_rad"]
        tau = r["tau_Nm"] - r["tau0_Nm"]
        ax = axes[0, col]
        mask = r["ramp_mask"]
        ax.plot(np.degrees(th[mask]), tau[mask], ".", ms=2, color="tab:blue", label="simulated")
        k = m[f"stiffness_{axis}_Nm_per_rad"]
        xs = np.linspace(th[mask].min(), th[mask].max(), 10)
        ax.plot(np.degrees(xs), -k * xs + r["fit_intercept"], "r-",
                label=f"fit: K = {k:.0f} N·m/rad")
        kp = m[f"paper_stiffness_{axis}_Nm_per_rad"]
        ax.plot(np.degrees(xs), -kp * xs, "k--", lw=1, label=f"paper: {kp:.0f} N·m/rad")
        ax.set_xlabel(f"COM deflection θ_{axis} [deg]")
        ax.set_ylabel(f"resultant torque τ_{axis} (eq. 24) [N·m]")
        ax.set_title(f"(a) torque vs deflection about {axis}")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
        ax = axes[1, col]
        free = r["free_mask"]
        t = r["t"][free]
        t = t - t[0]
        ax.plot(t, np.degrees(r["theta_rad"][free]), color="tab:blue", label="simulated")
        ax.plot(t, np.degrees(r["free_fit_rad"]), "r--", lw=1,
                label=f"fit: ζ = {m[f'damping_ratio_{axis}']:.3f}, "
                      f"f_d = {m[f'damped_frequency_{axis}_hz']:.2f} Hz")
        off = np.degrees(np.mean(r["free_fit_rad"][-50:]))
        env = np.degrees(m[f"release_amplitude_{axis}_rad"]) * np.exp(
            -m[f"decay_rate_{axis}_per_s"] * t)
        ax.plot(t, off + env, "k:", lw=1, label="fitted envelope")
        ax.plot(t, off - env, "k:", lw=1)
        ax.set_xlabel("time after release [s]")
        ax.set_ylabel(f"COM angle θ_{axis} [deg]")
        ax.set_title(f"(b) free damped oscillation about {axis} "
                     f"(paper ζ = {m[f'paper_damping_ratio_{axis}']})")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
    fig.suptitle("Identification of torsional stiffness and damping (paper Fig. 3), simulated")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path




def _shade_underactuation(ax, t, valid):
    """Shades the samples where a loaded foot fails the contact logic X∩Y∩F (under-actuation)."""
    bad = valid.min(axis=1) < 0.5
    if not bad.any():
        return
    edges = np.diff(np.concatenate([[0], bad.astype(int), [0]]))
    for a, b in zip(np.nonzero(edges == 1)[0], np.nonzero(edges == -1)[0]):
        ax.axvspan(t[a], t[min(b, len(t) - 1)], color="orange", alpha=0.15, lw=0)


def PlotExperiment(runs, path, title=""):
    """Paper-style figure of one experiment: estimate vs true platform angle, net COP, torso
    orientation and COM, for each run in ``runs`` (list of (label, log, metrics)); the first run
    is drawn solid, the others (baselines) dashed. Under-actuation of the first run is shaded.
    """
    fig, axes = plt.subplots(4, 2, figsize=(12, 11), sharex=True)
    styles = ["-", "--", ":"]
    for j, (label, log, metrics) in enumerate(runs):
        t = log["t"]
        ls = styles[j % len(styles)]
        fell = _Ended(metrics)
        for k, axis in enumerate(("x", "y")):
            ax = axes[0, k]
            ax.plot(t, np.degrees(log["terrain_inclination"][:, k]), ls, color="tab:blue",
                    label=f"estimate α̂ filtered, {label}{fell}")
            if j == 0:
                ax.plot(t, np.degrees(log["true_platform_angles"][:, k]), color="k", lw=1,
                        label="true platform angle")
                ax.plot(t, np.degrees(log["foot_inclination_l"][:, k]), color="tab:green",
                        lw=0.8, alpha=0.7, label="left foot inclination α_f")
            ax.set_ylabel(f"about {axis} [deg]")
            ax.set_title(f"terrain inclination about {axis}")
            cop = NetCop(log)
            ax = axes[1, k]
            ax.plot(t, 100 * cop[:, k], ls, color="tab:red", label=label)
            ax.set_ylabel(f"net COP {'xy'[k]} in Σ_B [cm]")
            ax.set_title(f"centre of pressure along {'xy'[k]}")
            rpy = np.degrees(log["imu_rpy"][:, k])
            ax = axes[2, k]
            ax.plot(t, rpy, ls, color="tab:purple", label=label)
            ax.set_ylabel(f"torso {'roll' if k == 0 else 'pitch'} [deg]")
            ax.set_title(f"torso orientation ({'roll' if k == 0 else 'pitch'}, IMU)")
            ax = axes[3, k]
            ax.plot(t, 100 * log["com_B"][:, k], ls, color="tab:brown", label=f"COM, {label}")
            if j == 0:
                ax.plot(t, 100 * log["com_position"][:, k], color="gray", lw=0.8,
                        label="COM reference (eq. 25)")
            ax.set_ylabel(f"COM {'xy'[k]} in Σ_B [cm]")
            ax.set_title(f"COM along {'xy'[k]}")
            ax.set_xlabel("time [s]")
        if j == 0:
            for ax in axes.ravel():
                _shade_underactuation(ax, t, log["foot_valid"])
    return _Finish(fig, axes, path, title + "  (shaded: a foot fails the contact logic X∩Y∩F)")


def PlotWalking(runs, path, title=""):
    """Paper-style figure of walking in place (Figs. 16-18): vertical ground reaction forces of
    both feet, torso roll and pitch, net COP and the inclination estimate against the platform,
    for each run in ``runs`` (list of (label, log, metrics)); the first run solid, baselines
    dashed. The first run's planned single-support phases are shaded.
    """
    fig, axes = plt.subplots(4, 2, figsize=(12, 11), sharex=True)
    styles = ["-", "--", ":"]
    colors = ["tab:blue", "tab:orange", "tab:green"]
    for j, (label, log, metrics) in enumerate(runs):
        t = log["t"]
        ls, color = styles[j % len(styles)], colors[j % len(colors)]
        fell = _Ended(metrics)
        steps = f", {metrics['steps']} steps measured" if "steps" in metrics else ""
        name = f"{label}{fell}{steps}"
        cop = NetCop(log)
        rpy = np.degrees(log["imu_rpy"])
        for k, side in enumerate(("left", "right")):
            axes[0, k].plot(t, log[f"force_z_{side[0]}"].reshape(-1), ls, color=color,
                            lw=0.9, label=name)
            axes[0, k].set_ylabel(f"{side} foot F_z [N]")
            axes[0, k].set_title(f"vertical ground reaction force, {side} foot")
        for k, (axis, angle) in enumerate((("x", "roll"), ("y", "pitch"))):
            axes[1, k].plot(t, rpy[:, k], ls, color=color, label=name)
            axes[1, k].set_ylabel(f"torso {angle} [deg]")
            axes[1, k].set_title(f"torso orientation ({angle}, IMU)")
            axes[2, k].plot(t, 100 * cop[:, k], ls, color=color, label=name)
            axes[2, k].set_ylabel(f"net COP {axis} in Σ_B [cm]")
            axes[2, k].set_title(f"centre of pressure along {axis}")
            axes[3, k].plot(t, np.degrees(log["terrain_inclination"][:, k]), ls, color=color,
                            label=f"estimate α̂ filtered, {label}")
            if j == 0:
                axes[3, k].plot(t, np.degrees(log["true_platform_angles"][:, k]), color="k",
                                lw=1, label="true platform angle")
            axes[3, k].set_ylabel(f"about {axis} [deg]")
            axes[3, k].set_title(f"terrain inclination about {axis}")
            axes[3, k].set_xlabel("time [s]")
        if j == 0 and "support_phase" in log:
            single = log["support_phase"].reshape(-1) > 0.5
            for ax in axes.ravel():
                _shade(ax, t, single, "tab:gray")
    return _Finish(fig, axes, path, title + "  (shaded: planned single support)")


def _Finish(fig, axes, path, title):
    """Grid and legend on every axis, the title, then the PNG at ``path``; returns ``path``."""
    for ax in axes.ravel():
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7, loc="best")
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def _shade(ax, t, mask, color):
    """Shades the spans of ``t`` where ``mask`` holds."""
    edges = np.flatnonzero(np.diff(np.concatenate([[0], mask.astype(int), [0]])))
    for a, b in zip(edges[::2], edges[1::2]):
        ax.axvspan(t[a], t[min(b, len(t) - 1)], color=color, alpha=0.12, lw=0)


def PlotStabilityMaps(path, axis="y", discretization: str = "consistent",
                      desired_stiffness_grid=None, desired_damping_grid=None,
                      periods_s=MAP_PERIODS_S, delays_ticks=MAP_DELAYS_TICKS,
                      pendulum_params: ReducedPendulumParams = None,
                      admittance_params: AdmittanceParams = None):
    """Writes a PNG of stability maps over (K_d, B_d): one panel per control period and sensor delay.

    Each panel shows σ = ln(ρ)/T (1/s; ρ the spectral radius per tick, so σ < 0 is stable and σ is
    comparable across periods; the colours saturate at ±10 1/s), the stability boundary ρ = 1 as a
    black line, and the paper's standing (circle) and walking (square) gains of the axis. Grey: the
    law is undefined.

    Args:
        path: output file (PNG), str or path-like.
        axis: ``"x"`` or ``"y"``.
        discretization: the law's form (``AdmittanceParams.discretization``).
        desired_stiffness_grid: K_d values, N·m/rad; default ``MAP_GRIDS[axis][0]``.
        desired_damping_grid: B_d values, N·m·s/rad; default ``MAP_GRIDS[axis][1]``.
        periods_s: control periods, s (columns); default 1, 2, 5, 10 ms.
        delays_ticks: sensor delays, control periods (rows); default 0-5.
        pendulum_params: the plant (default ``ReducedPendulumParams()``).
        admittance_params: the other controller fields (default ``AdmittanceParams()``).

    Returns:
        ``(path, maps)``: the path written and a dict {(period_s, delay_ticks): spectral radius
        array as ``StabilityMap`` returns it}.
    """
    k = AxisIndex(axis)
    stiffness = np.asarray(MAP_GRIDS[AXES[k]][0] if desired_stiffness_grid is None
                           else desired_stiffness_grid, dtype=float)
    damping = np.asarray(MAP_GRIDS[AXES[k]][1] if desired_damping_grid is None
                         else desired_damping_grid, dtype=float)
    maps = {}
    rows, cols = len(delays_ticks), len(periods_s)
    figure = Figure(figsize=(3.0 * cols + 1.5, 2.3 * rows + 0.8), layout="constrained")
    panels = figure.subplots(rows, cols, squeeze=False, sharex=True, sharey=True)
    limit = 10.0  # 1/s: the slow poles of the stable loops lie within a few 1/s of 0
    mesh = None
    for r, delay in enumerate(delays_ticks):
        for c, period in enumerate(periods_s):
            rho = StabilityMap(stiffness, damping, period, delay, discretization, axis,
                               pendulum_params, admittance_params)
            maps[(float(period), int(delay))] = rho
            sigma = np.clip(np.log(rho) / period, -limit, limit)
            panel = panels[r, c]
            panel.set_facecolor("0.8")
            mesh = panel.pcolormesh(stiffness, damping, np.ma.masked_invalid(sigma), cmap="RdBu_r",
                                    vmin=-limit, vmax=limit, shading="nearest")
            if np.nanmin(rho) < 1.0 < np.nanmax(rho):
                panel.contour(stiffness, damping, np.ma.masked_invalid(rho), levels=[1.0],
                              colors="k", linewidths=1.0)
            for gains, marker in ((STANDING_GAINS, "o"), (WALKING_GAINS, "s")):
                panel.plot(gains[0][k], gains[1][k], marker, mfc="none", mec="k", ms=6)
            panel.set_title(f"T = {period * 1e3:g} ms, delay {delay}", fontsize=9)
            if r == rows - 1:
                panel.set_xlabel(f"K_d,{AXES[k]} [N·m/rad]")
            if c == 0:
                panel.set_ylabel(f"B_d,{AXES[k]} [N·m·s/rad]")
    figure.suptitle(f"Reduced loop, axis {AXES[k]}, '{discretization}' form: "
                    f"σ = ln(spectral radius)/T [1/s] (black: ρ = 1)")
    figure.colorbar(mesh, ax=panels, shrink=0.5, label="σ = ln ρ / T [1/s] (< 0 stable)")
    figure.savefig(path, dpi=110)
    return path, maps


def PlotReleaseFit(path, results):
    """Writes a PNG of ``FitReleaseDamping`` results: one panel per result (axis).

    Each panel: the COM angle after the release from the full simulation, the linearisation's
    prediction from the same state, the reduced model's release, and the two-pole fit of the
    simulation, about the final angle; the legend gives each effective damping ratio.

    Returns:
        ``path``.
    """
    results = [results] if isinstance(results, dict) else list(results)
    figure = Figure(figsize=(5.5 * len(results), 3.6), layout="constrained")
    panels = figure.subplots(1, len(results), squeeze=False)[0]
    for panel, r in zip(panels, results):
        zeta, star = r["damping_ratio"], r["theta_star_rad"]
        t = r["t_s"]
        panel.plot(t, np.degrees(r["theta_rad"] - star), lw=2.0,
                   label=f"full model, simulated (ζ = {zeta['release']:.2f})")
        panel.plot(t, np.degrees(r["theta_linear_rad"] - star), "--",
                   label=f"full-loop linearisation (ζ = {zeta['linearisation']:.2f})")
        fit = r["fit_release_rad"]  # over the fitted window, a prefix of t
        panel.plot(t[:len(fit)], np.degrees(fit - star), ":", color="k", lw=1.0,
                   label="two-pole fit of the simulation")
        reduced = r["theta_reduced_rad"]
        panel.plot(r["t_reduced_s"], np.degrees(reduced - reduced[-1]), "-.",
                   label=f"reduced model (ζ = {zeta['reduced']:.2f})")
        name = "sagittal (about y)" if r["axis"] == "y" else "lateral (about x)"
        panel.set_title(f"{name}: release after a {r['force_N']:g} N push; slow pole "
                        f"{r['slow_pole_per_s']['linearisation']:.2f} 1/s", fontsize=9)
        panel.set_xlabel("time after release [s]")
        panel.set_ylabel("COM angle − final [deg]")
        panel.legend(fontsize=8)
    figure.savefig(path, dpi=110)
    return path


__all__ = ["PlotExperiment", "PlotReleaseFit", "PlotStabilityMaps", "PlotSupportPhaseModes",
           "PlotSysId", "PlotTorsoFeedbackLimits", "PlotWalking"]


def PlotSupportPhaseModes(result, path):
    """Writes a PNG of ``analysis.SupportPhaseModes``: per axis, the one-foot loop's slowest mode
    against the law's one-foot authority g, beside the double-support loop.

    Top row: the decay rate of the slowest mode, 1/s (higher: back to rest sooner), the grid's
    fastest g marked; bottom row: its damping ratio (1 for a real mode). Horizontal line: both
    feet (the law matched to Fig. 3's plant).

    Returns:
        ``path``.
    """
    scan = result["single_support_authority"]
    g = np.asarray(scan["authority"], dtype=float)
    figure = Figure(figsize=(10.0, 5.6), layout="constrained")
    panels = figure.subplots(2, 2, sharex=True)
    for column, axis in enumerate(AXES):
        decay = [m["decay_rate_1_per_s"] for m in scan[axis]]
        zeta = [m["damping_ratio"] for m in scan[axis]]
        top, bottom = panels[0][column], panels[1][column]
        top.plot(g, decay, "o-", ms=3, label="one foot, the law's action × g")
        best = result["best_authority"][axis]
        top.axvline(best, color="tab:green", ls=":", label=f"fastest g = {best:.2f}")
        for case, style, label in (("double_support", "--", "both feet (the law matched)"),):
            top.axhline(result[case][axis]["decay_rate_1_per_s"], color="k", ls=style, lw=1.0,
                        label=label)
        name = "lateral (about x)" if axis == "x" else "sagittal (about y)"
        top.set_title(f"{name}: slowest closed-loop mode", fontsize=9)
        top.set_ylabel("decay rate [1/s]")
        top.legend(fontsize=7)
        bottom.plot(g, zeta, "o-", ms=3)
        bottom.axvline(best, color="tab:green", ls=":")
        bottom.set_ylim(-0.05, 1.05)
        bottom.set_xlabel("one-foot authority g (g = 1: the paper's law) [-]")
        bottom.set_ylabel("damping ratio [-]")
    figure.suptitle("The walking law per support phase on the reduced model of Fig. 2 "
                    "(one foot: the identified one-foot stiffness and damping)", fontsize=10)
    figure.savefig(path, dpi=110)
    return path


def PlotTorsoFeedbackLimits(limits, path, shipped_gain_xy=None):
    """Writes a PNG of ``analysis.TorsoFeedbackGainLimit`` per axis: the full loop's spectral
    radius per tick (neutral modes excluded) against the IMU torso feedback's gain, at every
    gain the bisection evaluated, with the limit, half of it and the shipped gain marked.

    Args:
        limits: ``{"x": result, "y": result}`` of ``TorsoFeedbackGainLimit``.
        path: the PNG to write.
        shipped_gain_xy: optional [k_x, k_y] a scenario ships, drawn as a dotted line.

    Returns:
        ``path``.
    """
    figure = Figure(figsize=(10.0, 3.6), layout="constrained")
    panels = figure.subplots(1, 2)
    for column, axis in enumerate(AXES):
        result, ax = limits[axis], panels[column]
        points = sorted(result["evaluations"])
        k = [p[0] for p in points]
        ax.plot(k, [p[1] - 1.0 for p in points], "o-", ms=3, label="full loop, quiet standing")
        ax.axhline(0.0, color="k", lw=0.8)
        if result["limit"] is not None:
            mode = result["unstable_mode"]
            ax.axvline(result["limit"], color="tab:red", ls="--",
                       label=f"limit {result['limit']:.2f} ({mode['frequency_hz']:.1f} Hz mode)")
        ax.axvline(result["recommended"], color="tab:green", ls="-.",
                   label=f"half the limit {result['recommended']:.2f}")
        if shipped_gain_xy is not None:
            ax.axvline(shipped_gain_xy[column], color="tab:purple", ls=":",
                       label=f"shipped {shipped_gain_xy[column]:.2f}")
        name = "roll (about x)" if axis == "x" else "pitch (about y)"
        ax.set_title(f"{name}", fontsize=9)
        ax.set_xlim(left=0.0)
        ax.set_xlabel("IMU torso feedback gain k [-]")
        ax.set_ylabel("spectral radius − 1 [per tick]")
        ax.legend(fontsize=7)
    figure.suptitle("The IMU torso feedback's gain limit: the whole closed loop linearised about "
                    "quiet standing with exp5's controller", fontsize=10)
    figure.savefig(path, dpi=110)
    return path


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


def PlotFullLoopGainMap(result, path, sweep_rows=None, success=None):
    """The full loop's spectral radius over (K_d, B_d) (``analysis.full_loop.FullLoopGainMap``),
    with a gains sweep's outcomes on top (``sweep_rows``: rows with the two swept fields; circle
    = success, cross = failure by ``success(row)``).
    """
    axis = result["axis"]
    K, B, rho = np.array(result["stiffness"]), np.array(result["damping"]), result["rho"]
    fig = Figure(figsize=(6.0, 4.6))
    ax = fig.subplots()
    growth = np.log(np.where(np.isfinite(rho), rho, np.nan)) / 1e-3  # 1/s, per-tick radius
    mesh = ax.pcolormesh(K, B, growth, shading="nearest", cmap="coolwarm", vmin=-3.0, vmax=3.0)
    fig.colorbar(mesh, ax=ax, label="ln(spectral radius) / T  (1/s; > 0 grows)")
    for i in range(len(B)):
        for j in range(len(K)):
            text = "fell\nsettling" if not np.isfinite(rho[i, j]) else f"{rho[i, j]:.4f}"
            ax.text(K[j], B[i], text, ha="center", va="center", fontsize=7)
    if sweep_rows:
        kf = f"controller.admittance.desired_stiffness[{'xy'.index(axis)}]"
        bf = f"controller.admittance.desired_damping[{'xy'.index(axis)}]"
        for r in sweep_rows:
            if r.get("baseline") is None:
                ok = success(r) if success else not (r.get("fell") or r.get("diverged"))
                ax.plot(r[kf], r[bf], "o" if ok else "x", color="k", mfc="none", ms=14,
                        mew=1.5)
    ax.set_xlabel(f"K_d^{axis} (N·m/rad)")
    ax.set_ylabel(f"B_d^{axis} (N·m·s/rad)")
    ax.set_title("full loop about quiet standing (colour, ρ per tick) and the exp4 sweep "
                 "(o stands, x falls)", fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    return path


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
