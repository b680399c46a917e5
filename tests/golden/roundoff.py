"""How far a golden case moves under round-off: the short pin's cases run with the COM IK's task
errors scaled by (1 + 1e-15) in the solver's float path — a change at the last bits, as any
change of summation order makes — and compared with the pin.

    python tests/golden/roundoff.py [CASE ...]     # default: every short case

A case whose metrics move under this perturbation by more than the golden tolerance is
round-off sensitive: a change of form that moves it by as much is explained by round-off, not a
change of physics. (With the robot's own sensing, the 12-bit encoders and the F/T resolution
quantise the inputs, so a last-bit change flips a quantisation step and the runs part.)
"""

import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import golden_metrics  # noqa: E402


def Perturb(scale: float = 1.0 + 1e-15):
    """Scales the COM IK's float task targets' errors by ``scale`` (the solver's inputs)."""
    from coman_drake.stabilizer import com_ik_solver

    solve = com_ik_solver.ComIkSolver._SolveFloat

    def Scaled(self, x_prev, targets):
        com, torso, R_l, p_l, R_r, p_r = targets
        return solve(self, x_prev, ([c * scale for c in com], torso, R_l, p_l, R_r, p_r))

    com_ik_solver.ComIkSolver._SolveFloat = Scaled


def main(argv=None) -> int:
    only = (argv if argv is not None else sys.argv[1:]) or None
    Perturb()
    pinned = json.loads(golden_metrics.GOLDEN_SHORT.read_text())
    for key, case in golden_metrics.Cases(short=True):
        if only and key not in only:
            continue
        _, metrics, _ = golden_metrics.RunCase((key, case))
        differences = golden_metrics.Compare(pinned[key], metrics)
        print(f"{key}: {len(differences)} differences beyond the golden tolerance"
              + "".join(f"\n  {d}" for d in differences[:4]))
    return 0


if __name__ == "__main__":
    sys.exit(main())
