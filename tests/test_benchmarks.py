"""The speed benchmark's plumbing (benchmarks/realtime.py): its cases run and report; no time is
asserted (the figures are the benchmark's, measured side by side in one run).
"""

import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_realtime_reports_every_case_with_its_ratio_to_its_own_bare_plant(tmp_path):
    """Four cases, one short repeat: each a wall and a CPU real-time factor and a peak memory;
    the loop's ratios are to the bare plant; the F/T probe's cost is the difference of the two
    probes' ticks; a bad case is refused naming the accepted ones.
    """
    out = tmp_path / "realtime.json"
    run = subprocess.run([sys.executable, str(ROOT / "benchmarks" / "realtime.py"), "--duration",
                          "0.05", "--repeats", "1", "--cases", "bare,loop,bare_probe,bare_ft", "--json", str(out)],
                         capture_output=True, text=True, cwd=ROOT, timeout=600)
    assert run.returncode == 0, run.stderr
    result = json.loads(out.read_text())
    for case in ("bare", "loop"):
        assert result[case]["rtf_wall"] > 0 and result[case]["rtf_cpu"] > 0
        assert result[case]["peak_memory_MB"] > 50 and len(result[case]["runs"]) == 1
    assert result["loop"]["ratio_rtf_wall"] == result["loop"]["rtf_wall"] / result["bare"]["rtf_wall"]
    assert "loop / bare" in run.stdout
    ticks_us = {c: 1e3 / result[c]["rtf_wall"] for c in ("bare_probe", "bare_ft")}
    assert result["bare_ft"]["reactions_us_per_tick"] == ticks_us["bare_ft"] - ticks_us["bare_probe"]
    assert "bare_ft: the F/T reactions cost" in run.stdout
    bad = subprocess.run([sys.executable, str(ROOT / "benchmarks" / "realtime.py"), "--cases",
                          "fast"], capture_output=True, text=True, cwd=ROOT, timeout=120)
    assert bad.returncode == 2 and "bare_hydro" in bad.stderr
