"""The Eurobench COMTEST bench on the simulated platform: every trial of the protocol (PRTS, raised
cosine, sinusoid) for the shipped stabiliser and the paper's baselines, scored exactly as hardware
and human trials are (``coman_drake._internal.comtest``), beside the linearised loop's prediction
(``coman_drake.analysis.sway_response``). DESIGN.md §9; the facts: comtest_facts.md.

A trial is the exp4 scenario with the platform still but for one axis, which plays the stimulus
(``robot.platform``: the plate follows it 40 ms late, as the benchmark's does), and the body sway
logged at 100 Hz (``analysis.log_sway``). Trials run on Dask through the sweep machinery
(``runs.sweep.ExecuteRuns``: one Parquet row per trial under ``OUT/runs/``, resumable), each row
carrying the sway it measured; the scores are computed from the rows, so a finished bench is
re-scored without simulating.
"""

import dataclasses
import math
import time
import traceback

import numpy as np
import yaml

from coman_drake._internal import comtest
from coman_drake.analysis.sway_response import PredictPrtsBins, SwayStateSpace
from coman_drake.robot.model import ROBOT_MODELS
from coman_drake.runs.experiments import (
    ApplyBaseline,
    PaperOnly,
    RunExperiment,
    WithController,
    WithRobot,
)
from coman_drake.runs.sweep import ExecuteRuns, LoadSweepResults, RunId, SweepRun, _Versions
from coman_drake.scenario import LoadScenario

#: The protocols, and the platform profile each plays.
PROTOCOLS = {"prts": "prts", "raised_cosine": "raised_cosine", "sinusoid": "comtest_sinusoid"}
#: The tilt axes: about y (the protocol's) and about x (ours); index in [about x, about y].
AXES = {"pitch": 1, "roll": 0}
#: The configurations: the stabiliser as shipped, and the paper's baselines (run as there).
CONFIGURATIONS = {"stabilised": None, "no_adaptation": "no_adaptation",
                  "no_stabilizer": "no_stabilizer"}
#: The amplitudes of the protocol, deg peak to peak (comtest_facts.md): all six for the PRTS,
#: three of them for the transient protocols.
PRTS_AMPLITUDES_PP_DEG = (0.5, 1.0, 2.0, 4.0, 8.0, 16.0)
TRANSIENT_AMPLITUDES_PP_DEG = (1.0, 4.0, 16.0)
#: The speeds the benchmark leaves open, chosen once before any trial ran (decision record
#: "COMTEST speeds"): the raised cosine rises in 2 s; the sinusoid is at 0.2 Hz.
RAISED_COSINE_SPEED_RAD_S = math.pi / 2.0
SINUSOID_SPEED_RAD_S = 2.0 * math.pi * 0.2
SPEEDS_RAD_S = {"prts": None, "raised_cosine": RAISED_COSINE_SPEED_RAD_S,
                "sinusoid": SINUSOID_SPEED_RAD_S}
#: The human reference's amplitude: the human-likeness score is computed for these trials only.
HUMAN_AMPLITUDE_PP_DEG = 1.0
#: Simulated beyond the stimulus's last sample, s (the plate's 40 ms delay and a margin).
_TAIL_S = 0.06


