"""Sweeps: many closed-loop runs over scenario fields, on Dask, results in Parquet (DESIGN.md §8).

A sweep spec (strict YAML, :class:`SweepSpec`)::

    base: exp4                      # an experiment name or a scenario file
    duration_s: 20.0                # optional override of the base's duration
    axes:                           # dotted scenario fields (list indices allowed)
      platform.pitch.amplitude_deg: [0.0, 5.0, 10.0]          # the values
      platform.pitch.frequency_hz: {linspace: [0.05, 0.5, 4]}  # start, stop, count
      robot.actuators.ankle_kp_Nm_per_rad: {uniform: [70, 110]}  # one draw per repeat
      contact.friction_coefficient: {normal: [0.9, 0.1]}         # mean, standard deviation
    repeats: 1                      # seeds: every grid point runs this many times
    seed: 0                         # the first seed (repeat r uses seed + r)
    baselines: [no_adaptation]      # the paper's baselines run beside each point
    success: {no_fall: true, no_divergence: true}
    paper_only: false               # true: the paper's controller alone (no extension)
    robot: whole_body               # optional: every run on this robot model (--robot)

:func:`ExpandSweep` turns it into :class:`SweepRun`s — the grid of the list / ``linspace`` axes ×
the repeats, the ``uniform`` / ``normal`` axes drawn per repeat from its seed, the stabilised run
and each baseline — each with its effective scenario (validated before anything runs) and a
``run_id``, a hash of that scenario, its baseline and seed (the same in every process).
:func:`RunSweep` executes the runs on a Dask ``distributed`` cluster (a ``LocalCluster`` of worker
processes on 127.0.0.1, or an existing scheduler), each task building its own diagram in its
worker (only the scenario dataclass and the metrics cross processes), and writes one Parquet file
per finished run under ``DIR/runs/`` (``<run_id>.parquet``, written then renamed): a re-run of the
same spec skips the finished ones, so a crash, a Ctrl-C or a killed worker loses nothing finished
and duplicates nothing. A run that raises is a row with ``status: error`` and its error.
:func:`LoadSweepResults` reads the dataset back as one pyarrow Table.
"""

import dataclasses
import hashlib
import importlib.metadata
import itertools
import json
import math
import os
import re
import time
import traceback
from pathlib import Path

import numpy as np
import yaml

from coman_drake.controllers import CheckController
from coman_drake.robot.model import ROBOT_MODELS
from coman_drake.runs.experiments import (
    BASELINE_FLAGS,
    EXPERIMENTS,
    ApplyBaseline,
    LoadExperiment,
    PaperOnly,
    RunExperiment,
    WithController,
    WithRobot,
)
from coman_drake.runs.row_schema import RowColumns, RowSchema, RowTable
from coman_drake.scenario import (
    DeepMerge,
    DumpScenario,
    LoadScenario,
    Scenario,
    ScenarioError,
)

#: The shipped sweep specs.
SWEEP_DIR = Path(__file__).resolve().parent / "sweeps"
#: Axis value forms besides a plain list.
AXIS_FORMS = ("linspace", "uniform", "normal")
_TOKEN = re.compile(r"([A-Za-z_][A-Za-z0-9_]*)((?:\[\d+\])*)$")


class SweepError(ValueError):
    """A malformed or inconsistent sweep spec; the message names the field."""


@dataclasses.dataclass
class SuccessSpec:
    """When a run counts as a success (the envelope's criterion).

    Attributes:
        no_fall: the run did not fall (``metrics["fell"]`` false).
        no_divergence: the run did not diverge (``metrics["diverged"]`` false).
    """

    no_fall: bool = True
    no_divergence: bool = True

    def __call__(self, row: dict) -> bool:
        """Whether a result row is a success (an ``error`` row never is)."""
        if row.get("status") != "ok":
            return False
        return not ((self.no_fall and row.get("fell")) or
                    (self.no_divergence and row.get("diverged")))


@dataclasses.dataclass
class Axis:
    """One swept field: ``kind`` "grid" (``values``) or "uniform" / "normal" (``params``)."""

    field: str
    kind: str
    values: tuple = ()
    params: tuple = ()


