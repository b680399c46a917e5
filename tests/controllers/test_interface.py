"""The stabiliser interface (coman_drake.controllers): kinds by name or import path, their
parameters validated by their own dataclass, the port contract enforced, and a kind of one's
own run through the closed loop, a sweep on Dask and the command line.
"""

import json

import pytest
from example_kinds import HoldPose

from coman_drake import cli
from coman_drake.controllers import KINDS, CheckController, ResolveKind
from coman_drake.diagram import MakeStabilizationDiagram
from coman_drake.runs.experiments import ApplyBaseline, LoadExperiment, RunExperiment, WithController
from coman_drake.scenario import LoadScenario, ScenarioError


def _Scenario(kind, params=None, duration_s=0.5):
    text = f"base: exp4\nduration_s: {duration_s}\ncontroller:\n  kind: {kind!r}\n"
    if params:
        text += "  params: " + json.dumps(params) + "\n"
    return LoadScenario(text)


def test_the_kinds_resolve_by_name_and_by_import_path():
    assert ResolveKind("paper") is KINDS["paper"]
    kind = ResolveKind("example_kinds:HoldPose")
    assert isinstance(kind, HoldPose) and kind.NAME == "hold_pose"


@pytest.mark.parametrize("kind, pattern", [
    ("no_such_module_here:Thing", r"module 'no_such_module_here' does not import"),
    ("example_kinds:Missing", r"has no 'Missing'"),
    ("example_kinds:NOT_A_STABILIZER", r"not a coman_drake.controllers.Stabilizer"),
])
def test_a_bad_import_path_is_refused_with_the_reason(kind, pattern):
    with pytest.raises(ValueError, match="controller.kind = .*" + pattern):
        CheckController(_Scenario(kind))


def test_a_malformed_kind_is_refused_when_the_scenario_loads():
    with pytest.raises(ScenarioError, match=r"controller.kind = 'dcm-ish': accepted \['paper', 'dcm'\] or an "
                                            r"import path package.module:Class"):
        _Scenario("dcm-ish")


@pytest.mark.parametrize("params, pattern", [
    ({"lean_deg": 1.0}, r"controller.params.lean_deg: unknown parameter of 'hold_pose' "
                        r"\(accepted: lean_rad\)"),
    ({"lean_rad": 0.5}, r"controller.params.lean_rad = 0.5: accepted range \[-0.2, 0.2\] rad"),
    ({"lean_rad": "far"}, r"controller.params.lean_rad"),
])
def test_the_kinds_own_dataclass_checks_its_params_before_anything_is_built(params, pattern):
    scenario = _Scenario("example_kinds:HoldPose", params)
    with pytest.raises(ValueError, match=pattern):
        MakeStabilizationDiagram(scenario)


def test_params_are_refused_for_the_papers_kind_and_for_a_kind_without_params():
    with pytest.raises(ScenarioError, match=r"controller.params = \{'x': 1\}: the paper's stabiliser"):
        LoadScenario("controller:\n  params: {x: 1}\n")
    with pytest.raises(ValueError, match=r"takes no parameters"):
        CheckController(_Scenario("example_kinds:ComIkHold", {"x": 1}))


def test_the_params_travel_with_the_scenario_text():
    """DumpScenario writes them, LoadScenario reads them back (the sweep's run ids hash it)."""
    from coman_drake.scenario import DumpScenario
    scenario = _Scenario("example_kinds:HoldPose", {"lean_rad": 0.01})
    again = LoadScenario(DumpScenario(scenario))
    assert again.controller.kind == "example_kinds:HoldPose"
    assert again.controller.params == {"lean_rad": 0.01}


@pytest.mark.parametrize("kind, pattern", [
    ("example_kinds:WrongSize", r"Build must return an output port of 12 joint references, got 3"),
    ("example_kinds:ReadsTruth", r"sensor output 'true_com_W': a stabiliser reads one of"),
])
def test_the_port_contract_is_enforced(kind, pattern):
    with pytest.raises(ValueError, match=pattern):
        MakeStabilizationDiagram(_Scenario(kind))


