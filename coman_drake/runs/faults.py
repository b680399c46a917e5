"""The fault-injection suite (``coman-drake faults``): exp4 (and a walking run) under each
sensor-fault class at graded severity, stabilised beside a paper baseline, on the sweep engine.

Each class is a list of severities, mildest first, and a function turning one severity into the
scenario's ``sensing.faults`` (:class:`~coman_drake.robot.sensor_faults.SensorFault`). Every run
is a :class:`~coman_drake.runs.sweep.SweepRun` (its id a hash of the effective scenario), run by
:func:`~coman_drake.runs.sweep.ExecuteRuns` on Dask with one Parquet row per run, so the suite
resumes like a sweep (``faults.json``, ``faults.md``; the CLI adds ``faults.png``).
:func:`FaultTable` reads the rows back: per run the fault, its severity,
fell / diverged, torso tilt max, estimate error max and non-finite command ticks; per class and
configuration the most severe level survived.

Severities (units in :data:`FAULT_CLASSES`): F/T dropout bursts of 5-200 ms on one foot and on
both, NaN bursts of the IMU and the encoders, stuck F/T and IMU, F_z spikes of ±250-1000 N for
2 ms, F_z saturation down to 20 N, IMU bias 0.5-3° and noise 0.1-1°, 1-10 ticks of delay on
the F/T sensors and on the IMU, encoder noise. The faults start at :data:`FAULT_START_S` (the
platform already moving); the ones without a window last to the end.
"""

import dataclasses
import json
import math
from pathlib import Path

from coman_drake.controllers import CheckController
from coman_drake.robot.sensor_faults import SensorFault
from coman_drake.runs.experiments import (
    ApplyBaseline,
    LoadExperiment,
    PaperOnly,
    WithController,
    WithRobot,
)
from coman_drake.runs.sweep import ExecuteRuns, LoadSweepResults, RunId, SweepRun

#: When the faults start (s): the platform of exp4 is moving (faded in over 2 s).
FAULT_START_S = 6.0
#: The suite's run length (s) for exp4 and for the walking run.
SUITE_DURATION_S = {"exp4": 15.0, "exp5": 16.0}
#: The baseline run beside every stabilised run: the paper's naive estimator, X∩Y∩F switched
#: off (exp4's other baseline, no adaptation, falls without any fault: docs, experiments/exp4).
SUITE_BASELINE = "no_contact_logic"
_DEG = math.pi / 180.0


def _window(channel, kind, value, duration_s=0.0):
    return SensorFault(channel, kind, list(value) if isinstance(value, (list, tuple))
                       else [value], FAULT_START_S, duration_s)


def _fz(value):
    return [0.0, 0.0, value, 0.0, 0.0, 0.0]


#: name → (unit of the severity, severities mildest first, severity → faults). For
#: ``fz_saturation`` a lower range is more severe.
FAULT_CLASSES = {
    "ft_dropout_one_foot": ("ms", [5, 20, 50, 100, 200],
                            lambda v: [_window("ft_l", "dropout", 0.0, v / 1000.0)]),
    "ft_dropout_both_feet": ("ms", [5, 20, 50, 100, 200],
                             lambda v: [_window(s, "dropout", 0.0, v / 1000.0)
                                        for s in ("ft_l", "ft_r")]),
    "imu_nan_burst": ("ms", [5, 20, 50, 200],
                      lambda v: [_window(c, "dropout", 0.0, v / 1000.0)
                                 for c in ("imu_rpy", "imu_rate")]),
    "encoder_nan_burst": ("ms", [5, 20, 50, 200],
                          lambda v: [_window("encoders", "dropout", 0.0, v / 1000.0)]),
    "ft_stuck": ("s", [0.1, 0.5, 2.0], lambda v: [_window("ft_l", "stuck", 0.0, v)]),
    "imu_stuck": ("s", [0.1, 0.5, 2.0], lambda v: [_window("imu_rpy", "stuck", 0.0, v)]),
    "fz_spike_up": ("N", [250, 500, 1000], lambda v: [_window("ft_l", "spike", _fz(v), 0.002)]),
    "fz_spike_down": ("N", [250, 500, 1000],
                      lambda v: [_window("ft_l", "spike", _fz(-v), 0.002)]),
    "fz_saturation": ("N", [150, 100, 60, 40, 20],
                      lambda v: [_window(s, "saturation", _fz(v)) for s in ("ft_l", "ft_r")]),
    "imu_bias": ("deg", [0.5, 1.0, 2.0, 3.0],
                 lambda v: [_window("imu_rpy", "bias", [v * _DEG, v * _DEG, 0.0])]),
    "imu_noise": ("deg", [0.1, 0.3, 1.0],
                  lambda v: [_window("imu_rpy", "noise", [v * _DEG, v * _DEG, 0.0])]),
    "ft_delay": ("ticks", [1, 2, 5, 10],
                 lambda v: [_window(s, "delay", v) for s in ("ft_l", "ft_r")]),
    "imu_delay": ("ticks", [1, 2, 5, 10],
                  lambda v: [_window(c, "delay", v) for c in ("imu_rpy", "imu_rate")]),
    "encoder_noise": ("rad", [0.0005, 0.002, 0.005],
                      lambda v: [_window("encoders", "noise", [v] * 12 + [0.0] * 12)]),
}