@dataclasses.dataclass
class SweepSpec:
    """A parsed sweep spec (see the module docstring for the YAML form)."""

    base: str
    axes: list
    repeats: int = 1
    seed: int = 0
    baselines: list = dataclasses.field(default_factory=list)
    duration_s: float = None
    success: SuccessSpec = dataclasses.field(default_factory=SuccessSpec)
    name: str = "sweep"
    #: The spec file's folder: a relative ``base`` file is looked up there first.
    directory: str = None
    #: The spec's YAML text (written to ``DIR/sweep.yaml`` by :func:`RunSweep`).
    text: str = ""
    #: Every run with the paper's controller alone (``--paper-only``: no extension).
    paper_only: bool = False
    #: Every run with this stabiliser (``controller.kind``; ``--controller``); None: the base's.
    controller: str = None
    #: Every run on this robot model (``robot.model``; ``--robot``); None: the base's.
    robot: str = None


@dataclasses.dataclass
class SweepRun:
    """One run of a sweep: its id, swept values, seed, baseline (None: stabilised), scenario."""

    run_id: str
    values: dict
    seed: int
    baseline: str
    scenario: Scenario


def _Number(field, value, what):
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise SweepError(f"axes.{field}: {what} must be finite numbers, got {value!r}")
    return float(value)


def _GridValue(field, value):
    """One value of a grid axis: a switch, a name, a number, or a list of numbers (a per-axis
    field's whole value, e.g. ``[3.2, 3.2]``).
    """
    if isinstance(value, (bool, str)):
        return value
    if isinstance(value, list):
        if not value:
            raise SweepError(f"axes.{field}: an empty list as a value")
        return [_Number(field, v, "values in a list value") for v in value]
    return _Number(field, value, "values")


def _ParseAxis(field, value) -> Axis:
    if not isinstance(field, str) or not field:
        raise SweepError(f"axes: a field must be a dotted scenario field, got {field!r}")
    if isinstance(value, list):
        if not value:
            raise SweepError(f"axes.{field}: empty list of values")
        return Axis(field, "grid", tuple(_GridValue(field, v) for v in value))
    if isinstance(value, dict) and len(value) == 1:
        (form, args), = value.items()
        if form not in AXIS_FORMS:
            raise SweepError(f"axes.{field}: unknown form {form!r}: accepted a list of values or "
                             f"one of {list(AXIS_FORMS)}")
        if not isinstance(args, list):
            raise SweepError(f"axes.{field}.{form}: expected a list, got {args!r}")
        if form == "linspace":
            if len(args) != 3:
                raise SweepError(f"axes.{field}.linspace: expected [start, stop, count], got {args}")
            start, stop = (_Number(field, v, "linspace start and stop") for v in args[:2])
            count = args[2]
            if isinstance(count, bool) or not isinstance(count, int) or count < 1:
                raise SweepError(f"axes.{field}.linspace: count = {count!r}: accepted an integer "
                                 ">= 1")
            return Axis(field, "grid", tuple(float(v) for v in np.linspace(start, stop, count)))
        if len(args) != 2:
            raise SweepError(f"axes.{field}.{form}: expected two numbers, got {args}")
        a, b = (_Number(field, v, f"{form} parameters") for v in args)
        if form == "uniform" and not a < b:
            raise SweepError(f"axes.{field}.uniform: [{a}, {b}]: accepted low < high")
        if form == "normal" and not b > 0:
            raise SweepError(f"axes.{field}.normal: standard deviation {b}: accepted > 0")
        return Axis(field, form, params=(a, b))
    raise SweepError(f"axes.{field}: expected a list of values or a mapping with one of "
                     f"{list(AXIS_FORMS)}, got {value!r}")


def SpecData(source, _chain=()) -> dict:
    """A sweep spec's YAML data with the spec it ``extends`` merged in (``scenario.DeepMerge``,
    recursively): e.g. a held-out family is its training family with another ``seed`` and
    ``name``. A ``base`` scenario file is made absolute relative to the spec that names it.
    """
    if isinstance(source, Path) or (isinstance(source, str) and "\n" not in source
                                    and ":" not in source):
        path = Path(source).resolve()
        text = path.read_text()
    else:
        path, text = None, source
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as e:
        raise SweepError(f"malformed YAML: {' '.join(str(e).split())}") from None
    if not isinstance(data, dict):
        raise SweepError("a sweep spec is a mapping with base, axes, ...")
    folder = path.parent if path else Path.cwd()
    base = data.get("base")
    if isinstance(base, str) and base not in EXPERIMENTS and not Path(base).is_absolute() \
            and (folder / base).is_file():
        data["base"] = str((folder / base).resolve())
    extends = data.pop("extends", None)
    if extends is None:
        return data
    parent = Path(extends) if Path(str(extends)).is_absolute() else folder / str(extends)
    if not parent.is_file():
        raise SweepError(f"extends = {extends!r}: no such sweep spec (relative to "
                         f"{str(folder)!r})")
    if parent.resolve() in _chain or parent.resolve() == path:
        raise SweepError(f"extends {str(parent)!r}: a cycle of specs")
    return DeepMerge(SpecData(parent, _chain + (parent.resolve(),)), data)


