"""The bench's acceptance on a real trial (slow: a 64 s closed-loop simulation, about two to three
minutes; run by ``python -m pytest -m slow``): the shipped stabiliser at 1° p-p PRTS about pitch
is coherent up to 1.35 Hz, and there the full-loop linearisation predicts its gain within 10 %
and its phase within 10°.
"""

import numpy as np
import pytest

from coman_drake.bench import comtest as bench
from coman_drake.runs.sweep import SweepRun


@pytest.mark.slow
def test_the_stabilised_1deg_prts_is_coherent_and_predicted_by_the_linearisation():
    scenario = bench.TrialScenario("prts", "pitch", 1.0)
    run = SweepRun("slow-prts-1deg", {"protocol": "prts", "axis": "pitch",
                                      "amplitude_pp_deg": 1.0, "configuration": "stabilised"},
                   0, None, scenario)
    row = bench.ExecuteTrial(run)
    assert row["status"] == "ok", row["error"]
    predictions = bench.Predictions(["pitch"], ["stabilised"])
    record = bench.ScoreTrial(row, predictions)
    assert not record["fell"] and record["scored"]
    f = np.array(record["frequencies_hz"])
    upto = f <= 1.35 + 1e-9
    assert upto.sum() == 9
    assert np.min(np.array(record["coherence"])[upto]) >= 0.9
    gain, predicted = np.array(record["gain"])[upto], np.array(record["predicted_gain"])[upto]
    assert np.max(np.abs(predicted / gain - 1.0)) <= 0.10
    phase = np.array(record["phase_deg"])[upto]
    assert np.max(np.abs(np.array(record["predicted_phase_deg"])[upto] - phase)) <= 10.0
    # the plate itself, scored as a sway, is the stimulus 40 ms late: gain 1, phase 0
    assert np.array(record["plate"]["gain"])[upto] == pytest.approx(1.0, abs=0.01)
    assert record["human_likeness"] is not None and np.isfinite(record["human_likeness"])
