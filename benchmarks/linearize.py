#!/usr/bin/env python3
"""Wall time of linearising the whole closed loop about quiet standing (issue 5: under 5 s).

Measures, in one run: building and settling the diagram (1 s simulated), the AutoDiff Jacobian of
the unique periodic discrete update (``analysis.LinearizeDiscrete``) and the central
finite-difference Jacobian (``analysis.LinearizeDiscreteFD``), and prints their ratio.
"""

import time

from pydrake.systems.analysis import Simulator

from coman_drake import analysis
from coman_drake.diagram import MakeStabilizationDiagram, SetInitialState
from coman_drake.scenario import Scenario


def main():
    """Prints the timings."""
    t0 = time.perf_counter()
    sc = Scenario(duration_s=1.0)
    d = MakeStabilizationDiagram(sc)
    ctx = d.CreateDefaultContext()
    SetInitialState(d, ctx, sc)
    sim = Simulator(d, ctx)
    sim.Initialize()
    sim.AdvanceTo(1.0)
    t1 = time.perf_counter()
    A, _ = analysis.LinearizeDiscrete(d, ctx)
    t2 = time.perf_counter()
    analysis.LinearizeDiscreteFD(d, ctx)
    t3 = time.perf_counter()
    print(f"closed loop, {A.shape[0]} discrete states")
    print(f"  build + settle 1 s:           {t1 - t0:6.2f} s")
    print(f"  AutoDiff Jacobian:            {t2 - t1:6.3f} s")
    print(f"  finite-difference Jacobian:   {t3 - t2:6.3f} s   ({(t3 - t2) / (t2 - t1):.1f}x AutoDiff)")
    print(f"  linearisation total:          {t3 - t1:6.3f} s   (target < 5 s)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