@dataclasses.dataclass
class BenchConfig:
    """Which trials the bench runs.

    Attributes:
        protocols: names of ``PROTOCOLS``.
        axes: names of ``AXES``.
        amplitudes_pp_deg: peak-to-peak amplitudes, deg, for every protocol; None: the
            protocol's defaults (``PRTS_AMPLITUDES_PP_DEG``, ``TRANSIENT_AMPLITUDES_PP_DEG``).
        configurations: names of ``CONFIGURATIONS``.
        sensing: the sensing preset of every trial (``ideal`` or ``coman``).
        sensing_seed: the seed of the sensing noise.
        paper_only: the paper's controller alone (no extension) in every configuration.
        controller: the stabiliser of the ``stabilised`` configuration (``controller.kind``;
            None: the paper's, as shipped); the baselines are the paper's.
        robot: the robot model of every trial (``robot.model``; None: the shipped lower body).
    """

    protocols: list = dataclasses.field(default_factory=lambda: list(PROTOCOLS))
    axes: list = dataclasses.field(default_factory=lambda: list(AXES))
    amplitudes_pp_deg: list = None
    configurations: list = dataclasses.field(default_factory=lambda: list(CONFIGURATIONS))
    sensing: str = "ideal"
    sensing_seed: int = 0
    paper_only: bool = False
    controller: str = None
    robot: str = None

    def validate(self) -> "BenchConfig":
        """Checks every field; a ValueError names the field and what it accepts."""
        for field, accepted in (("protocols", PROTOCOLS), ("axes", AXES),
                                ("configurations", CONFIGURATIONS)):
            values = getattr(self, field)
            bad = [v for v in values if v not in accepted]
            if not values or bad or len(set(values)) != len(values):
                raise ValueError(f"{field} = {values!r}: accepted distinct names of "
                                 f"{list(accepted)}, at least one")
        if self.amplitudes_pp_deg is not None:
            amps = list(self.amplitudes_pp_deg)
            if not amps or any(isinstance(a, bool) or not isinstance(a, (int, float))
                               or not 0 < a <= 30 for a in amps):
                raise ValueError(f"amplitudes_pp_deg = {amps!r}: accepted numbers in (0, 30] deg")
        if self.paper_only and self.controller not in (None, "paper"):
            raise ValueError(f"controller = {self.controller!r} with paper_only: paper_only is "
                             "the paper's stabiliser alone; give one or the other")
        if self.robot is not None and self.robot not in ROBOT_MODELS:
            raise ValueError(f"robot = {self.robot!r}: accepted {' | '.join(ROBOT_MODELS)}")
        if self.sensing not in ("ideal", "coman"):
            raise ValueError(f"sensing = {self.sensing!r}: accepted 'ideal' or 'coman'")
        return self

    def Amplitudes(self, protocol: str) -> list:
        """The amplitudes (deg p-p) of ``protocol``'s trials."""
        if self.amplitudes_pp_deg is not None:
            return [float(a) for a in self.amplitudes_pp_deg]
        return list(PRTS_AMPLITUDES_PP_DEG if protocol == "prts" else TRANSIENT_AMPLITUDES_PP_DEG)


def Stimulus(protocol: str, amplitude_pp_deg: float) -> np.ndarray:
    """The benchmark's stimulus of a trial, deg at 100 Hz (the bench's speeds)."""
    if protocol == "prts":
        return comtest.PrtsStimulus(amplitude_pp_deg)
    if protocol == "raised_cosine":
        return comtest.RaisedCosineStimulus(amplitude_pp_deg, RAISED_COSINE_SPEED_RAD_S)
    if protocol == "sinusoid":
        return comtest.SinusoidStimulus(amplitude_pp_deg, SINUSOID_SPEED_RAD_S)
    raise ValueError(f"protocol = {protocol!r}: accepted {list(PROTOCOLS)}")


def MinSamples(protocol: str) -> int:
    """The fewest 100 Hz samples a recording of ``protocol`` needs for its analysis: the PRTS
    windows (6,193), the raised cosine's rise and hold, the sinusoid's 60 s.
    """
    if protocol == "prts":
        return comtest.PRTS_MIN_SAMPLES
    if protocol == "raised_cosine":
        return comtest.RaisedCosineSegments(RAISED_COSINE_SPEED_RAD_S)["hold"][1]
    if protocol == "sinusoid":
        return comtest.SinusoidSegments()["sinusoid"][1]
    raise ValueError(f"protocol = {protocol!r}: accepted {list(PROTOCOLS)}")


