"""The walking law per support phase on the reduced model (analysis.support_phases).

The expected modes are recomputed here from the continuous equations of the reduced loop, not
read from the blocks.
"""

import math

import numpy as np
import pytest

from coman_drake.analysis.reduced_loop import MakeReducedLoop
from coman_drake.analysis.support_phases import (
    ONE_FOOT_DAMPING_NMS_PER_RAD,
    ONE_FOOT_STIFFNESS_NM_PER_RAD,
    SupportPhaseModes,
)
from coman_drake.stabilizer.admittance_controller import AdmittanceParams, DefaultPendulumMass

INERTIA = (2.37, 2.33)  # kg·m², about x / y (the walking pose's, runs.sysid.PendulumInertia)


def _SlowestDecay(law, g, stiffness, damping, inertia):
    """−max Re s of the reduced loop's characteristic equation, 1/s, per axis, without filters.

    Linearised about q = q0 = 0: the law gives θ = c_q q − c_v q̇ − mgl q / K_s (eq. 5, measured
    q and q̇; c_q = (K_s − K_d)/K_s, c_v = (B_d − B)/K_s), the authority θ_d = g θ = a q − b q̇;
    the pendulum I q̈ = mgl q + K_p (θ_d − q) + B_p (θ̇_d − q̇) (Fig. 2, damper across the
    spring), so (I + B_p b) s² + (K_p b + B_p (1 − a)) s + K_p (1 − a) − mgl = 0.
    """
    mgl = law.mass_kg * law.gravity_mps2 * law.length_m
    out = []
    for k in range(2):
        Ks, B = law.physical_stiffness[k], law.physical_damping[k]
        Kd, Bd = law.desired_stiffness[k], law.desired_damping[k]
        a = g * ((Ks - Kd) / Ks - mgl / Ks)
        b = g * (Bd - B) / Ks
        Kp, Bp = stiffness[k], damping[k]
        roots = np.roots([inertia[k] + Bp * b, Kp * b + Bp * (1.0 - a), Kp * (1.0 - a) - mgl])
        out.append(float(-np.max(roots.real)))
    return out


def test_the_modes_follow_the_reduced_loops_continuous_equations():
    """Every case's slowest mode against the characteristic equation of the unfiltered loop.

    The law's rates go through a 50 Hz low-pass (without one the measured law is unstable in
    discrete time at its fast mode, through the damper's θ̇_d): its 3 ms lag moves these slow
    modes by ~1 %.
    """
    law = AdmittanceParams(discretization="measured", rate_filter_hz=50.0,
                           desired_stiffness=[800.0, 110.0], desired_damping=[400.0, 80.0],
                           length_m=0.3355, mass_kg=DefaultPendulumMass())
    damping = (44.0, 6.0)  # a little sagittal damping: every case's slowest mode is damped
    grid = (0.0, 0.3, 0.6, 1.0)
    r = SupportPhaseModes(law, 0.0, one_foot_damping=damping, inertia_kgm2=INERTIA,
                          authorities=grid)
    for k, axis in enumerate("xy"):
        both = _SlowestDecay(law, 1.0, law.physical_stiffness, law.physical_damping, INERTIA)
        assert r["double_support"][axis]["decay_rate_1_per_s"] == pytest.approx(both[k], rel=0.03)
        paper = _SlowestDecay(law, 1.0, ONE_FOOT_STIFFNESS_NM_PER_RAD, damping, INERTIA)
        assert r["single_support_paper"][axis]["decay_rate_1_per_s"] == pytest.approx(
            paper[k], rel=0.03)
        for i, g in enumerate(grid):
            expected = _SlowestDecay(law, g, ONE_FOOT_STIFFNESS_NM_PER_RAD, damping, INERTIA)[k]
            got = r["single_support_authority"][axis][i]["decay_rate_1_per_s"]
            assert got == pytest.approx(expected, rel=0.03), (axis, g)
    # The paper's law on one foot returns more slowly than on two about y.
    assert (r["single_support_paper"]["y"]["decay_rate_1_per_s"]
            < 0.6 * r["double_support"]["y"]["decay_rate_1_per_s"])


