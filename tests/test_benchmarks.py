"""The speed benchmark's plumbing (benchmarks/realtime.py): its cases run and report; no time is
asserted (the figures are the benchmark's, measured side by side in one run).
"""

import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def test_realtime_reports_every_case_with_its_ratio_to_its_own_bare_plant(tmp_path):
    """Three cases, one short repeat: each a wall and a CPU real-time factor and a peak memory;
    a probe's ratios are to the bare plant; the F/T reactions' cost is the difference of the two
    probes' ticks; a bad case is refused naming the accepted ones.
    """
    out = tmp_path / "realtime.json"
    run = subprocess.run([sys.executable, str(ROOT / "benchmarks" / "realtime.py"), "--duration",
                          "0.05", "--repeats", "1", "--cases", "bare,bare_probe,bare_ft",
                          "--json", str(out)],
                         capture_output=True, text=True, cwd=ROOT, timeout=600)
    assert run.returncode == 0, run.stderr
    result = json.loads(out.read_text())
    for case in ("bare", "bare_probe", "bare_ft"):
        assert result[case]["rtf_wall"] > 0 and result[case]["rtf_cpu"] > 0
        assert result[case]["peak_memory_MB"] > 50 and len(result[case]["runs"]) == 1
    for case in ("bare_probe", "bare_ft"):
        assert result[case]["ratio_rtf_wall"] == result[case]["rtf_wall"] / result["bare"]["rtf_wall"]
    ticks_us = {c: 1e3 / result[c]["rtf_wall"] for c in ("bare_probe", "bare_ft")}
    assert result["bare_ft"]["reactions_us_per_tick"] == ticks_us["bare_ft"] - ticks_us["bare_probe"]
    assert "bare_ft: the F/T reactions cost" in run.stdout
    bad = subprocess.run([sys.executable, str(ROOT / "benchmarks" / "realtime.py"), "--cases",
                          "fast"], capture_output=True, text=True, cwd=ROOT, timeout=120)
    assert bad.returncode == 2 and "bare_hydro" in bad.stderr


@pytest.mark.slow  # a long check (a pool of two processes): `python -m pytest -m slow`
def test_sweep_benchmark_pool_runs_the_sweep_runs(monkeypatch):
    """The plain process pool beside Dask (benchmarks/sweep.py) runs the sweep's runs in warmed
    processes and reports a rate in runs per minute.
    """
    monkeypatch.syspath_prepend(str(ROOT / "benchmarks"))
    import sweep

    assert sweep._PoolRun(2.0, 0.02) is False  # one run: exp4 at 2° pitch, 20 ms, stands
    rate = sweep.MeasurePool(2, 2, 0.02)
    assert 0.0 < rate < 2 / (0.02 / 60.0)  # runs per minute, each run at least its 20 ms


@pytest.mark.slow  # a long check (two runs under valgrind, ~2 min): `python -m pytest -m slow`
def test_instruction_counts_are_per_steady_tick():
    """benchmarks/instructions.py counts a case twice under callgrind and reports the
    difference per tick; the count is the same in two runs (it does not drift).
    """
    if shutil.which("valgrind") is None:
        pytest.skip("valgrind is not on the PATH")
    runs = [subprocess.run([sys.executable, str(ROOT / "benchmarks" / "instructions.py"),
                            "--cases", "bare", "--short", "0.05", "--long", "0.07"],
                           capture_output=True, text=True, cwd=ROOT, timeout=1800)
            for _ in range(2)]
    for run in runs:
        assert run.returncode == 0, run.stderr
    lines = [next(line for line in run.stdout.splitlines() if "bare plant, point" in line)
             for run in runs]
    per_tick = [float(line.split()[-2].replace(",", "")) for line in lines]
    assert per_tick[0] > 1e5  # a plant step is hundreds of thousands of instructions
    assert abs(per_tick[0] - per_tick[1]) < 0.01 * per_tick[0]