def test_a_kind_of_ones_own_runs_the_closed_loop_and_the_metrics_name_it():
    """HoldPose (the standing pose, no feedback) on the still platform: it stands; its
    diagnostic is logged; the metrics name the kind, no extensions, and no estimate error (it
    has no estimator).
    """
    scenario = _Scenario("example_kinds:HoldPose", {"lean_rad": 0.0}, duration_s=1.0)
    scenario.platform.pitch.type = scenario.platform.roll.type = "constant"
    metrics, log = RunExperiment(scenario.validate())
    assert metrics["controller"] == "example_kinds:HoldPose" and metrics["extensions"] == []
    assert not metrics["fell"] and metrics["estimate_error_rms_deg"] is None
    assert "ik_held_ticks" not in metrics and metrics["ik_residual_max"] is None
    assert log["y0"].shape[1] == 12 and "terrain_inclination" not in log
    assert metrics["torso_tilt_max_deg"] < 5.0


def test_the_papers_com_ik_is_a_building_block():
    """ComIkHold: the COM IK with the standing targets holds the robot up; its residual logs."""
    scenario = _Scenario("example_kinds:ComIkHold", duration_s=0.5)
    metrics, log = RunExperiment(scenario)
    assert not metrics["fell"] and metrics["ik_residual_max"] is not None
    assert metrics["ik_residual_max"] < 1e-6 and "ik_held_ticks" in metrics


def test_with_controller_and_the_baselines():
    """WithController sets the kind (params reset for another kind); a baseline is always the
    paper's stabiliser with its switch.
    """
    own = WithController(LoadExperiment("exp4"), "example_kinds:HoldPose")
    assert own.controller.kind == "example_kinds:HoldPose" and own.controller.params == {}
    base = ApplyBaseline(_Scenario("example_kinds:HoldPose", {"lean_rad": 0.01}), "no_adaptation")
    assert base.controller.kind == "paper" and base.controller.params == {}
    assert base.controller.terrain.adapt_equilibrium is False


def test_cli_run_takes_a_controller_by_import_path(tmp_path):
    out = tmp_path / "own"
    assert cli.main(["run", "exp4", "--duration", "0.3", "--controller", "example_kinds:HoldPose",
                     "--no-baseline", "--out", str(out), "--quiet"]) == 0
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["controller"] == "example_kinds:HoldPose"


@pytest.mark.parametrize("argv, pattern", [
    (["--controller", "nowhere_at_all:X"], "--controller = 'nowhere_at_all:X': module"),
    (["--controller", "example_kinds:HoldPose", "--paper-only"], "with --paper-only"),
])
def test_cli_refuses_a_bad_controller_before_running(tmp_path, capsys, argv, pattern):
    assert cli.main(["run", "exp4", "--duration", "0.3", "--out", str(tmp_path / "o"), "--quiet",
                     "--no-baseline"] + argv) == 2
    err = capsys.readouterr().err
    assert pattern in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "o" / "metrics.json").exists()


def test_a_sweep_of_ones_own_kind_runs_on_dask_workers(tmp_path):
    """The workers import the kind by its path (this folder on the path they inherit)."""
    from coman_drake.runs.sweep import LoadSweepResults, ParseSweepSpec, RunSweep

    spec = ParseSweepSpec("base: exp4\nduration_s: 0.3\ncontroller: example_kinds:HoldPose\n"
                          "axes:\n  controller.params.lean_rad: [0.0, 0.01]\n")
    summary = RunSweep(spec, tmp_path, workers=1)
    assert summary["done"] == 2 and summary["failed"] == 0
    rows = LoadSweepResults(tmp_path).to_pylist()
    assert {r["controller"] for r in rows} == {"example_kinds:HoldPose"}
    assert all(r["status"] == "ok" for r in rows)