def ParseSweepSpec(source) -> SweepSpec:
    """Parses a sweep spec (a path or YAML text); raises :class:`SweepError` naming the field.

    The spec is checked completely here; :func:`ExpandSweep` then checks every field path and
    every value against the scenario.
    """
    if isinstance(source, Path) or (isinstance(source, str) and "\n" not in source
                                    and ":" not in source):
        path = Path(source)
        if not path.is_file():
            raise SweepError(f"sweep spec {str(source)!r} does not exist or is not a file")
        name, directory = path.stem, str(path.resolve().parent)
    else:
        path, name, directory = None, "sweep", None
    data = SpecData(source)
    text = yaml.safe_dump(data, sort_keys=False)  # the effective spec (its extends merged in)
    known = {"base", "axes", "repeats", "seed", "baselines", "duration_s", "success", "name",
             "paper_only", "controller", "robot"}
    unknown = sorted(set(data) - known)
    if unknown:
        raise SweepError(f"unknown key(s) {unknown}: accepted {sorted(known)}")
    if "base" not in data or not isinstance(data["base"], str) or not data["base"]:
        raise SweepError("base: required, an experiment name or a scenario file")
    axes = data.get("axes")
    if not isinstance(axes, dict) or not axes:
        raise SweepError("axes: required, a mapping of dotted scenario fields to values")
    repeats = data.get("repeats", 1)
    if isinstance(repeats, bool) or not isinstance(repeats, int) or repeats < 1:
        raise SweepError(f"repeats = {repeats!r}: accepted an integer >= 1")
    seed = data.get("seed", 0)
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise SweepError(f"seed = {seed!r}: accepted an integer >= 0")
    baselines = data.get("baselines", []) or []
    if not isinstance(baselines, list) or any(b not in BASELINE_FLAGS for b in baselines):
        raise SweepError(f"baselines = {baselines!r}: accepted a list of {list(BASELINE_FLAGS)}")
    duration = data.get("duration_s")
    if duration is not None:
        duration = _Number("duration_s", duration, "duration_s") if not isinstance(
            duration, bool) else None
        if duration is None or duration <= 0:
            raise SweepError(f"duration_s = {data.get('duration_s')!r}: accepted (0, inf) s")
    success = data.get("success", {}) or {}
    if not isinstance(success, dict) or set(success) - {"no_fall", "no_divergence"} or \
            any(not isinstance(v, bool) for v in success.values()):
        raise SweepError(f"success = {success!r}: accepted {{no_fall: bool, no_divergence: bool}}")
    paper_only = data.get("paper_only", False)
    if not isinstance(paper_only, bool):
        raise SweepError(f"paper_only = {paper_only!r}: must be true or false")
    controller = data.get("controller")
    if controller is not None and (not isinstance(controller, str) or not controller):
        raise SweepError(f"controller = {controller!r}: accepted a stabiliser kind (paper, or "
                         "package.module:Class)")
    robot = data.get("robot")
    if robot is not None and robot not in ROBOT_MODELS:
        raise SweepError(f"robot = {robot!r}: accepted {' | '.join(ROBOT_MODELS)}")
    return SweepSpec(base=data["base"], axes=[_ParseAxis(f, v) for f, v in axes.items()],
                     repeats=repeats, seed=seed, baselines=list(baselines), duration_s=duration,
                     success=SuccessSpec(**success), name=str(data.get("name", name)),
                     directory=directory, text=text, paper_only=paper_only,
                     controller=controller, robot=robot)


