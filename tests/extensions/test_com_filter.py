"""Tests of coman_drake.extensions.com_filter: the measured COM through a low-pass, and q0 compared
with it through the same low-pass (eq. C1; the admittance block's ``equilibrium_match``).
"""

import math
import types

import numpy as np
import pytest
from admittance_helpers import L_COM, ComFromAngles, FixInputs, Length, Mass, Tick

from coman_drake.extensions.com_filter import ComFilterExtension, ComFilterParams, MatchedEquilibrium
from coman_drake.scenario import LoadScenario, ScenarioError
from coman_drake.stabilizer.admittance_controller import AdmittanceController, AdmittanceParams

WALK_PERIOD_S = 0.001  # the control period of the walking-block tests, s


def _Measured(equilibrium_match=None, **kwargs):
    """The walking law (measured form, 5 Hz rate filter, the paper's walking gains)."""
    params = AdmittanceParams(discretization="measured", rate_filter_hz=5.0,
                              desired_stiffness=[800.0, 110.0], desired_damping=[400.0, 80.0],
                              **kwargs)
    return AdmittanceController(params, WALK_PERIOD_S, equilibrium_match=equilibrium_match)


def _Match(cutoff_hz):
    """The matched equilibrium at ``cutoff_hz`` (0: none, eq. 5 as written)."""
    return MatchedEquilibrium(cutoff_hz, WALK_PERIOD_S) if cutoff_hz else None


def test_matched_equilibrium_filter_reads_no_deviation_from_the_filters_lag():
    """A q0 that moves (the walking sway) and a pendulum that follows it exactly, seen through
    the COM measurement's 3 Hz low-pass: eq. 5 as written reads the filter's lag as a deviation
    and acts on it; with the matched equilibrium at that cut-off, q0 meets the measurement
    through the same filter and θ_d = q0 − τ_g/K_s (no action but the gravity term). A constant
    q0 gives the two forms the same fixed point.
    """
    fc, T = 3.0, WALK_PERIOD_S
    a = 1.0 - math.exp(-2.0 * math.pi * fc * T)
    p = AdmittanceParams()
    Ks, mgl = np.array(p.physical_stiffness), Mass(p) * p.gravity_mps2 * Length(p)
    action = {}
    for matched in (0.0, fc):
        block = _Measured(_Match(matched), filter_equilibrium_rate=True)
        if matched:
            assert block.state_names()[-3:] == ("q0_matched_x", "q0_matched_y", "initialised")
        context = block.CreateDefaultContext()
        q_meas = np.zeros(2)
        worst = 0.0
        for i in range(2000):  # 2 s of a 0.5 Hz sway of 7° about x, 1° about y
            t = i * T
            q0 = np.radians([7.0, 1.0]) * math.sin(math.pi * t)
            q_meas = q0 if i == 0 else q_meas + a * (q0 - q_meas)  # the COM filter's output
            FixInputs(block, context, q0=tuple(q0), com=ComFromAngles(q_meas, L_COM))
            out, _ = Tick(block, context)
            gravity = mgl * np.sin(q_meas) / Ks  # eq. 13 at the measured q, α = 0
            if t > 0.5:
                worst = max(worst, np.max(np.abs(out["pendulum_angle"] - q0 + gravity)))
        action[matched] = worst
    assert action[fc] < 1e-9
    assert action[0.0] > math.radians(0.5)  # the lag alone: ~0.8° about x at 0.5 Hz
    # Constant inputs: both forms settle on the same θ_d (the fixed point of eq. 4).
    thetas = []
    for matched in (0.0, fc):
        block = _Measured(_Match(matched), filter_equilibrium_rate=True)
        context = block.CreateDefaultContext()
        FixInputs(block, context, q0=(0.02, -0.01), com=ComFromAngles([0.015, -0.005], L_COM))
        Tick(block, context)
        FixInputs(block, context, q0=(0.03, -0.02), com=ComFromAngles([0.015, -0.005], L_COM))
        for _ in range(3000):
            out, _ = Tick(block, context)
        thetas.append(out["pendulum_angle"])
    np.testing.assert_allclose(thetas[0], thetas[1], atol=1e-12)


def test_matched_equilibrium_filter_is_validated():
    """A cut-off out of (0, 100] Hz or a non-bool switch is refused naming the field; the block
    takes the matched equilibrium only with the measured form of eq. 5, and the extension gives
    it only there and with ``match_equilibrium``.
    """
    with pytest.raises(ValueError, match=r"cutoff_hz = -1\.0: accepted range \(0, 100\] Hz"):
        ComFilterParams(cutoff_hz=-1.0)
    with pytest.raises(ScenarioError, match=r"controller\.com_filter\.cutoff_hz = -1\.0"):
        LoadScenario("controller: {com_filter: {cutoff_hz: -1.0}}")
    with pytest.raises(ScenarioError, match=r"controller\.com_filter\.match_equilibrium = 1: "
                                            r"must be true or false"):
        LoadScenario("controller: {com_filter: {match_equilibrium: 1}}")
    for kwargs in (dict(discretization="measured_rate"), dict(discretization="consistent"),
                   dict(enabled=False, discretization="measured")):
        with pytest.raises(ValueError, match="equilibrium match.*needs discretization 'measured'"):
            AdmittanceController(AdmittanceParams(**kwargs), WALK_PERIOD_S,
                                 equilibrium_match=MatchedEquilibrium(3.0, WALK_PERIOD_S))
    for settings, kwargs, given in (
            (ComFilterParams(), dict(discretization="measured"), True),
            (ComFilterParams(match_equilibrium=False), dict(discretization="measured"), False),
            (ComFilterParams(), dict(discretization="measured_rate"), False)):
        loop = types.SimpleNamespace(admittance_params=AdmittanceParams(**kwargs),
                                     period_s=WALK_PERIOD_S)
        strategies = ComFilterExtension(settings).AdmittanceStrategies(loop)
        assert ("equilibrium_match" in strategies) is given
        if given:
            a = 1.0 - math.exp(-2.0 * math.pi * settings.cutoff_hz * WALK_PERIOD_S)
            assert strategies["equilibrium_match"].gain == pytest.approx(a, rel=1e-15)
