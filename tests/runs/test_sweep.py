"""Sweeps (coman_drake.runs.sweep): spec expansion, stable run ids, execution on Dask, resume,
failing runs as rows, an explicit scheduler, bad specs named. CI-sized: 1 s runs of exp4.
"""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from coman_drake import cli
from coman_drake.runs.sweep import (
    ExpandSweep,
    FinishedRunIds,
    LoadSweepResults,
    ParseSweepSpec,
    RunSweep,
    SweepError,
    WriteRow,
)
from coman_drake.scenario import LoadScenario

#: A 2 × 2 grid... of which one axis is the baseline: amplitude × {stabilised, no adaptation}.
SMALL = """name: small
base: exp4
duration_s: 1.0
axes:
  platform.pitch.amplitude_deg: [0.0, 4.0]
baselines: [no_adaptation]
"""


def test_expansion_of_grid_linspace_and_baselines():
    """Grid axes multiply, each point runs stabilised and per baseline, values set in the
    effective scenario; the ids are unique.
    """
    spec = ParseSweepSpec("""base: exp4
duration_s: 2.0
axes:
  platform.pitch.amplitude_deg: [0.0, 5.0]
  platform.pitch.frequency_hz: {linspace: [0.05, 0.5, 3]}
baselines: [no_adaptation]
""")
    runs = ExpandSweep(spec)
    assert len(runs) == 2 * 3 * 2
    assert len({r.run_id for r in runs}) == len(runs)
    r = next(r for r in runs if r.values == {"platform.pitch.amplitude_deg": 5.0,
                                             "platform.pitch.frequency_hz": 0.275}
             and r.baseline == "no_adaptation")
    assert r.scenario.platform.pitch.amplitude_deg == 5.0
    assert r.scenario.platform.pitch.frequency_hz == pytest.approx(0.275)
    assert r.scenario.duration_s == 2.0
    assert r.scenario.controller.terrain.adapt_equilibrium is False
    stabilised = [x for x in runs if x.baseline is None]
    assert all(x.scenario.controller.terrain.adapt_equilibrium for x in stabilised)


def test_random_axes_are_drawn_per_repeat_from_the_seed():
    """Uniform / normal axes: one draw per repeat, within range, the same for the same seed and
    independent of the order of the axes.
    """
    text = """base: exp4
duration_s: 1.0
axes:
  contact.friction_coefficient: {uniform: [0.5, 1.2]}
  robot.actuators.ankle_kp_Nm_per_rad: {normal: [88.0, 5.0]}
repeats: 5
seed: 3
"""
    runs = ExpandSweep(ParseSweepSpec(text))
    assert [r.seed for r in runs] == [3, 4, 5, 6, 7]
    mu = [r.values["contact.friction_coefficient"] for r in runs]
    assert all(0.5 <= m <= 1.2 for m in mu) and len(set(mu)) == 5
    assert [r.scenario.contact.friction_coefficient for r in runs] == mu
    swapped = text.replace("  contact.friction_coefficient: {uniform: [0.5, 1.2]}\n", "") \
        .replace("repeats: 5", "  contact.friction_coefficient: {uniform: [0.5, 1.2]}\nrepeats: 5")
    assert swapped.index("friction") > swapped.index("ankle_kp")
    again = ExpandSweep(ParseSweepSpec(swapped))
    assert [r.run_id for r in again] == [r.run_id for r in runs]


def test_run_ids_are_stable_across_processes():
    """The same spec expands to the same run ids in another Python process."""
    code = ("from coman_drake.runs.sweep import ExpandSweep, ParseSweepSpec; import sys; "
            "print(' '.join(r.run_id for r in ExpandSweep(ParseSweepSpec(sys.stdin.read()))))")
    out = subprocess.run([sys.executable, "-c", code], input=SMALL, capture_output=True,
                         text=True, check=True, env={**os.environ, "PYTHONHASHSEED": "123"})
    assert out.stdout.split() == [r.run_id for r in ExpandSweep(ParseSweepSpec(SMALL))]


