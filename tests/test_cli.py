import json
import os
import subprocess
import sys
import types

import pytest

from coman_drake import cli
from coman_drake.cli import _common, single
from coman_drake.scenario import LoadScenario


def test_help_lists_commands():
    """`coman-drake --help` explains itself and lists the commands."""
    out = subprocess.run([sys.executable, "-m", "coman_drake.cli", "--help"], capture_output=True,
                         text=True, check=True).stdout
    assert "sysid" in out and "stand" in out


def test_bad_scenario_fails_before_simulation(tmp_path, capsys):
    """A scenario with a negative stiffness gives exit code 2 and a message naming the field."""
    bad = tmp_path / "bad.yaml"
    bad.write_text("robot:\n  actuators:\n    spring_stiffness_Nm_per_rad: -5\n")
    assert cli.main(["stand", "--scenario", str(bad), "--out", str(tmp_path / "o"), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "spring_stiffness_Nm_per_rad" in err and "accepted range" in err
    assert not (tmp_path / "o" / "metrics.json").exists()


def test_stand_writes_metrics(tmp_path):
    """`coman-drake stand --duration 0.5` simulates and writes metrics.json and log.npz."""
    assert cli.main(["stand", "--duration", "0.5", "--out", str(tmp_path), "--quiet"]) == 0
    m = json.loads((tmp_path / "metrics.json").read_text())
    assert m["fell"] is False and abs(m["duration_s"] - 0.5) < 1e-9
    assert (tmp_path / "log.npz").exists() and (tmp_path / "scenario.yaml").exists()


@pytest.mark.slow  # a long check: `python -m pytest -m slow`
def test_linearize_writes_json_and_maps(tmp_path):
    """`coman-drake linearize` writes linearization.json with its keys and both maps."""
    assert cli.main(["linearize", "--out", str(tmp_path), "--map-grid", "3", "--quiet"]) == 0
    d = json.loads((tmp_path / "linearization.json").read_text())
    for axis in ("x", "y"):
        r = d["reduced"][axis]
        assert len(r["eigenvalues"]) > 0 and all(len(z) == 2 for z in r["eigenvalues"])
        assert r["spectral_radius"] < 1.0  # the standing gains are stable on the reduced model
    assert d["wrong_action_spectral_radius"] > 1.0
    for key in ("state_dim", "spectral_radius", "dominant_modes", "autodiff_vs_fd_rel_err"):
        assert key in d["full"]
    assert d["full"]["state_dim"] > 90
    phases = d["support_phases_exp5"]  # exp5's walking law per support phase
    for axis in ("x", "y"):
        assert 0.0 < phases["best_authority"][axis] < 1.0
        assert len(phases["single_support_authority"][axis]) == len(
            phases["single_support_authority"]["authority"])
    torso = d["torso_feedback_exp5"]  # the IMU torso feedback's gain limit
    assert 2.5 < torso["y"]["limit"] < 2.6 and 4.4 < torso["x"]["limit"] < 4.5
    assert torso["y"]["recommended"] == torso["y"]["limit"] / 2
    for axis in ("x", "y"):
        assert (tmp_path / f"stability_maps_{axis}.png").stat().st_size > 10_000
    assert (tmp_path / "support_phases.png").stat().st_size > 10_000
    assert (tmp_path / "torso_feedback.png").stat().st_size > 10_000


# ---------------------------------------------------------------------------------------------
# Refusals before any simulation: exit code 2, one line on stderr naming the argument or field.

@pytest.fixture
def no_simulation(monkeypatch):
    """Makes every simulation or linearisation entry point of the CLI fail the test if reached."""
    def reached(*args, **kwargs):
        raise AssertionError("a simulation started before the refusal")
    for name in ("RunIdentification", "RunStanding", "RunExperiment"):
        monkeypatch.setattr(single, name, reached)
    monkeypatch.setattr(single, "analysis", types.SimpleNamespace(
        STANDING_GAINS=(), ReducedEigenvalues=reached, WrongActionSpectralRadius=reached,
        LinearizeFullLoop=reached, FitReleaseDamping=reached, MAP_GRIDS={}))


def assert_refused(capsys, argv, *names, root=None):
    """``coman-drake argv`` exits with 2, prints one error line containing ``names`` and writes
    no metrics.json (nor any other result) under ``root``.
    """
    assert cli.main(argv) == 2
    captured = capsys.readouterr()
    lines = captured.err.splitlines()
    assert len(lines) == 1, captured.err
    assert lines[0].startswith("coman-drake: error: "), lines[0]
    for name in names:
        assert name in lines[0], (name, lines[0])
    assert "Traceback" not in captured.err
    if root is not None:
        assert not list(root.rglob("metrics.json")) and not list(root.rglob("*.npz"))


def scenario_file(tmp_path, text, name="scenario.yaml"):
    path = tmp_path / name
    path.write_text(text)
    return path


COMMANDS = [["sysid"], ["stand"], ["run", "exp4"], ["linearize"]]


@pytest.mark.parametrize("command", COMMANDS, ids=lambda c: c[0])
def test_out_naming_an_existing_file_is_refused(tmp_path, capsys, no_simulation, command):
    """--out naming a file (not a directory) is refused by every command, naming --out."""
    afile = tmp_path / "afile"
    afile.write_text("keep me")
    assert_refused(capsys, [*command, "--out", str(afile), "--quiet"], "--out",
                   "not a directory", root=tmp_path)
    assert afile.read_text() == "keep me"


@pytest.mark.parametrize("command", COMMANDS, ids=lambda c: c[0])
def test_out_that_cannot_be_created_is_refused(tmp_path, capsys, no_simulation, command):
    """--out under a regular file cannot be created (NotADirectoryError): refused naming --out."""
    (tmp_path / "afile").write_text("")
    assert_refused(capsys, [*command, "--out", str(tmp_path / "afile" / "sub"), "--quiet"],
                   "--out", "cannot create", root=tmp_path)


@pytest.mark.skipif(os.name != "posix" or os.geteuid() == 0,
                    reason="needs POSIX permissions that bind (root writes anywhere)")
@pytest.mark.parametrize("sub", ["", "sub"])
def test_out_in_a_read_only_directory_is_refused(tmp_path, capsys, no_simulation, sub):
    """--out that is, or would be created in, a read-only directory is refused naming --out."""
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o555)
    try:
        out = ro / sub if sub else ro
        assert_refused(capsys, ["stand", "--out", str(out), "--quiet"], "--out", root=tmp_path)
    finally:
        ro.chmod(0o755)


def test_out_not_writable_is_refused(tmp_path, capsys, no_simulation, monkeypatch):
    """An existing --out that os.access reports unwritable is refused naming --out (runs as
    root too, where chmod does not bind: the access check is stubbed to deny).
    """
    monkeypatch.setattr(_common, "os", types.SimpleNamespace(access=lambda path, mode: False,
                                                         W_OK=os.W_OK, X_OK=os.X_OK))
    assert_refused(capsys, ["stand", "--out", str(tmp_path), "--quiet"], "--out", "not writable",
                   root=tmp_path)


@pytest.mark.parametrize("grid", ["1", "0", "-3"])
def test_linearize_map_grid_below_two_is_refused(tmp_path, capsys, no_simulation, grid):
    """`coman-drake linearize --map-grid` ≤ 1 is refused naming --map-grid and its minimum 2."""
    assert_refused(capsys, ["linearize", "--map-grid", grid, "--out", str(tmp_path / "o"),
                            "--quiet"], "--map-grid", ">= 2", root=tmp_path)
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("command", [["sysid"], ["stand"]], ids=lambda c: c[0])
def test_missing_scenario_file_is_refused(tmp_path, capsys, no_simulation, command):
    """--scenario naming a file that does not exist is refused naming --scenario and the path."""
    missing = tmp_path / "nope.yaml"
    assert_refused(capsys, [*command, "--scenario", str(missing), "--out", str(tmp_path / "o"),
                            "--quiet"], "--scenario", "nope.yaml", root=tmp_path)
    assert not (tmp_path / "o").exists()


def test_missing_run_yaml_is_refused(tmp_path, capsys, no_simulation):
    """`run FILE.yaml` with a FILE that does not exist is refused naming the file."""
    assert_refused(capsys, ["run", str(tmp_path / "nope.yaml"), "--out", str(tmp_path / "o"),
                            "--quiet"], "experiment", "nope.yaml", "no such scenario file",
                   root=tmp_path)


def test_malformed_yaml_scenario_is_one_line(tmp_path, capsys, no_simulation):
    """A malformed YAML scenario (a multi-line YAML error) is reported on one line."""
    bad = scenario_file(tmp_path, "platform: {roll: [1, 2\n")
    assert_refused(capsys, ["stand", "--scenario", str(bad), "--out", str(tmp_path / "o"),
                            "--quiet"], "--scenario", "malformed YAML", root=tmp_path)


PUSH_AFTER_END = "duration_s: 2.0\npushes:\n  - {start_s: 3.0, duration_s: 0.5}\n"


@pytest.mark.parametrize("command", [["run", "{path}"], ["stand", "--scenario", "{path}"]],
                         ids=["run", "stand"])
def test_push_starting_after_the_run_is_refused(tmp_path, capsys, no_simulation, command):
    """A scenario whose push starts after the run ends is refused naming pushes[0].start_s."""
    path = scenario_file(tmp_path, PUSH_AFTER_END)
    argv = [a.format(path=path) for a in command] + ["--out", str(tmp_path / "o"), "--quiet"]
    assert_refused(capsys, argv, "pushes[0].start_s = 3.0", "accepted range", root=tmp_path)


@pytest.mark.parametrize("command", ["run", "stand"])
def test_duration_that_ends_before_a_push_is_refused(tmp_path, capsys, no_simulation, command):
    """--duration cutting the run before a push starts is refused naming both."""
    path = scenario_file(tmp_path, "duration_s: 5.0\npushes:\n  - {start_s: 3.0, duration_s: 0.5}\n")
    argv = ["run", str(path)] if command == "run" else ["stand", "--scenario", str(path)]
    assert_refused(capsys, [*argv, "--duration", "2", "--out", str(tmp_path / "o"), "--quiet"],
                   "--duration", "pushes[0].start_s = 3.0", root=tmp_path)


def test_duration_that_ends_before_the_event_second_is_refused(tmp_path, capsys, no_simulation):
    """`run exp2 --duration 3`: the release at 2.5 s leaves under 1 s to settle: refused."""
    assert_refused(capsys, ["run", "exp2", "--duration", "3", "--out", str(tmp_path / "o"),
                            "--quiet"], "--duration", "analysis.event_time_s = 2.5",
                   root=tmp_path)


@pytest.mark.parametrize("command", [["run", "{path}"], ["stand", "--scenario", "{path}"]],
                         ids=["run", "stand"])
def test_push_rising_longer_than_it_lasts_is_refused(tmp_path, capsys, no_simulation, command):
    """A ramp push whose rise_s exceeds its duration_s is refused naming pushes[0].rise_s."""
    path = scenario_file(tmp_path, "pushes:\n  - {shape: ramp, duration_s: 2.0, rise_s: 3.0}\n")
    argv = [a.format(path=path) for a in command] + ["--out", str(tmp_path / "o"), "--quiet"]
    assert_refused(capsys, argv, "pushes[0].rise_s = 3.0", "pushes[0].duration_s = 2",
                   root=tmp_path)


@pytest.mark.parametrize("command", [["run", "exp4"], ["stand"]], ids=["run", "stand"])
@pytest.mark.parametrize("duration", ["0", "-1", "nan"])
def test_nonpositive_duration_is_refused(tmp_path, capsys, no_simulation, command, duration):
    """--duration ≤ 0 (or not a number) is refused naming --duration."""
    assert_refused(capsys, [*command, "--duration", duration, "--out", str(tmp_path / "o"),
                            "--quiet"], "--duration", "accepted range (0, inf) s", root=tmp_path)
    assert not (tmp_path / "o").exists()


# ---------------------------------------------------------------------------------------------
# --paper-only: the paper's controller alone.

#: The shortest --duration each experiment accepts (its last push starts before the end, its
#: event ≥ 1 s before it), s.
PAPER_ONLY_S = {"exp1": 14.1, "exp2": 3.5, "exp3": 1.4, "exp4": 0.3}


@pytest.mark.parametrize("name", [
    # exp1 needs 14 s of simulation: a long check (`python -m pytest -m slow`)
    pytest.param(n, marks=pytest.mark.slow) if n == "exp1" else n for n in sorted(PAPER_ONLY_S)])
def test_paper_only_runs_record_the_papers_controller_and_no_extension(tmp_path, name):
    """`run expN --paper-only --no-baseline` writes metrics.json with ``"controller": "paper"``
    and ``"extensions": []`` (and no baseline), and the scenario it ran with no extension on.
    """
    assert cli.main(["run", name, "--paper-only", "--duration", str(PAPER_ONLY_S[name]),
                     "--no-baseline", "--out", str(tmp_path), "--quiet"]) == 0
    m = json.loads((tmp_path / "metrics.json").read_text())
    assert m["controller"] == "paper" and m["extensions"] == []
    assert "baseline" not in m and m["duration_s"] == pytest.approx(PAPER_ONLY_S[name], abs=0.01)
    ran = LoadScenario(tmp_path / "scenario.yaml")
    assert ran.controller.extensions == [] and ran.controller.ActiveExtensions() == ()


def test_a_run_records_the_extensions_it_ran_with(tmp_path):
    """Without --paper-only the metrics record the shipped scenario's extensions (exp4: the
    standing preset, in the registry's order).
    """
    assert cli.main(["run", "exp4", "--duration", "0.3", "--no-baseline", "--out", str(tmp_path),
                     "--quiet"]) == 0
    m = json.loads((tmp_path / "metrics.json").read_text())
    assert m["controller"] == "paper"
    assert m["extensions"] == ["imu_latency_compensation", "sag_compensation"]


def test_ctrl_c_ends_a_command_in_one_line_with_exit_code_130(monkeypatch, capsys):
    """Ctrl-C (KeyboardInterrupt) is no traceback: one line saying what is kept, exit 130."""
    def interrupted(args):
        raise KeyboardInterrupt

    monkeypatch.setattr(single, "cmd_stand", interrupted)
    import argparse
    real = argparse.ArgumentParser.parse_args

    def parse(self, argv=None, namespace=None):
        args = real(self, argv, namespace)
        if getattr(args, "command", None) == "stand":
            args.func = interrupted
        return args

    monkeypatch.setattr(argparse.ArgumentParser, "parse_args", parse)
    assert cli.main(["stand", "--duration", "0.1", "--out", "/tmp/never_written", "--quiet"]) == 130
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "interrupted; what finished is kept" in err[0]
