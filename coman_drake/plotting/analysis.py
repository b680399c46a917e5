"""Figures of the linearised analysis: the reduced loop's stability maps, the release fits, the
walking law per support phase, the torso feedback's gain limit, the full loop's gain map.
"""

import numpy as np
from matplotlib.figure import Figure  # (no pyplot state: Agg renders the PNG)

from coman_drake.analysis.common import (
    AXES,
    MAP_DELAYS_TICKS,
    MAP_PERIODS_S,
    STANDING_GAINS,
    WALKING_GAINS,
    AxisIndex,
)
from coman_drake.analysis.reduced_model import ReducedPendulumParams
from coman_drake.analysis.stability_maps import MAP_GRIDS, StabilityMap
from coman_drake.stabilizer.admittance_controller import AdmittanceParams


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


__all__ = ["PlotFullLoopGainMap", "PlotReleaseFit", "PlotStabilityMaps", "PlotSupportPhaseModes",
           "PlotTorsoFeedbackLimits"]