@pytest.mark.parametrize("text, field", [
    ("base: exp4\naxes: {}\n", "axes"),
    ("base: exp4\naxes: {platform.pitch.amplitude_deg: []}\n", "axes.platform.pitch.amplitude_deg"),
    ("base: exp4\naxes: {platform.pitch.amplitud_deg: [1.0]}\n", "amplitud_deg"),
    ("base: exp4\naxes: {'pushes[0].force_N[0]': [1.0]}\n", "pushes[0].force_N[0]"),
    ("base: exp2\naxes: {'pushes[1].force_N[0]': [1.0]}\n", "index 1 out of range"),
    ("base: exp4\naxes: {controller.admittance.desired_stiffness[1]: [-5.0]}\n",
     "desired_stiffness"),
    ("base: exp4\naxes: {platform.pitch.frequency_hz: {linspace: [0.1, 0.5]}}\n", "linspace"),
    ("base: exp4\naxes: {contact.friction_coefficient: {uniform: [1.2, 0.5]}}\n", "uniform"),
    ("base: exp4\naxes: {contact.friction_coefficient: [1.0]}\nbaselines: [no_brakes]\n",
     "baselines"),
    ("base: exp9\naxes: {contact.friction_coefficient: [1.0]}\n", "base"),
    ("base: exp4\naxes: {contact.friction_coefficient: [1.0]}\nrepeat: 2\n", "repeat"),
    ("base: exp2\nduration_s: 2.0\naxes: {contact.friction_coefficient: [1.0]}\n",
     "event_time_s"),
])
def test_bad_specs_are_refused_naming_the_field(text, field):
    """A bad field path, a value out of range, an empty axis, a bad form: refused before any
    run, the message naming the field.
    """
    with pytest.raises(SweepError, match=field.replace("[", r"\[").replace("]", r"\]")):
        ExpandSweep(ParseSweepSpec(text))



def test_rows_load_together_when_a_nested_metric_is_flat_in_a_fallen_run(tmp_path):
    """A metric that is a list of lists in one run (JSON text in its row) and [None, None] in a
    run that fell (a list of nulls) loads as JSON text in every row, not as a type error.
    """
    WriteRow(tmp_path / "runs", {"run_id": "a", "landing_impact_range_N": [[12.0, 318.0], None],
                                 "steps": 24})
    WriteRow(tmp_path / "runs", {"run_id": "b", "landing_impact_range_N": [None, None],
                                 "steps": 3})
    rows = {r["run_id"]: r for r in LoadSweepResults(tmp_path).to_pylist()}
    assert rows["a"]["landing_impact_range_N"] == "[[12.0, 318.0], null]"
    assert rows["b"]["landing_impact_range_N"] == "[null, null]"
    assert rows["b"]["steps"] == 3

def test_local_cluster_runs_every_run_once_and_resumes(tmp_path):
    """A LocalCluster of 2 workers writes one row per run; a second call runs nothing; the
    rows carry the swept value, the baseline, the metrics and the status.
    """
    spec = ParseSweepSpec(SMALL)
    first = RunSweep(spec, tmp_path, workers=2)
    assert first == {"total": 4, "skipped": 0, "done": 4, "failed": 0}
    table = LoadSweepResults(tmp_path).to_pylist()
    assert sorted(r["run_id"] for r in table) == sorted(r.run_id for r in ExpandSweep(spec))
    for row in table:
        assert row["status"] == "ok" and row["error"] is None
        assert row["platform.pitch.amplitude_deg"] in (0.0, 4.0)
        assert row["baseline"] in (None, "no_adaptation")
        assert row["fell"] is False and row["duration_s"] == pytest.approx(1.0)
        assert row["drake_version"]
    again = RunSweep(spec, tmp_path, workers=2)
    assert again == {"total": 4, "skipped": 4, "done": 0, "failed": 0}
    _ReadsAsOneTable(tmp_path, 4)


def _ReadsAsOneTable(out, count):
    """The folder reads as one table the PyData way: every file has the same schema (the
    baseline a string column in the stabilised rows' files too), pyarrow.dataset and
    pandas.read_parquet read it whole.
    """
    import pyarrow.dataset as ds
    import pyarrow.parquet as pq

    files = sorted((Path(out) / "runs").glob("*.parquet"))
    schemas = {str(pq.read_schema(f)) for f in files}
    assert len(files) == count and len(schemas) == 1, schemas
    table = ds.dataset(Path(out) / "runs").to_table()
    assert table.num_rows == count
    assert str(table.schema.field("baseline").type) == "string"
    assert str(table.schema.field("extensions").type.value_type) == "string"
    assert table.column("extra_json").null_count == count  # every value declared
    try:
        import pandas as pd
    except ImportError:  # pandas is not a dependency; pyarrow.dataset is the check then
        return
    assert len(pd.read_parquet(Path(out) / "runs")) == count


