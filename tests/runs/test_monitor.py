"""Each criterion of the run monitor (coman_drake.runs.monitor) on a small scripted case.

A scripted "sensors" system replays a known history (a torso tilting at a constant rate, a COM
sinking or sliding out of the support, a state turning NaN, an update raising); the monitor must
stop the run at the moment its criterion is met — not earlier, not later than its check period.
"""

import json
import math

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import BasicVector, DiagramBuilder, LeafSystem

from coman_drake import cli
from coman_drake.runs import experiments
from coman_drake.runs.monitor import (
    ComOutsideSupport,
    FallCriteria,
    FallMonitor,
    SimulateMonitored,
)

PERIOD_S = 0.001


class _ScriptedSensors(LeafSystem):
    """Outputs the sensor ports the monitor reads as functions of time; a 1 kHz tick counter
    (so the simulator steps every millisecond, as the closed loop does).

    ``tilt_rad(t)``, ``com_W(t)`` (3), ``fz(t)`` → (left, right) N; ``nan_after_s``: the
    counter state turns NaN from that time; ``raise_after_s``: the update raises RuntimeError.
    """

    def __init__(self, tilt_rad=lambda t: 0.0, com_W=lambda t: [0.02, 0.0, 0.35],
                 fz=lambda t: (78.0, 78.0), nan_after_s=None, raise_after_s=None):
        super().__init__()
        self._state = self.DeclareDiscreteState(1)
        self._nan_after_s, self._raise_after_s = nan_after_s, raise_after_s
        self.DeclarePeriodicDiscreteUpdateEvent(PERIOD_S, 0.0, self._tick)

        def out(name, size, f):
            self.DeclareVectorOutputPort(
                name, BasicVector(size),
                lambda c, o: o.SetFromVector(np.atleast_1d(np.asarray(f(c.get_time()), float))))
        out("true_torso_tilt", 1, tilt_rad)
        out("true_com_W", 3, com_W)
        out("force_z_l", 1, lambda t: fz(t)[0])
        out("force_z_r", 1, lambda t: fz(t)[1])
        out("true_sole_pose_l_W", 7, lambda t: [1, 0, 0, 0, 0, 0.07, 0])
        out("true_sole_pose_r_W", 7, lambda t: [1, 0, 0, 0, 0, -0.07, 0])
        out("true_platform_pose_W", 7, lambda t: [1, 0, 0, 0, 0, 0, 0])

    def _tick(self, context, state):
        t = context.get_time()
        if self._raise_after_s is not None and t >= self._raise_after_s:
            raise RuntimeError("scripted solver failure\nsecond line")
        bad = self._nan_after_s is not None and t >= self._nan_after_s
        state.set_value(0, [np.nan if bad else context.get_discrete_state(0).GetAtIndex(0) + 1])


def _Run(sensors, criteria=FallCriteria(), extra=None, duration_s=1.0):
    builder = DiagramBuilder()
    builder.AddSystem(sensors)
    diagram = builder.Build()
    simulator = Simulator(diagram)
    monitor = FallMonitor(diagram, sensors, criteria,
                          extra_check=extra(sensors) if extra else None)
    simulator.set_monitor(monitor)
    simulator.Initialize()
    SimulateMonitored(simulator, monitor, duration_s)
    return monitor, simulator.get_context().get_time()


@pytest.mark.parametrize("threshold_deg", [20.0, 35.0])
def test_torso_tilt_stops_the_run_when_the_tilt_passes_the_threshold(threshold_deg):
    """Tilting at 50°/s: the fall is declared within one 10 ms check of threshold / 50 s."""
    rate = math.radians(50.0)
    monitor, t_end = _Run(_ScriptedSensors(tilt_rad=lambda t: rate * t),
                          FallCriteria(torso_tilt_max_deg=threshold_deg))
    crossing = threshold_deg / 50.0
    assert monitor.fell and not monitor.diverged
    assert "torso tilt" in monitor.reason
    assert crossing <= monitor.time_s <= crossing + 0.010 + 1e-9
    assert t_end == pytest.approx(monitor.time_s)


def test_upright_torso_runs_to_the_end():
    """Tilting at 50°/s for 0.6 s (30°) stays below 35°: no fall, the run reaches its end."""
    monitor, t_end = _Run(_ScriptedSensors(tilt_rad=lambda t: math.radians(50.0) * t),
                          duration_s=0.6)
    assert not monitor.fell and not monitor.diverged and monitor.reason == ""
    assert t_end == pytest.approx(0.6)


