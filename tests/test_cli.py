import json
import subprocess
import sys

from coman_drake import cli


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


def test_linearize_writes_json_and_maps(tmp_path):
    """`coman-drake linearize` writes linearization.json with the issue's keys and both maps."""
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
    for axis in ("x", "y"):
        assert (tmp_path / f"stability_maps_{axis}.png").stat().st_size > 10_000
