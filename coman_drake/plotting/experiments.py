"""Paper-style figures of the runs (Figs. 3, 8-18 style; every axis labelled with its unit):
the identification, an experiment with its baseline, a walking run.
"""

import matplotlib.pyplot as plt
import numpy as np

from coman_drake.runs.metrics import NetCop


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
            if "terrain_inclination" in log:  # a stabiliser with an inclination estimate
                ax.plot(t, np.degrees(log["terrain_inclination"][:, k]), ls, color="tab:blue",
                        label=f"estimate α̂ filtered, {label}{fell}")
            if j == 0:
                ax.plot(t, np.degrees(log["true_platform_angles"][:, k]), color="k", lw=1,
                        label="true platform angle")
                if "foot_inclination_l" in log:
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
            if j == 0 and "com_position" in log:
                ax.plot(t, 100 * log["com_position"][:, k], color="gray", lw=0.8,
                        label="COM reference (eq. 25)")
            ax.set_ylabel(f"COM {'xy'[k]} in Σ_B [cm]")
            ax.set_title(f"COM along {'xy'[k]}")
            ax.set_xlabel("time [s]")
        if j == 0 and "foot_valid" in log:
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
            if "terrain_inclination" in log:
                axes[3, k].plot(t, np.degrees(log["terrain_inclination"][:, k]), ls,
                                color=color, label=f"estimate α̂ filtered, {label}")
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


__all__ = ["PlotSysId", "PlotExperiment", "PlotWalking"]
