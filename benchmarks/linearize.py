#!/usr/bin/env python3
"""Wall time of linearising the whole closed loop about quiet standing (goal: under 5 s).

One ``analysis.LinearizeFullLoop()`` with the package defaults: build the diagram and simulate 1 s
of standing, refine to the fixed point of one tick (Newton, AutoDiff Jacobians), the AutoDiff
Jacobian of the tick (the reported linearisation), and the finite-difference cross-check
(``LinearizeFullLoopFD``: two steps per column, dead-zone columns retried). Prints each part, the
"linearisation" (everything after the simulation) against the 5 s target, and the agreement.
"""

import time

from coman_drake import analysis


def main():
    """Prints the timings and the agreement; returns 0 when the linearisation is under 5 s."""
    t0 = time.perf_counter()
    r = analysis.LinearizeFullLoop()
    wall = time.perf_counter() - t0
    t = r["timing_s"]
    print(f"closed loop, {r['state_dim']} discrete states")
    print(f"  build + simulate 1 s:          {t['build_and_simulate']:6.2f} s")
    print(f"  fixed point ({r['operating_point']['steps']} Newton steps):    {t['fixed_point']:6.3f} s")
    print(f"  AutoDiff Jacobian:             {t['autodiff']:6.3f} s")
    print(f"  finite-difference Jacobian:    {t['finite_differences']:6.3f} s   "
          f"({t['finite_differences'] / t['autodiff']:.0f}x AutoDiff)")
    print(f"  linearisation (all but sim):   {t['linearisation']:6.3f} s   (target < 5 s)")
    print(f"  LinearizeFullLoop total:       {wall:6.2f} s")
    print(f"  AutoDiff vs FD: {r['autodiff_vs_fd_rel_err']:.2e} (whole); by system: "
          + ", ".join(f"{k} {v:.1e}" for k, v in r["autodiff_vs_fd_rel_err_by_system"].items()))
    print(f"  spectral radius {r['spectral_radius']:.10f} (4 neutral modes), "
          f"{r['spectral_radius_excluding_neutral']:.8f} without them")
    return 0 if t["linearisation"] < 5.0 else 1


if __name__ == "__main__":
    raise SystemExit(main())