def TrialScenario(protocol: str, axis: str, amplitude_pp_deg: float, sensing: str = "ideal",
                  sensing_seed: int = 0, still: bool = False):
    """The scenario of one trial: exp4 (standing, the shipped controller) with the platform
    still but for ``axis``, which plays the stimulus; the sway logged at 100 Hz; the run as
    long as the stimulus (plus the plate's delay). ``still``: the platform held flat (the
    operating point of the linearisation).
    """
    if protocol not in PROTOCOLS:
        raise ValueError(f"protocol = {protocol!r}: accepted {list(PROTOCOLS)}")
    if axis not in AXES:
        raise ValueError(f"axis = {axis!r}: accepted {list(AXES)}")
    samples = len(Stimulus(protocol, amplitude_pp_deg))
    motion = {"type": PROTOCOLS[protocol], "amplitude_pp_deg": float(amplitude_pp_deg)}
    if SPEEDS_RAD_S[protocol] is not None:
        motion["speed_rad_s"] = SPEEDS_RAD_S[protocol]
    other = "roll" if axis == "pitch" else "pitch"
    data = {"base": "exp4", "name": f"comtest-{protocol}-{axis}-{amplitude_pp_deg:g}deg",
            "description": f"COMTEST {protocol} about {axis}, {amplitude_pp_deg:g} deg p-p",
            "duration_s": round(samples / comtest.SAMPLE_RATE_HZ + _TAIL_S, 6),
            "platform": {axis: {"type": "constant"} if still else motion,
                         other: {"type": "constant"}},
            "analysis": {"log_sway": True},
            "sensing": {"preset": sensing, "seed": int(sensing_seed)}}
    return LoadScenario(yaml.safe_dump(data, sort_keys=False))


def _Configured(scenario, configuration: str, paper_only: bool, controller: str = None):
    if controller is not None:
        scenario = WithController(scenario, controller)
    if paper_only:
        scenario = PaperOnly(scenario)
    baseline = CONFIGURATIONS[configuration]
    return scenario if baseline is None else ApplyBaseline(scenario, baseline)


def BenchRuns(config: BenchConfig) -> list:
    """Every trial of ``config`` as a :class:`~coman_drake.runs.sweep.SweepRun` (its values:
    protocol, axis, amplitude_pp_deg, configuration), each scenario validated.
    """
    config.validate()
    runs = []
    for protocol in config.protocols:
        for axis in config.axes:
            for amplitude in config.Amplitudes(protocol):
                base = TrialScenario(protocol, axis, amplitude, config.sensing,
                                     config.sensing_seed)
                if config.robot is not None:
                    base = WithRobot(base, config.robot)
                for configuration in config.configurations:
                    scenario = _Configured(base, configuration, config.paper_only,
                                           config.controller)
                    baseline = CONFIGURATIONS[configuration]
                    values = {"protocol": protocol, "axis": axis, "amplitude_pp_deg": amplitude,
                              "configuration": configuration}
                    runs.append(SweepRun(RunId(scenario, baseline, config.sensing_seed), values,
                                         config.sensing_seed, baseline, scenario))
    return runs


def ExecuteTrial(run: SweepRun) -> dict:
    """Runs one trial in this process; returns its row (never raises): the sweep row's columns
    (``runs.sweep.ExecuteRun``) plus the sway about the trial's axis at 100 Hz, true
    (``sway_true_deg``) and as the robot's sensors estimate it (``sway_estimated_deg``), the
    plate's true angle (``platform_deg``), and ``sensing``.
    """
    row = {"run_id": run.run_id, **run.values, "seed": run.seed, "baseline": run.baseline,
           "sensing": run.scenario.sensing.preset}
    t0 = time.perf_counter()
    try:
        metrics, log = RunExperiment(run.scenario)
        row.update({k: v for k, v in metrics.items() if k not in row})
        k = AXES[run.values["axis"]]
        for key, name in (("sway_true_deg", "sway_true_deg"),
                          ("sway_estimated_deg", "sway_estimated_deg"),
                          ("sway_platform_deg", "platform_deg")):
            row[name] = [float(v) for v in log[key][:, k]]
        row.update(status="ok", error=None)
    except Exception as e:  # a failing trial is a row, never the end of the bench
        row.update(status="error", error=traceback.format_exception_only(type(e), e)[-1].strip())
    row["wall_time_s"] = time.perf_counter() - t0
    row.update(_Versions())
    return row