def _BaseScenario(spec: SweepSpec) -> Scenario:
    if spec.base in EXPERIMENTS:
        scenario = LoadExperiment(spec.base)
    else:
        path = Path(spec.base)
        if not path.is_absolute() and spec.directory and (Path(spec.directory) / path).is_file():
            path = Path(spec.directory) / path
        try:
            scenario = LoadScenario(path)
        except ScenarioError as e:
            raise SweepError(f"base = {spec.base!r}: not an experiment ({sorted(EXPERIMENTS)}) "
                             f"nor a readable scenario: {e}") from None
    if spec.duration_s is not None:
        scenario.duration_s = spec.duration_s
    if spec.paper_only and spec.controller not in (None, "paper"):
        raise SweepError(f"controller = {spec.controller!r} with paper_only: paper_only is the "
                         "paper's stabiliser alone; give one or the other")
    if spec.controller is not None:
        try:
            scenario = WithController(scenario, spec.controller)
        except ValueError as e:
            raise SweepError(f"controller: {e}") from None
    if spec.paper_only:
        scenario = PaperOnly(scenario)
    if spec.robot is not None:
        scenario = WithRobot(scenario, spec.robot)
    return scenario


def _Path(field):
    """'pushes[0].force_N[1]' → ['pushes', 0, 'force_N', 1]."""
    tokens = []
    for part in field.split("."):
        m = _TOKEN.match(part)
        if not m:
            raise SweepError(f"axes.{field}: {part!r} is not a field name (with [i] indices)")
        tokens.append(m.group(1))
        tokens += [int(i) for i in re.findall(r"\[(\d+)\]", m.group(2))]
    return tokens


def _Set(data, field, value):
    """Sets ``field`` in the scenario's dict form; raises SweepError if it does not exist."""
    tokens = _Path(field)
    node = data
    if tokens[:2] == ["controller", "params"] and len(tokens) == 3:
        # The stabiliser's own parameters: any name (its dataclass checks it when the run's
        # scenario is built).
        data.setdefault("controller", {}).setdefault("params", {})[tokens[2]] = value
        return
    for depth, token in enumerate(tokens):
        where = field if depth == len(tokens) - 1 else ".".join(map(str, tokens[:depth + 1]))
        last = depth == len(tokens) - 1
        if isinstance(token, int):
            if not isinstance(node, list) or token >= len(node):
                size = len(node) if isinstance(node, list) else "not a list"
                raise SweepError(f"axes.{field}: index {token} out of range ({where}: {size})")
        elif not isinstance(node, dict) or token not in node:
            raise SweepError(f"axes.{field}: no field {token!r} in the base scenario"
                             + (f" (accepted: {sorted(node)})" if isinstance(node, dict) else ""))
        if last:
            old = node[token]
            if isinstance(old, (dict, list)):
                raise SweepError(f"axes.{field}: a section or a list, not a value: index it")
            node[token] = value
        else:
            node = node[token]


def _Draw(axis: Axis, seed: int) -> float:
    """One draw of a random axis for ``seed`` (its own stream per field, order-independent)."""
    key = int.from_bytes(hashlib.sha256(axis.field.encode()).digest()[:8], "little")
    rng = np.random.default_rng([seed, key])
    a, b = axis.params
    return float(rng.uniform(a, b) if axis.kind == "uniform" else rng.normal(a, b))


def RunId(scenario: Scenario, baseline, seed: int) -> str:
    """Stable id of a run: sha256 of its effective scenario (YAML), baseline and seed."""
    text = DumpScenario(scenario) + f"\nbaseline: {baseline}\nseed: {seed}\n"
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def ExpandSweep(spec: SweepSpec) -> list:
    """Every run of ``spec``, each scenario validated (errors name the axis and the value)."""
    base = _BaseScenario(spec)
    try:
        base.validate()
    except ScenarioError as e:
        raise SweepError(f"base {spec.base!r}" + (f" with duration_s = {spec.duration_s}"
                                                  if spec.duration_s else "") + f": {e}") from None
    base_data = yaml.safe_load(DumpScenario(base))
    for axis in spec.axes:  # every path exists before any value is tried
        _Set(json.loads(json.dumps(base_data)), axis.field, 0.0)
    grid = [a for a in spec.axes if a.kind == "grid"]
    random_axes = [a for a in spec.axes if a.kind != "grid"]
    runs = []
    for point in itertools.product(*(a.values for a in grid)):
        for r in range(spec.repeats):
            seed = spec.seed + r
            values = {a.field: v for a, v in zip(grid, point)}
            values.update({a.field: _Draw(a, seed) for a in random_axes})
            data = json.loads(json.dumps(base_data))
            for field, v in values.items():
                _Set(data, field, v)
            try:
                scenario = LoadScenario(yaml.safe_dump(data, sort_keys=False))
                CheckController(scenario)  # the kind imports, its params validate
            except (ScenarioError, ValueError) as e:
                raise SweepError(f"axes {values}: {e}") from None
            for baseline in [None] + spec.baselines:
                sc = scenario if baseline is None else ApplyBaseline(scenario, baseline)
                runs.append(SweepRun(RunId(sc, baseline, seed), values, seed, baseline, sc))
    ids = [r.run_id for r in runs]
    if len(set(ids)) != len(ids):
        raise SweepError("axes: two runs have the same effective scenario (a repeated value?)")
    return runs