def test_com_height_criterion():
    """The COM sinking at 0.5 m/s from 0.35 m passes 0.15 m at 0.4 s: a fall then."""
    monitor, _ = _Run(_ScriptedSensors(com_W=lambda t: [0.02, 0.0, 0.35 - 0.5 * t]))
    assert monitor.fell and "COM height" in monitor.reason
    assert 0.4 <= monitor.time_s <= 0.41 + 1e-9


def test_com_outside_support_for_longer_than_the_hold():
    """The COM sliding forward at 0.5 m/s leaves the toe edge (x = 0.13 m) at 0.22 s from
    x = 0.02 m; with a 0.3 s hold the fall comes 0.3 s after the first 50 ms check outside.
    """
    monitor, _ = _Run(_ScriptedSensors(com_W=lambda t: [0.02 + 0.5 * t, 0.0, 0.35]),
                      extra=lambda s: ComOutsideSupport(s, force_min_N=10.0, hold_s=0.3))
    assert monitor.fell and "COM outside the support polygon" in monitor.reason
    # Checked every 50 ms: the first check outside comes within 50 ms of the exit at 0.22 s,
    # the fall at the first check more than 0.3 s later.
    assert 0.22 + 0.3 - 1e-9 <= monitor.time_s <= 0.22 + 0.05 + 0.3 + 0.05 + 1e-9


def test_no_foot_loaded_counts_as_outside():
    """Both feet unloaded from 0.1 s (no support polygon): a fall after the hold, said so."""
    monitor, _ = _Run(_ScriptedSensors(fz=lambda t: (78.0, 78.0) if t < 0.1 else (0.0, 0.0)),
                      extra=lambda s: ComOutsideSupport(s, force_min_N=10.0, hold_s=0.2))
    assert monitor.fell and "no foot in contact" in monitor.reason
    assert 0.3 < monitor.time_s <= 0.4 + 1e-9


def test_non_finite_state_is_a_divergence_found_at_once():
    """A state turning NaN at 0.2345 s ends the run as diverged (not fell) at that step."""
    monitor, t_end = _Run(_ScriptedSensors(nan_after_s=0.2345))
    assert monitor.diverged and not monitor.fell
    assert monitor.reason == "non-finite state"
    # Written by the update of the 0.235 s tick, seen by the monitor at the end of that step.
    assert 0.2345 <= monitor.time_s <= 0.235 + PERIOD_S + 1e-9
    assert t_end == pytest.approx(monitor.time_s)


def test_solver_failure_ends_the_run_as_diverged():
    """A RuntimeError in AdvanceTo (as a contact-solver failure raises) is caught: the run ends
    as diverged with the error's first line, no exception escapes.
    """
    monitor, t_end = _Run(_ScriptedSensors(raise_after_s=0.3))
    assert monitor.diverged and not monitor.fell
    assert monitor.reason == "solver failure: scripted solver failure"
    assert monitor.time_s == pytest.approx(0.3, abs=1e-6) and t_end < 0.31


def test_cli_run_that_diverges_writes_metrics_and_exits_0(tmp_path, monkeypatch):
    """`coman-drake run` whose simulator fails (a RuntimeError in AdvanceTo) writes its metrics
    with ``diverged: true`` and the reason, and exits with 0 — no traceback.
    """
    class FailingSimulator(experiments.Simulator):
        def AdvanceTo(self, t):  # fails on the way from 0.25 s
            status = super().AdvanceTo(min(t, 0.25))
            if t > 0.25:
                raise RuntimeError("SAP solver failed to converge")
            return status

    monkeypatch.setattr(experiments, "Simulator", FailingSimulator)
    out = tmp_path / "run"
    assert cli.main(["run", "exp4", "--duration", "2.0", "--no-baseline", "--quiet",
                     "--out", str(out)]) == 0
    m = json.loads((out / "metrics.json").read_text())
    assert m["diverged"] is True and m["fell"] is False
    assert m["divergence_reason"] == "solver failure: SAP solver failed to converge"
    assert m["divergence_time_s"] == pytest.approx(0.25, abs=0.002)