@dataclasses.dataclass
class SuiteConfig:
    """Which runs the suite makes.

    Attributes:
        experiments: the bases (``exp4``; ``exp5`` for the walking run).
        classes: fault class names (default: all of :data:`FAULT_CLASSES`).
        baseline: the paper baseline beside each run (None: stabilised only).
        walking_stride: the walking run takes every ``walking_stride``-th severity of a class
            (it costs about twice a standing run).
        duration_s: run length per experiment (s); a fault's start must fall inside it.
        fault_start_s: when the faults start (s).
        seed: ``sensing.seed`` of every run.
        paper_only: every run with the paper's controller alone (no extension).
        controller: every run with this stabiliser (``controller.kind``); None: the
            experiments' own.
        robot: every run on this robot model (``robot.model``); None: the experiments' own.
    """

    experiments: list = dataclasses.field(default_factory=lambda: ["exp4", "exp5"])
    classes: list = dataclasses.field(default_factory=lambda: list(FAULT_CLASSES))
    baseline: str = SUITE_BASELINE
    walking_stride: int = 2
    duration_s: dict = dataclasses.field(default_factory=lambda: dict(SUITE_DURATION_S))
    fault_start_s: float = FAULT_START_S
    seed: int = 0
    paper_only: bool = False
    controller: str = None
    robot: str = None


def SuiteRuns(config: SuiteConfig = None) -> list:
    """Every run of the suite (validated scenarios; a bad class or experiment is refused)."""
    config = SuiteConfig() if config is None else config
    unknown = [c for c in config.classes if c not in FAULT_CLASSES]
    if unknown:
        raise ValueError(f"faults: unknown fault classes {unknown} (accepted: "
                         f"{list(FAULT_CLASSES)})")
    runs = []
    for experiment in config.experiments:
        base = LoadExperiment(experiment)
        if config.controller is not None:
            base = WithController(base, config.controller)
        if config.paper_only:
            base = PaperOnly(base)
        if config.robot is not None:
            base = WithRobot(base, config.robot)
        try:
            CheckController(base)  # the kind imports, its params validate, it walks if need be
        except ValueError as e:
            raise ValueError(f"faults: {experiment}: {e}; leave it out of --experiments")
        base.duration_s = config.duration_s.get(experiment, base.duration_s)
        if not 0.0 <= config.fault_start_s < base.duration_s:
            raise ValueError(f"faults: fault_start_s = {config.fault_start_s} must lie in "
                             f"[0, {base.duration_s}) s, the {experiment} run")
        walking = base.walking.enabled
        for name in config.classes:
            unit, severities, make = FAULT_CLASSES[name]
            if walking:
                severities = severities[::config.walking_stride]
            for severity in severities:
                scenario = dataclasses.replace(base)
                faults = make(severity)
                for fault in faults:
                    fault.start_s = config.fault_start_s
                scenario.sensing = dataclasses.replace(base.sensing, faults=faults,
                                                       seed=config.seed)
                scenario.name = f"{experiment}-{name}-{severity}"
                scenario.validate()
                baselines = [None] if walking or config.baseline is None \
                    else [None, config.baseline]
                for baseline in baselines:
                    sc = scenario if baseline is None else ApplyBaseline(scenario, baseline)
                    values = {"experiment": experiment, "fault": name, "severity": severity,
                              "severity_unit": unit}
                    runs.append(SweepRun(RunId(sc, baseline, config.seed), values, config.seed,
                                         baseline, sc))
    return runs


def RunFaultSuite(out_dir, config: SuiteConfig = None, workers: int = None,
                  scheduler: str = None, progress=None) -> dict:
    """Runs the suite (resuming what is under ``out_dir/runs/``), then writes its table;
    returns the run summary with the table under ``"table"``.
    """
    runs = SuiteRuns(config)
    summary = ExecuteRuns(runs, out_dir, "faults", workers, scheduler, progress)
    summary["table"] = WriteFaultTable(out_dir)
    return summary


#: The table's columns, from each row's metrics.
TABLE_COLUMNS = ("experiment", "fault", "severity", "severity_unit", "baseline", "fell",
                 "diverged", "fall_reason", "torso_tilt_max_deg", "estimate_error_max_deg",
                 "nonfinite_command_ticks", "status", "error")


