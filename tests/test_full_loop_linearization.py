"""The whole closed loop converts to AutoDiffXd and its discrete update can be differentiated.

Issue 5 is not finished: here only what holds today is pinned — the conversion, the Jacobian's
size, and that the rows of the SEA and of the Fig. 7 blocks agree with central finite
differences. (The rows of the plant and of the sensors' sampled reaction forces — the
derivatives through the contact solver — do not yet agree; see the README.)
"""

import numpy as np
import pytest
from pydrake.autodiffutils import ExtractGradient, InitializeAutoDiff
from pydrake.systems.analysis import Simulator

from coman_drake.diagram import MakeStabilizationDiagram, SetInitialState
from coman_drake.scenario import Scenario


@pytest.fixture(scope="module")
def linearization():
    """AutoDiff and finite-difference Jacobians of the closed loop's update in quiet standing."""
    sc = Scenario(duration_s=1.0)
    d = MakeStabilizationDiagram(sc)
    ctx = d.CreateDefaultContext()
    SetInitialState(d, ctx, sc)
    sim = Simulator(d, ctx)
    sim.Initialize()
    sim.AdvanceTo(1.0)
    xd = ctx.get_discrete_state()
    sizes = [xd.get_vector(i).size() for i in range(xd.num_groups())]
    x0 = np.concatenate([xd.get_vector(i).value() for i in range(xd.num_groups())])

    def set_state(c, x):
        k = 0
        for i, n in enumerate(sizes):
            c.get_mutable_discrete_state(i).SetFromVector(x[k:k + n])
            k += n

    ad = d.ToAutoDiffXd()
    actx = ad.CreateDefaultContext()
    actx.SetTimeStateAndParametersFrom(ctx)
    set_state(actx, InitializeAutoDiff(x0)[:, 0])
    upd = ad.EvalUniquePeriodicDiscreteUpdate(actx)
    A = np.vstack([ExtractGradient(upd.get_vector(i).CopyToVector().reshape(-1, 1))
                   for i in range(upd.num_groups())])

    def f(x):
        c = d.CreateDefaultContext()
        c.SetTimeStateAndParametersFrom(ctx)
        set_state(c, x)
        u = d.EvalUniquePeriodicDiscreteUpdate(c)
        return np.concatenate([u.get_vector(i).value() for i in range(u.num_groups())])

    h = 1e-6
    Afd = np.column_stack([(f(x0 + h * e) - f(x0 - h * e)) / (2 * h) for e in np.eye(x0.size)])
    return sizes, A, Afd


def test_full_loop_jacobian_shape(linearization):
    """The Jacobian covers every discrete state of the plant and of every block."""
    sizes, A, _ = linearization
    assert A.shape == (sum(sizes), sum(sizes)) and np.all(np.isfinite(A))


def test_block_rows_match_finite_differences(linearization):
    """Rows of the SEA, estimator, admittance, attitude and COM IK states agree with central
    finite differences (the waist quaternion columns excluded: a quaternion is not a vector).
    """
    sizes, A, Afd = linearization
    start = np.cumsum([0] + sizes)
    cols = np.r_[4:A.shape[1]]
    for group in range(2, len(sizes)):  # after the plant (0) and the sensors' F/T memory (1)
        rows = slice(start[group], start[group + 1])
        err = np.linalg.norm(A[rows][:, cols] - Afd[rows][:, cols])
        assert err <= 1e-6 * max(1.0, np.linalg.norm(Afd[rows][:, cols])), group