def _Fitted(stimulus, response):
    """The response cut or zero-padded to the stimulus's length (a recording may stop early or
    run on; the stimulus is 0 after its end).
    """
    response = np.asarray(response, dtype=float).reshape(-1)
    if response.size >= stimulus.size:
        return stimulus, response[:stimulus.size]
    return stimulus[:response.size], response


def ScoreResponse(protocol: str, amplitude_pp_deg: float, sway_deg, axis: str = "pitch") -> dict:
    """Scores one recorded sway (deg, 100 Hz, aligned with the stimulus's samples) against the
    protocol's stimulus: the function that scores simulated, hardware and human trials alike.

    Returns:
        For ``prts``: ``frequencies_hz``, ``frf_real``, ``frf_imag``, ``gain``, ``phase_deg``,
        ``coherence``, ``gain_bound``, ``phase_bound_deg`` (lists of 11) and ``human_likeness``
        (a number for a 1° p-p trial about pitch, the reference's; None otherwise). For
        ``raised_cosine`` and ``sinusoid``: their indicators (``comtest``).

    Raises:
        ValueError: a recording too short for the protocol's analysis (named with the need).
    """
    stimulus, response = _Fitted(Stimulus(protocol, amplitude_pp_deg), sway_deg)
    if response.size < MinSamples(protocol):
        raise ValueError(f"{protocol} scoring: {response.size} samples, fewer than the "
                         f"{MinSamples(protocol)} its analysis needs (100 Hz)")
    if protocol == "prts":
        score = comtest.ScorePrts(stimulus, response)
        human = (float(comtest.HumanLikeness(score)) if axis == "pitch"
                 and math.isclose(amplitude_pp_deg, HUMAN_AMPLITUDE_PP_DEG) else None)
        out = {k: [float(v) for v in getattr(score, k)] for k in (
            "frequencies_hz", "frf_real", "frf_imag", "gain", "phase_deg", "coherence",
            "gain_bound", "phase_bound_deg")}
        out["human_likeness"] = human
        return out
    if protocol == "raised_cosine":
        result = comtest.RaisedCosineIndicators(stimulus, response, RAISED_COSINE_SPEED_RAD_S)
    else:
        result = comtest.SinusoidIndicators(stimulus, response)
    return {k: (float(v) if isinstance(v, (int, float, np.floating)) else v)
            for k, v in dataclasses.asdict(result).items()}


def Predictions(axes, configurations, paper_only: bool = False, progress=None,
                controller: str = None, robot: str = None) -> dict:
    """The linearised loop's PRTS FRF per (axis, configuration) (``PredictPrtsBins``), about the
    trial scenario's quiet standing with ideal sensing (as every linearisation).
    """
    out = {}
    for configuration in configurations:
        trial = TrialScenario("prts", "pitch", 1.0, still=True)
        if robot is not None:
            trial = WithRobot(trial, robot)
        scenario = _Configured(trial, configuration, paper_only, controller)
        scenario.duration_s = 1.0
        model = SwayStateSpace(scenario)
        for axis in axes:
            if progress:
                progress(f"comtest: linearised prediction, {configuration}, {axis}")
            out[(axis, configuration)] = PredictPrtsBins(model, axis)
    return out