def _Survived(row) -> bool:
    return row.get("status") == "ok" and not row.get("fell") and not row.get("diverged")


def FaultTable(out_dir) -> dict:
    """The suite's results: ``rows`` (one per run, :data:`TABLE_COLUMNS`, sorted by experiment,
    fault, baseline, severity) and ``largest_survived`` (per experiment, fault and configuration
    the most severe level with no fall and no divergence, None if none; with ``all_survived``
    and the levels tried).
    """
    rows = []
    for row in LoadSweepResults(out_dir).to_pylist():
        if "fault" not in row:
            continue
        rows.append({k: row.get(k) for k in TABLE_COLUMNS})
    order = {name: i for i, name in enumerate(FAULT_CLASSES)}
    rows.sort(key=lambda r: (r["experiment"], order.get(r["fault"], 99), r["baseline"] or "",
                             FAULT_CLASSES[r["fault"]][1].index(r["severity"])
                             if r["fault"] in FAULT_CLASSES else 0))
    largest = {}
    for r in rows:
        key = (r["experiment"], r["fault"], r["baseline"] or "stabilised")
        entry = largest.setdefault(key, {"experiment": key[0], "fault": key[1],
                                         "configuration": key[2], "unit": r["severity_unit"],
                                         "tried": [], "survived": [], "largest_survived": None})
        entry["tried"].append(r["severity"])
        if _Survived(r):
            entry["survived"].append(r["severity"])
    for entry in largest.values():
        severities = FAULT_CLASSES[entry["fault"]][1]
        survived = sorted(entry["survived"], key=severities.index)
        entry["largest_survived"] = survived[-1] if survived else None
        entry["all_survived"] = len(survived) == len(entry["tried"])
    return {"rows": rows, "largest_survived": list(largest.values())}


def _Format(value, digits=2):
    if value is None:
        return "–"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        return f"{value:.{digits}f}"
    return str(value)


def _Level(value) -> str:
    """A severity as written in FAULT_CLASSES (Parquet stores them as floats: 5.0 → 5)."""
    return f"{value:g}" if isinstance(value, float) else str(value)


def FaultTableMarkdown(table: dict) -> str:
    """The suite's tables as Markdown: the most severe level survived per class and
    configuration, then every run.
    """
    lines = ["| experiment | fault | unit | levels | stabilised: most severe survived | "
             "baseline: most severe survived |", "|---|---|---|---|---|---|"]
    by = {(e["experiment"], e["fault"], e["configuration"]): e for e in table["largest_survived"]}
    for (experiment, fault, config), e in by.items():
        if config != "stabilised":
            continue
        base = next((v for (x, f, c), v in by.items() if x == experiment and f == fault
                     and c != "stabilised"), None)

        def cell(entry):
            if entry is None:
                return "not run"
            if entry["largest_survived"] is None:
                return "none"
            return _Level(entry["largest_survived"]) + (" (all)" if entry["all_survived"] else "")
        lines.append(f"| {experiment} | {fault} | {e['unit']} | "
                     f"{', '.join(map(_Level, e['tried']))} | {cell(e)} | {cell(base)} |")
    lines += ["", "| experiment | fault | severity | configuration | fell | diverged | "
              "torso tilt max (deg) | estimate error max (deg) | non-finite command ticks |",
              "|---|---|---|---|---|---|---|---|---|"]
    for r in table["rows"]:
        lines.append(f"| {r['experiment']} | {r['fault']} | {_Level(r['severity'])} "
                     f"{r['severity_unit']}"
                     f" | {r['baseline'] or 'stabilised'} | {_Format(r['fell'])} | "
                     f"{_Format(r['diverged'])} | {_Format(r['torso_tilt_max_deg'])} | "
                     f"{_Format(r['estimate_error_max_deg'])} | "
                     f"{_Format(r['nonfinite_command_ticks'])} |")
    return "\n".join(lines) + "\n"


def WriteFaultTable(out_dir) -> dict:
    """Writes ``faults.json`` and ``faults.md`` under ``out_dir``; returns the table (the CLI
    draws ``faults.png`` from it with ``coman_drake.plotting.PlotFaultSuite``).
    """
    out = Path(out_dir)
    table = FaultTable(out)
    (out / "faults.json").write_text(json.dumps(table, indent=1))
    (out / "faults.md").write_text(FaultTableMarkdown(table))
    return table


__all__ = ["FAULT_CLASSES", "FAULT_START_S", "FaultTable", "FaultTableMarkdown", "RunFaultSuite",
           "SUITE_BASELINE", "SUITE_DURATION_S", "SuiteConfig", "SuiteRuns", "TABLE_COLUMNS",
           "WriteFaultTable"]