def test_every_metric_of_a_standing_and_a_walking_run_is_a_declared_column():
    """The declared row schema covers every key a standing and a walking run report (so no
    value goes to extra_json), each with the type its value has.
    """
    import dataclasses

    from coman_drake.runs.experiments import LoadExperiment
    from coman_drake.runs.row_schema import RowSchema, RowTable
    from coman_drake.runs.sweep import ExecuteRun, SweepRun

    rows = []
    for name, duration in (("exp5", 2.0), ("exp4", 0.5)):
        scenario = LoadExperiment(name)
        scenario.duration_s = duration
        scenario.analysis = dataclasses.replace(scenario.analysis, event_time_s=-1.0)
        rows.append(ExecuteRun(SweepRun(name, {"platform.pitch.amplitude_deg": 1.0}, 0,
                                        None, scenario)))
    schema = RowSchema([SweepRun("x", {"platform.pitch.amplitude_deg": 1.0}, 0, None, None)])
    for row in rows:
        assert row["status"] == "ok", row["error"]
        assert not set(row) - set(schema.names), set(row) - set(schema.names)
        table = RowTable(row, schema)
        assert table.column("extra_json")[0].as_py() is None
        assert table.column("steps")[0].as_py() == row.get("steps")


def test_an_undeclared_value_goes_to_extra_json_and_a_swept_type_is_read_from_the_runs():
    """A value no column declares is kept as JSON text in extra_json; a swept field's column
    type comes from its values (numbers → float64, names → string); mixed types are refused.
    """
    from coman_drake.runs.row_schema import RowSchema, RowTable
    from coman_drake.runs.sweep import SweepRun

    runs = [SweepRun("a", {"x.y": 1, "fault": "bias"}, 0, None, None),
            SweepRun("b", {"x.y": 2.5, "fault": "delay"}, 0, None, None)]
    schema = RowSchema(runs)
    assert str(schema.field("x.y").type) == "double" and str(schema.field("fault").type) == "string"
    table = RowTable({"run_id": "a", "x.y": 1, "fault": "bias", "novel_metric": [1, 2]}, schema)
    assert table.column("x.y")[0].as_py() == 1.0
    assert table.column("extra_json")[0].as_py() == '{"novel_metric": [1, 2]}'
    with pytest.raises(ValueError, match="swept field 'x.y'"):
        RowSchema([SweepRun("a", {"x.y": 1.0}, 0, None, None),
                   SweepRun("b", {"x.y": "one"}, 0, None, None)])


def test_a_failing_run_is_a_row_with_its_error(tmp_path):
    """A run that raises (here: eq. 10 of the paper's discretisation with a desired damping it
    cannot divide by, refused when the admittance block is built) is recorded with its error;
    the other runs go on.
    """
    (tmp_path / "paper_form.yaml").write_text(
        "base: exp4\ncontroller: {admittance: {discretization: paper}}\n")
    spec = ParseSweepSpec(f"""base: {tmp_path / "paper_form.yaml"}
duration_s: 1.0
axes:
  controller.admittance.desired_damping[1]: [50.0, 1.0]
""")
    out = tmp_path / "out"
    summary = RunSweep(spec, out, workers=1)
    assert summary["done"] == 2 and summary["failed"] == 1
    rows = {r["controller.admittance.desired_damping[1]"]: r
            for r in LoadSweepResults(out).to_pylist()}
    assert rows[50.0]["status"] == "ok"
    assert rows[1.0]["status"] == "error" and "eq. (10) needs desired_damping" in rows[1.0]["error"]
    # The error row is not a finished run: resuming runs it again (and it fails again).
    assert len(FinishedRunIds(out)) == 1
    again = RunSweep(spec, out, workers=1)
    assert again == {"total": 2, "skipped": 1, "done": 1, "failed": 1}


