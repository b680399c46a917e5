"""A stand-in for the bench's trial (``bench.comtest.ExecuteTrial``) that simulates nothing: the
sway is a known linear response of the trial's stimulus, so the bench's plumbing (Dask, rows,
resume, scoring, figures, comtest.json) is tested in seconds. Importable by Dask's workers
(spawned with the test process's sys.path).
"""

import numpy as np

from coman_drake.bench.comtest import Stimulus

#: The fake body: sway = GAIN × the plate's tilt, DELAY_SAMPLES late; the plate follows the
#: stimulus 4 samples late, as the simulated one does.
GAIN = {"stabilised": 0.3, "no_adaptation": 0.9, "no_stabilizer": 1.0}
DELAY_SAMPLES = 3


def ExecuteFakeTrial(run) -> dict:
    """A row like ExecuteTrial's; the 16° no_stabilizer trials 'fall' (not scored)."""
    v = run.values
    stimulus = Stimulus(v["protocol"], v["amplitude_pp_deg"])
    plate = np.concatenate([np.zeros(4), stimulus[:-4]])
    sway = GAIN[v["configuration"]] * np.concatenate([np.zeros(DELAY_SAMPLES),
                                                      plate[:-DELAY_SAMPLES]])
    fell = v["configuration"] == "no_stabilizer" and v["amplitude_pp_deg"] >= 16
    return {"run_id": run.run_id, **v, "seed": run.seed, "baseline": run.baseline,
            "sensing": run.scenario.sensing.preset, "controller": run.scenario.controller.kind,
            "extensions": list(run.scenario.controller.ActiveExtensions()), "fell": fell,
            "diverged": False, "fall_time_s": 10.0 if fell else None,
            "sway_true_deg": sway.tolist(), "sway_estimated_deg": (sway + 0.01).tolist(),
            "platform_deg": plate.tolist(), "status": "ok", "error": None, "wall_time_s": 0.0}