def test_walking_law_one_foot_modes():
    """The exp5 law (filters on): g = 0 leaves the sagittal one-foot loop undamped at
    √((K_p − mgl)/I); the fastest g lies inside (0, 1) on both axes, and 0.5 is not it about x.
    """
    law = AdmittanceParams(discretization="measured", rate_filter_hz=5.0,
                           filter_equilibrium_rate=True,
                           desired_stiffness=[800.0, 110.0], desired_damping=[400.0, 80.0],
                           length_m=0.3355, mass_kg=DefaultPendulumMass())
    r = SupportPhaseModes(law, 3.0, inertia_kgm2=INERTIA, equilibrium_match_hz=3.0)
    mgl = law.mass_kg * law.gravity_mps2 * law.length_m
    g0 = r["single_support_authority"]["y"][0]
    assert ONE_FOOT_DAMPING_NMS_PER_RAD[1] == 0.0
    assert abs(g0["decay_rate_1_per_s"]) < 1e-3
    assert g0["frequency_hz"] == pytest.approx(
        math.sqrt((ONE_FOOT_STIFFNESS_NM_PER_RAD[1] - mgl) / INERTIA[1]) / (2 * math.pi), rel=0.01)
    grid = r["single_support_authority"]["authority"]
    best = r["best_authority"]
    for axis in "xy":
        assert 0.0 < best[axis] < 1.0
        rates = [m["decay_rate_1_per_s"] for m in r["single_support_authority"][axis]]
        assert rates[grid.index(best[axis])] > rates[-1]  # faster than the paper's law (g = 1)
    rates_x = [m["decay_rate_1_per_s"] for m in r["single_support_authority"]["x"]]
    assert rates_x[grid.index(best["x"])] > 2.0 * rates_x[grid.index(0.5)]


def test_support_phase_modes_validation():
    """An authority grid outside [0, 1] or empty, a negative inertia, an authority without a
    support weight (or the reverse) and a negative COM cut-off are refused, naming the argument.
    """
    law = AdmittanceParams(discretization="measured")
    with pytest.raises(ValueError, match="authorities"):
        SupportPhaseModes(law, authorities=[0.5, 1.2])
    with pytest.raises(ValueError, match="authorities"):
        SupportPhaseModes(law, authorities=[])
    with pytest.raises(ValueError, match="inertia_kgm2"):
        SupportPhaseModes(law, inertia_kgm2=[2.3, -1.0])
    with pytest.raises(ValueError, match="support_weight_l"):
        MakeReducedLoop(admittance_params=law, support_authority=[0.5, 0.5])
    with pytest.raises(ValueError, match="support_weight_l"):
        MakeReducedLoop(admittance_params=law, support_weight_l=1.0)
    with pytest.raises(ValueError, match="com_filter_hz"):
        MakeReducedLoop(admittance_params=law, com_filter_hz=-1.0)


def test_the_walking_scenarios_one_foot_authority_is_the_analysis_optimum():
    """exp5, exp5-sagittal and exp5-lateral ship the one-foot authority (support_authority's
    authority_xy) that SupportPhaseModes finds with the module's identified one-foot plant, the
    walking pose's inertia from the model and the scenario's COM filter with its matched
    equilibrium: the number comes from the analysis.
    """
    from coman_drake.diagram import AdmittanceParamsOf
    from coman_drake.runs.experiments import LoadExperiment
    from coman_drake.runs.sysid import PendulumInertia
    for name in ("exp5", "exp5-sagittal", "exp5-lateral"):
        walk = LoadExperiment(name)
        active = walk.controller.ActiveExtensions()
        assert "support_authority" in active and "com_filter" in active
        com_filter = walk.controller.com_filter
        assert com_filter.match_equilibrium
        best = SupportPhaseModes(AdmittanceParamsOf(walk), com_filter.cutoff_hz,
                                 inertia_kgm2=list(PendulumInertia(walk)),
                                 equilibrium_match_hz=com_filter.cutoff_hz)["best_authority"]
        assert walk.controller.support_authority.authority_xy == pytest.approx(
            [best["x"], best["y"]])