@pytest.mark.slow  # a long check: `python -m pytest -m slow`
def test_killed_sweep_resumes_without_loss_or_duplicates(tmp_path):
    """`coman-drake sweep` killed after its first rows: run again, every run is there exactly
    once (one file per run id; the finished ones were not run again).
    """
    spec_file = tmp_path / "small.yaml"
    spec_file.write_text(SMALL.replace("[0.0, 4.0]", "[0.0, 2.0, 4.0]"))
    out = tmp_path / "out"
    proc = subprocess.Popen([sys.executable, "-m", "coman_drake.cli", "sweep", str(spec_file),
                             "--out", str(out), "--workers", "1", "--quiet"],
                            start_new_session=True)
    deadline = time.time() + 240
    while time.time() < deadline and len(FinishedRunIds(out)) < 2 and proc.poll() is None:
        time.sleep(0.5)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    before = {p.name: p.stat().st_mtime_ns for p in (out / "runs").glob("*.parquet")}
    assert 1 <= len(before) < 6
    assert cli.main(["sweep", str(spec_file), "--out", str(out), "--workers", "1",
                     "--quiet"]) == 0
    after = {p.name: p.stat().st_mtime_ns for p in (out / "runs").glob("*.parquet")}
    ids = sorted(r.run_id for r in ExpandSweep(ParseSweepSpec(spec_file)))
    assert sorted(Path(n).stem for n in after) == ids
    assert all(after[n] == t for n, t in before.items())  # finished rows not rewritten
    assert sorted(r["run_id"] for r in LoadSweepResults(out).to_pylist()) == ids


@pytest.mark.slow  # a long check: `python -m pytest -m slow`
def test_explicit_scheduler_gives_the_same_rows(tmp_path):
    """A `dask scheduler` + `dask worker` started here on 127.0.0.1 gives the rows the local
    cluster gives (same ids, same metrics).
    """
    scheduler_file = tmp_path / "scheduler.json"
    bin_dir = Path(sys.executable).parent
    dask = str(bin_dir / "dask") if (bin_dir / "dask").exists() else "dask"
    env = {**os.environ, "DASK_DISTRIBUTED__WORKER__DAEMON": "False"}
    procs = [subprocess.Popen([dask, "scheduler", "--host", "127.0.0.1", "--port", "0",
                               "--no-dashboard", "--scheduler-file", str(scheduler_file)],
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env,
                              start_new_session=True)]
    try:
        deadline = time.time() + 60
        while not scheduler_file.exists() and time.time() < deadline:
            time.sleep(0.2)
        procs.append(subprocess.Popen(
            [dask, "worker", "--scheduler-file", str(scheduler_file), "--nworkers", "1",
             "--nthreads", "1", "--host", "127.0.0.1", "--no-dashboard"],
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env,
            start_new_session=True))
        import json
        address = json.loads(scheduler_file.read_text())["address"]
        spec = ParseSweepSpec(SMALL.replace("[0.0, 4.0]", "[4.0]"))
        remote = RunSweep(spec, tmp_path / "remote", scheduler=address)
        local = RunSweep(spec, tmp_path / "local", workers=1)
        assert remote["done"] == local["done"] == 2
        keys = ("run_id", "fell", "torso_tilt_max_deg", "estimate_error_rms_deg",
                "support_margin_min_m", "status")
        rows = [sorted(({k: r[k] for k in keys} for r in LoadSweepResults(tmp_path / d)
                        .to_pylist()), key=lambda r: r["run_id"]) for d in ("remote", "local")]
        assert rows[0] == rows[1]
    finally:
        for p in procs:
            os.killpg(p.pid, signal.SIGKILL)
            p.wait()


def test_shipped_sweeps_expand():
    """Every shipped spec parses and expands (its scenarios valid) to the documented size."""
    from coman_drake.runs.sweep import SWEEP_DIR
    sizes = {"slope_amplitude_frequency": 5 * 4 * 2, "push_recovery": 3 * 4 * 2 * 2,
             "gains_y": 5 * 8, "model_uncertainty": 40 * 2,
             # the same Monte Carlo about the whole body's calibration
             "model_uncertainty_whole_body": 40 * 2,
             # the walking families, training and held-out: 8 draws, each beside --no-stabilizer
             "walking_heldout_constant": 8 * 2, "walking_heldout_ramp": 8 * 2,
             "walking_heldout_sinusoid": 8 * 2,
             "walking_train_constant": 8 * 2, "walking_train_ramp": 8 * 2,
             "walking_train_sinusoid": 8 * 2,
             # the stabiliser training set: 8 cases for each of 3 × 3 candidates, no baseline
             "stabilizer_training": 8 * 9, "stabilizer_training_sag": 8 * 2}
    #: The base scenarios the specs name (scenarios, not specs): each loads and validates.
    bases = ("push_base", "stabilizer_training_base", "walking_constant", "walking_ramp", "walking_sinusoid")
    found = {}
    for path in sorted(SWEEP_DIR.glob("*.yaml")):
        if path.stem in bases:
            assert LoadScenario(path).validate() is not None
            continue
        found[path.stem] = len(ExpandSweep(ParseSweepSpec(path)))
    assert found == sizes


