"""What every ``coman-drake`` command shares: loading scenarios, the output directory, strict
JSON, one-line errors and the arguments several commands take.
"""

import json
import os
import sys
from pathlib import Path

import numpy as np

from coman_drake.controllers import ResolveKind
from coman_drake.robot.model import ROBOT_MODELS
from coman_drake.runs.experiments import WithRobot
from coman_drake.runs.metrics import StrictJson
from coman_drake.scenario import LoadScenario, Scenario, ScenarioError


def _progress(msg):
    print(msg, file=sys.stderr, flush=True)


def _json_default(o):
    if isinstance(o, (np.floating, np.integer)):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, np.bool_):
        return bool(o)
    raise TypeError(type(o))


def _WriteJson(path: Path, value):
    """Writes ``value`` as strict JSON (no NaN or Infinity: ``StrictJson`` makes them null)."""
    path.write_text(json.dumps(StrictJson(value), indent=2, default=_json_default,
                               allow_nan=False))


def _load_file(path: str, what: str):
    """Loads and validates the scenario file ``path``; errors name ``what`` (the argument)."""
    if not Path(path).is_file():
        raise ScenarioError(f"{what} {path!r}: no such scenario file (missing or not a file)")
    try:
        return LoadScenario(Path(path))  # a Path: never read as YAML text
    except ScenarioError as e:
        raise ScenarioError(f"{what} {path!r}: {e}") from None


def _load_scenario(args):
    """The ``--scenario`` file, validated, or the default :class:`Scenario`; on ``--robot``'s
    model where given.
    """
    path = getattr(args, "scenario", None)
    scenario = Scenario() if path is None else _load_file(path, "--scenario")
    return _WithRobotArgument(scenario, args)


def _AddRobotArgument(p):
    """``--robot MODEL``: the robot model simulated (``robot.model``)."""
    p.add_argument("--robot", choices=ROBOT_MODELS,
                   help="the robot model: lower_body (legs, pelvis, waist modules; 15.95 kg) or "
                   "whole_body (with the torso, arms and hands; 31.45 kg, its own calibrated "
                   "servo gains); the controller's m, l, I are the model's (default: the "
                   "scenario's robot.model)")


def _WithRobotArgument(scenario, args):
    """``scenario`` on ``--robot``'s model (unchanged when not given)."""
    model = getattr(args, "robot", None)
    return scenario if model is None else WithRobot(scenario, model)


def _override_duration(scenario, duration_s):
    """Sets ``scenario.duration_s`` to ``--duration`` (s, None: kept) and re-validates it.

    Raises:
        ValueError: ``--duration`` not a positive finite number, or a scenario that does not
            fit the new duration (a push or the analysis event after the run's end); the
            message names ``--duration`` and the field.
    """
    if duration_s is None:
        return scenario
    if not (np.isfinite(duration_s) and duration_s > 0.0):
        raise ValueError(f"--duration = {duration_s}: accepted range (0, inf) s")
    scenario.duration_s = duration_s
    try:
        return scenario.validate()
    except ScenarioError as e:
        raise ScenarioError(f"--duration {duration_s:g}: {e}") from None


def _prepare_out(out: str) -> Path:
    """The output directory ``--out``, resolved, created (with its parents) and writable.

    Called before any simulation, so that a bad ``--out`` costs no simulated time.

    Raises:
        ValueError: ``--out`` is empty, names an existing non-directory, cannot be created
            (e.g. a parent is a file or read-only) or is not writable; the message names
            ``--out``.
    """
    if not out:
        raise ValueError("--out '': must name a directory")
    try:
        path = Path(out).expanduser().resolve()
    except (OSError, RuntimeError) as e:
        raise ValueError(f"--out {out!r}: cannot resolve the path ({e})") from None
    if path.exists() and not path.is_dir():
        raise ValueError(f"--out {out!r}: exists and is not a directory")
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise ValueError(f"--out {out!r}: cannot create the directory "
                         f"({e.strerror or e})") from None
    if not os.access(path, os.W_OK | os.X_OK):
        raise ValueError(f"--out {out!r}: the directory is not writable")
    return path


def _one_line(error) -> str:
    """The message of ``error`` on one line (YAML errors span several)."""
    lines = [line.strip() for line in str(error).splitlines() if line.strip()]
    return "; ".join(lines) or type(error).__name__


def _existing_file(path: str, what: str) -> Path:
    if not Path(path).is_file():
        raise ValueError(f"{what} {path!r}: no such file")
    return Path(path)


def _AddPaperOnlyArgument(p):
    """``--paper-only``: the paper's controller alone (kind ``paper``, no extension)."""
    p.add_argument("--paper-only", action="store_true",
                   help="the paper's controller alone: controller.kind paper with no extension "
                   "(the metrics then list extensions: [])")


def _AddControllerArgument(p):
    """``--paper-only`` and ``--controller KIND``: which stabiliser runs."""
    _AddPaperOnlyArgument(p)
    p.add_argument("--controller", metavar="KIND",
                   help="the stabiliser (controller.kind): paper, or a stabiliser of your own by "
                   "import path package.module:Class (see the stabiliser interface); its "
                   "parameters are the scenario's controller.params (default: the scenario's)")


def _Controller(args):
    """``--controller``, checked against ``--paper-only`` and resolved (it must import) before
    anything runs; None when not given.
    """
    kind = getattr(args, "controller", None)
    if kind is None:
        return None
    if getattr(args, "paper_only", False) and kind != "paper":
        raise ValueError(f"--controller {kind} with --paper-only: --paper-only is the paper's "
                         "stabiliser alone; give one or the other")
    ResolveKind(kind, "--controller")
    return kind


def _ListRuns(runs, out: str, describe) -> set:
    """``--dry-run``: prints each run's id, whether its row is already under ``out``, and
    ``describe(run)``; returns the finished run ids.
    """
    from coman_drake.runs.sweep import FinishedRunIds

    finished = FinishedRunIds(out) if Path(out).is_dir() else set()
    for run in runs:
        print(f"{run.run_id}  {'done' if run.run_id in finished else 'todo'}  {describe(run)}")
    return finished


def _AddClusterArguments(p):
    """``--workers N | --scheduler ADDRESS``: where a command's runs go (Dask)."""
    where = p.add_mutually_exclusive_group()
    where.add_argument("--workers", type=int,
                       help="worker processes of the local Dask cluster (default: CPU count)")
    where.add_argument("--scheduler", help="address of a running Dask scheduler, e.g. "
                       "tcp://127.0.0.1:8786 (started with `dask scheduler`)")