def ScoreTrial(row: dict, predictions: dict = None) -> dict:
    """One record of ``comtest.json`` from a trial's row: the trial (protocol, axis,
    amplitude_pp_deg, controller, baseline, configuration, sensing, fell, fall_time_s), and,
    unless it fell, its score (:func:`ScoreResponse` of the true sway; the estimated sway's
    score under ``estimated``; the plate's own under ``plate``) and, for the PRTS, the
    linearisation's ``predicted_gain``, ``predicted_phase_deg`` and ``predicted_coherence``
    (what the bin coherence of that noiseless linear loop is).
    """
    record = {k: row.get(k) for k in ("run_id", "protocol", "axis", "amplitude_pp_deg",
                                      "controller", "baseline", "configuration", "sensing",
                                      "fell", "fall_time_s")}
    record["fell"] = bool(row.get("fell")) or bool(row.get("diverged"))
    if row.get("status") != "ok" or record["fell"]:
        record["scored"] = False
        record["note"] = ("fell: not scored" if row.get("status") == "ok"
                          else f"error: {row.get('error')}")
        return record
    protocol, amplitude, axis = row["protocol"], row["amplitude_pp_deg"], row["axis"]
    record.update(ScoreResponse(protocol, amplitude, row["sway_true_deg"], axis))
    record["scored"] = True
    keys = ("gain", "phase_deg", "coherence") if protocol == "prts" else None
    for name, series in (("estimated", "sway_estimated_deg"), ("plate", "platform_deg")):
        score = ScoreResponse(protocol, amplitude, row[series], axis)
        record[name] = {k: score[k] for k in keys} if keys else score
    if protocol == "prts":
        predicted = (predictions or {}).get((axis, row.get("configuration")))
        record["predicted_gain"] = predicted["gain"] if predicted else None
        record["predicted_phase_deg"] = predicted["phase_deg"] if predicted else None
        record["predicted_coherence"] = predicted["coherence"] if predicted else None
    return record


def RunBench(out_dir, config: BenchConfig = None, workers: int = None, scheduler: str = None,
             progress=None, predict: bool = True, execute=None) -> dict:
    """Runs every unfinished trial of ``config`` on Dask (rows under ``out_dir/runs/``), then
    scores every trial there and predicts the PRTS FRF by linearisation (``predict``).

    ``execute(run) -> row`` runs one trial (default :func:`ExecuteTrial`; a module-level
    function, for the workers to import).

    Returns:
        ``total``, ``skipped``, ``done``, ``failed`` (as ``ExecuteRuns``), ``records`` (one per
        trial of ``config``, :func:`ScoreTrial`), ``predictions`` and ``wall_time_s``: this
        call's ``trials`` and ``total``, s, and ``per_trial_sum``, the trials' own wall times
        summed over every row (finished in this call or an earlier one), s.
    """
    config = (config or BenchConfig()).validate()
    runs = BenchRuns(config)
    t0 = time.perf_counter()
    summary = ExecuteRuns(runs, out_dir, "comtest", workers, scheduler, progress,
                          execute=execute or ExecuteTrial)
    t1 = time.perf_counter()
    predictions = {}
    if predict and "prts" in config.protocols:
        predictions = Predictions(config.axes, config.configurations, config.paper_only,
                                  progress, config.controller, config.robot)
    ids = {run.run_id for run in runs}
    rows = [r for r in LoadSweepResults(out_dir).to_pylist() if r["run_id"] in ids]
    order = {run.run_id: i for i, run in enumerate(runs)}
    rows.sort(key=lambda r: order[r["run_id"]])
    summary["records"] = [ScoreTrial(row, predictions) for row in rows]
    summary["predictions"] = predictions
    summary["wall_time_s"] = {"trials": t1 - t0, "total": time.perf_counter() - t0,
                              "per_trial_sum": float(sum(r.get("wall_time_s") or 0.0
                                                         for r in rows))}
    return summary


__all__ = ["AXES", "BenchConfig", "BenchRuns", "CONFIGURATIONS", "ExecuteTrial",
           "HUMAN_AMPLITUDE_PP_DEG", "MinSamples", "PROTOCOLS", "PRTS_AMPLITUDES_PP_DEG", "Predictions",
           "RAISED_COSINE_SPEED_RAD_S", "RunBench", "SINUSOID_SPEED_RAD_S", "ScoreResponse",
           "ScoreTrial", "Stimulus", "TRANSIENT_AMPLITUDES_PP_DEG", "TrialScenario"]
