"""Paper-style figures (matplotlib, Agg backend; every axis labelled with its unit)."""

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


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


__all__ = ["PlotSysId"]