def test_a_list_value_sets_a_per_axis_field_whole_and_is_a_list_column():
    """A grid value that is a list of numbers sets a per-axis field (here the DCM stabiliser's
    foot damping gains) whole; its column is a list of doubles; an empty list or a list with a
    name in it is refused naming the field.
    """
    from coman_drake.runs.row_schema import RowSchema

    spec = ParseSweepSpec("""base: exp4
duration_s: 1.0
controller: dcm
axes:
  controller.params.cop_gain_rad_per_m_s: [[3.0, 4.0], [5.0, 6.0]]
""")
    runs = ExpandSweep(spec)
    assert [r.scenario.controller.params["cop_gain_rad_per_m_s"] for r in runs] == \
        [[3.0, 4.0], [5.0, 6.0]]
    assert len({r.run_id for r in runs}) == 2
    assert str(RowSchema(runs).field("controller.params.cop_gain_rad_per_m_s").type) == \
        "list<item: double>"
    for bad in ("[[]]", "[[1.0, far]]"):
        with pytest.raises(SweepError, match="cop_gain_rad_per_m_s"):
            ParseSweepSpec(f"base: exp4\ncontroller: dcm\naxes:\n"
                           f"  controller.params.cop_gain_rad_per_m_s: {bad}\n")


def test_cli_sweep_no_baseline_lists_the_stabilised_runs_only(tmp_path, capsys):
    """`coman-drake sweep --no-baseline --dry-run` lists the stabilised runs and no baseline."""
    spec = tmp_path / "small.yaml"
    spec.write_text(SMALL)
    assert cli.main(["sweep", str(spec), "--out", str(tmp_path / "out"), "--dry-run",
                     "--no-baseline"]) == 0
    listed = [line for line in capsys.readouterr().out.splitlines() if "baseline=" in line]
    assert len(listed) == 2 and all("baseline=None" in line for line in listed)