def _Versions() -> dict:
    out = {}
    for package, key in (("coman-drake", "package_version"), ("drake", "drake_version")):
        try:
            out[key] = importlib.metadata.version(package)
        except importlib.metadata.PackageNotFoundError:
            out[key] = None
    return out


def ExecuteRun(run: SweepRun) -> dict:
    """Runs one sweep run in this process; returns its result row (never raises).

    Columns: ``run_id``, each swept field under its dotted name, ``seed``, ``baseline``, every
    metric under its ``metrics.json`` key, ``wall_time_s``, ``status`` ("ok" / "error"),
    ``error`` and the package and Drake versions.
    """
    row = {"run_id": run.run_id, **run.values, "seed": run.seed, "baseline": run.baseline}
    t0 = time.perf_counter()
    try:
        metrics, _ = RunExperiment(run.scenario)
        row.update({k: v for k, v in metrics.items() if k not in row})
        row.update(status="ok", error=None)
    except Exception as e:  # a failing run is a row, never the end of the sweep
        last = traceback.format_exception_only(type(e), e)[-1].strip()
        row.update(status="error", error=last)
    row["wall_time_s"] = time.perf_counter() - t0
    row.update(_Versions())
    return row


def WriteRow(runs_dir: Path, row: dict, schema=None) -> Path:
    """Writes one result row as ``runs_dir/<run_id>.parquet`` (to a temporary name, renamed),
    with ``schema`` (``runs.row_schema.RowSchema`` of the folder's runs, so that every file of
    the folder has the same one; None: the row's own swept values, typed from it).
    """
    import pyarrow.parquet as pq

    if schema is None:
        declared = RowColumns()
        schema = RowSchema([SweepRun(row["run_id"], {k: v for k, v in row.items()
                                                    if k not in declared}, 0, None, None)])
    runs_dir.mkdir(parents=True, exist_ok=True)
    final = runs_dir / f"{row['run_id']}.parquet"
    tmp = runs_dir / f".{row['run_id']}.{os.getpid()}.tmp"
    pq.write_table(RowTable(row, schema), tmp)
    os.replace(tmp, final)
    return final


def FinishedRunIds(out_dir) -> set:
    """The run ids already written under ``out_dir/runs/`` whose run completed (``status``
    "ok": it ran to its end or to a fall or divergence). A row with ``status`` "error" (the run
    raised: a broken environment, a killed worker) is not finished, and a resumed sweep runs it
    again, overwriting the row.
    """
    import pyarrow.parquet as pq

    runs_dir = Path(out_dir) / "runs"
    if not runs_dir.is_dir():
        return set()
    return {p.stem for p in runs_dir.glob("*.parquet")
            if pq.read_table(p, columns=["status"]).column("status")[0].as_py() != "error"}


def LoadSweepResults(out_dir):
    """The rows under ``out_dir/runs/`` as one pyarrow Table.

    Columns are unified over the files (null where a run has no such metric).
    """
    import pyarrow as pa
    import pyarrow.parquet as pq

    files = sorted((Path(out_dir) / "runs").glob("*.parquet"))
    if not files:
        raise FileNotFoundError(f"{out_dir}: no finished runs under runs/")
    tables = [pq.read_table(f) for f in files]
    # A metric written as JSON text in one row (a nested list, _Cell) and as a flat list in
    # another (e.g. [None, None] from a run that fell) is JSON text in every row.
    text = {name for t in tables for name, kind in zip(t.column_names, t.schema.types)
            if pa.types.is_string(kind)}
    for k, t in enumerate(tables):
        for name in text & set(t.column_names):
            i = t.column_names.index(name)
            if not pa.types.is_string(t.schema.types[i]):
                values = [None if v is None else json.dumps(v) for v in t.column(i).to_pylist()]
                tables[k] = t = t.set_column(i, name, pa.array(values, pa.string()))
    return pa.concat_tables(tables, promote_options="permissive")