def test_cli_sweep_refuses_a_bad_spec_before_running(tmp_path, capsys):
    """`coman-drake sweep` with a bad field exits 2 with one line naming it; nothing written."""
    spec = tmp_path / "bad.yaml"
    spec.write_text("base: exp4\naxes: {platform.pitch.amplitud_deg: [1.0]}\n")
    assert cli.main(["sweep", str(spec), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "amplitud_deg" in err[0]
    assert not (tmp_path / "out").exists()
    assert cli.main(["sweep", str(tmp_path / "missing.yaml"), "--out", str(tmp_path)]) == 2


def test_envelope_of_known_rows(tmp_path):
    """Hand-made rows: the success rates per axis value and configuration, the largest
    survivable value (the last value before the first failing one), the Wilson interval, and
    the CLI's figures and envelope.json.
    """
    from coman_drake.runs.envelope import Envelope, WilsonInterval
    from coman_drake.runs.sweep import WriteRow

    (tmp_path / "sweep.yaml").write_text(
        "base: exp4\naxes:\n  platform.pitch.amplitude_deg: [0.0, 5.0, 10.0, 15.0]\n"
        "  platform.pitch.frequency_hz: [0.1, 0.2]\nbaselines: [no_adaptation]\n")
    n = 0
    for amp in (0.0, 5.0, 10.0, 15.0):
        for f in (0.1, 0.2):
            for baseline, limit in ((None, 10.0), ("no_adaptation", 5.0)):
                fell = amp > limit or (amp == limit and f == 0.2)
                n += 1
                WriteRow(tmp_path / "runs", {
                    "run_id": f"r{n:03d}", "platform.pitch.amplitude_deg": amp,
                    "platform.pitch.frequency_hz": f, "seed": 0, "baseline": baseline,
                    "fell": fell, "diverged": False, "status": "ok", "error": None,
                    "cop_range_m": [[0.0, 1.0], [2.0, 3.0]]})
    env = Envelope(tmp_path)
    amp = env["axes"]["platform.pitch.amplitude_deg"]
    assert amp["stabilised"]["success_rate"] == [1.0, 1.0, 0.5, 0.0]
    assert amp["stabilised"]["largest_survivable"] == 10.0
    assert amp["no_adaptation"]["success_rate"] == [1.0, 0.5, 0.0, 0.0]
    assert amp["no_adaptation"]["largest_survivable"] == 5.0
    assert env["overall"]["stabilised"]["success_rate"] == pytest.approx(5 / 8)
    low, high = WilsonInterval(5, 8)
    assert env["overall"]["stabilised"]["wilson95"] == [low, high] and low < 5 / 8 < high
    assert WilsonInterval(0, 10)[0] == 0.0 and WilsonInterval(10, 10)[1] == 1.0
    assert cli.main(["envelope", str(tmp_path)]) == 0
    for name in ("envelope.json", "envelope_map.png", "envelope_curves.png"):
        assert (tmp_path / name).stat().st_size > 500


def test_envelope_reads_another_stabilisers_run_of_the_same_spec_beside(tmp_path):
    """The same spec run with --controller dcm --no-baseline in a second folder: its rows are a
    configuration of their own ("dcm") beside the paper's stabilised and its baseline, in the
    JSON and the map; a folder of another spec is refused naming it.
    """
    from coman_drake.runs.envelope import Envelope
    from coman_drake.runs.sweep import WriteRow

    spec = "base: exp4\naxes:\n  platform.pitch.amplitude_deg: [0.0, 10.0]\n" \
           "  platform.pitch.frequency_hz: [0.1, 0.2]\nbaselines: [no_adaptation]\n"
    paper, dcm, other = tmp_path / "paper", tmp_path / "dcm", tmp_path / "other"
    for folder in (paper, dcm, other):
        folder.mkdir()
        (folder / "sweep.yaml").write_text(spec if folder != other else spec.replace("10.0", "9.0"))
    n = 0
    for folder, configs in ((paper, ((None, "paper", 20.0), ("no_adaptation", "paper", 5.0))),
                            (dcm, ((None, "dcm", 5.0),)), (other, ((None, "dcm", 5.0),))):
        for amp in (0.0, 10.0):
            for f in (0.1, 0.2):
                for baseline, kind, limit in configs:
                    n += 1
                    WriteRow(folder / "runs", {
                        "run_id": f"r{n:03d}", "platform.pitch.amplitude_deg": amp,
                        "platform.pitch.frequency_hz": f, "seed": 0, "baseline": baseline,
                        "controller": kind, "fell": amp > limit, "diverged": False,
                        "status": "ok", "error": None})
    env = Envelope(dcm, paper)
    assert {c: o["success_rate"] for c, o in env["overall"].items()} == \
        {"dcm": 0.5, "stabilised": 1.0, "no_adaptation": 0.5}
    assert env["axes"]["platform.pitch.amplitude_deg"]["dcm"]["largest_survivable"] == 0.0
    with pytest.raises(ValueError, match="other"):
        Envelope(dcm, other)
    assert cli.main(["envelope", str(dcm), str(paper)]) == 0
    assert (dcm / "envelope_map.png").stat().st_size > 500
    assert not (paper / "envelope.json").exists()


def test_envelope_edges_walk_outward_from_the_nominal_value():
    """A signed axis (a push forward or backward): the edges are found walking out from the
    value nearest 0 in both directions; a failing nominal value gives no envelope.
    """
    from coman_drake.runs.envelope import LargestSurvivable

    rates = {(-80.0,): (0.0, 2), (-40.0,): (1.0, 2), (40.0,): (0.5, 2), (80.0,): (0.0, 2)}
    assert LargestSurvivable(rates) == (-40.0, 40.0)
    assert LargestSurvivable({(0.0,): (0.0, 1), (5.0,): (1.0, 1)}) == (None, None)
    assert LargestSurvivable({(0.0,): (1.0, 1), (5.0,): (0.0, 1), (10.0,): (1.0, 1)}) == (0.0, 0.0)