def RunSweep(spec: SweepSpec, out_dir, workers: int = None, scheduler: str = None,
             progress=None) -> dict:
    """Runs every unfinished run of ``spec`` on Dask and writes the rows under ``out_dir/runs/``.

    Args:
        spec: the parsed spec.
        out_dir: output directory (``runs/`` and ``sweep.yaml`` are written there).
        workers: worker processes of the local cluster (default: the CPU count).
        scheduler: address of an existing Dask scheduler (then ``workers`` is ignored).
        progress: ``progress(msg)`` for done / total, failures and ETA.

    Returns:
        ``total``, ``skipped`` (finished before), ``done``, ``failed`` (error rows written now).
    """
    runs = ExpandSweep(spec)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    if spec.text:
        # The effective spec beside its rows (envelope and walking read it; its base absolute).
        text = spec.text
        if spec.paper_only and not re.search(r"(?m)^paper_only:", text):
            text += "\npaper_only: true\n"
        if spec.controller and not re.search(r"(?m)^controller:", text):
            text += f"\ncontroller: {spec.controller!r}\n"
        if spec.robot and not re.search(r"(?m)^robot:", text):
            text += f"\nrobot: {spec.robot}\n"
        (out / "sweep.yaml").write_text(text)
    return ExecuteRuns(runs, out, spec.name, workers, scheduler, progress)


def ExecuteRuns(runs, out_dir, name: str = "sweep", workers: int = None, scheduler: str = None,
                progress=None, execute=None) -> dict:
    """Runs every run of ``runs`` (:class:`SweepRun`) not yet under ``out_dir/runs/`` on Dask
    and writes one row per run as it finishes (the engine of :func:`RunSweep`, also used by the
    fault suite, ``coman_drake.runs.faults``, and the COMTEST bench, ``coman_drake.bench``).

    ``execute(run) -> row`` runs one (default :func:`ExecuteRun`; a module-level function, so
    that Dask workers can import it; it must never raise).

    Returns:
        ``total``, ``skipped`` (finished before), ``done``, ``failed`` (error rows written now).
    """
    from distributed import Client, LocalCluster, as_completed

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    finished = FinishedRunIds(out)
    todo = [r for r in runs if r.run_id not in finished]
    schema = RowSchema(runs)  # one schema for every row file of the folder
    summary = {"total": len(runs), "skipped": len(runs) - len(todo), "done": 0, "failed": 0}
    if not todo:
        return summary
    cluster = None
    if scheduler is None:
        n = workers or os.cpu_count() or 1
        cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                               host="127.0.0.1", dashboard_address=None)
        client = Client(cluster)
    else:
        client = Client(scheduler)
    t0 = time.perf_counter()
    try:
        futures = [client.submit(execute or ExecuteRun, run, key=f"run-{run.run_id}", pure=False)
                   for run in todo]
        by_key = {f.key: run for f, run in zip(futures, todo)}
        for future in as_completed(futures):
            run = by_key[future.key]
            try:
                row = future.result()
            except Exception as e:  # the task itself failed (e.g. its worker died for good)
                row = {"run_id": run.run_id, **run.values, "seed": run.seed,
                       "baseline": run.baseline, "status": "error",
                       "error": f"{type(e).__name__}: {e}", "wall_time_s": None,
                       **_Versions()}
            WriteRow(out / "runs", row, schema)
            summary["done"] += 1
            summary["failed"] += row["status"] != "ok"
            if progress:
                elapsed = time.perf_counter() - t0
                left = len(todo) - summary["done"]
                eta = elapsed / summary["done"] * left
                progress(f"{name}: {summary['done'] + summary['skipped']} / {len(runs)} runs"
                         f" ({summary['failed']} failed), ETA {eta:5.0f} s")
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    return summary


__all__ = ["Axis", "ExecuteRun", "ExecuteRuns", "ExpandSweep", "FinishedRunIds", "LoadSweepResults",
           "ParseSweepSpec", "RunId", "RunSweep", "SWEEP_DIR", "SuccessSpec", "SweepError",
           "SweepRun", "SweepSpec", "WriteRow"]
