"""The golden metrics: every shipped experiment (with its paper baseline) and a few sweep, sensing
and walking cases, pinned so that a change of form can be shown to leave the physics unchanged.

    python tests/golden/golden_metrics.py --write [--workers 2]   # (re)pin tests/golden/metrics.json
    python tests/golden/golden_metrics.py --check [--workers 2]   # compare a fresh run with the pin

A check compares outcomes exactly (``fell``, ``diverged``, ``steps``, ``settled``, ...), event times
(``*_time_s``) within one control tick, and every other number to a relative 1e-6 (absolute 1e-9
near zero). Timings (``realtime_factor``, wall times) are not pinned. The same comparison backs the
slow test ``tests/test_golden.py``.
"""

import argparse
import concurrent.futures
import json
import math
import multiprocessing
import sys
import time
from pathlib import Path

GOLDEN = Path(__file__).resolve().parent / "metrics.json"
#: The short pin: the same experiments cut to ``SHORT_DURATION_S`` (checked by the fast test suite).
GOLDEN_SHORT = Path(__file__).resolve().parent / "metrics_short.json"
SHORT_DURATION_S = 2.0
#: Keys never pinned: they measure the machine, not the physics.
UNPINNED = ("realtime_factor", "wall_time_s", "wall_s")
#: Keys a run may report beyond the pin (what the metrics name, not what the plant did).
ADDED_KEYS = ("controller", "extensions")
#: Keys that are event times: equal within one control tick.
TIME_TOLERANCE_S = 1e-3 + 1e-9
REL_TOLERANCE = 1e-6
ABS_TOLERANCE = 1e-9

#: Sweep cases: (spec, {swept field: value} subset that picks the point, seed, baseline).
SWEEP_CASES = (
    ("push_recovery", {"platform.pitch.target_deg": 10.0, "pushes[0].force_N[0]": -80.0,
                       "pushes[0].force_N[1]": 0.0}, 0, None),
    ("push_recovery", {"platform.pitch.target_deg": 10.0, "pushes[0].force_N[0]": -80.0,
                       "pushes[0].force_N[1]": 0.0}, 0, "no_stabilizer"),
    ("slope_amplitude_frequency", {"platform.pitch.amplitude_deg": 10.0,
                                   "platform.pitch.frequency_hz": 0.35}, 0, None),
    ("model_uncertainty", {}, 3, None),
    ("walking_train_constant", {}, 0, None),
    ("walking_train_constant", {}, 0, "no_stabilizer"),
    ("walking_train_ramp", {}, 1, None),
    ("walking_train_sinusoid", {}, 3, None),
)


def Cases(short: bool = False) -> list:
    """Every golden case as (key, description) — the work list of :func:`RunCase`; with
    ``short``, the experiments and their baselines cut to ``SHORT_DURATION_S``.
    """
    from coman_drake.runs.experiments import EXPERIMENTS

    if short:
        return [(key, dict(case, duration_s=SHORT_DURATION_S)) for key, case in Cases()
                if case["kind"] == "experiment" and "sensing" not in case] + [
            ("exp4/sensing-coman", {"kind": "experiment", "name": "exp4", "baseline": None,
                                    "sensing": "coman", "duration_s": SHORT_DURATION_S})]
    cases = []
    for name, (_, baseline) in EXPERIMENTS.items():
        cases.append((f"{name}", {"kind": "experiment", "name": name, "baseline": None}))
        cases.append((f"{name}/{baseline}", {"kind": "experiment", "name": name,
                                             "baseline": baseline}))
    # The robot's own sensing (noise, quantisation, delays), seeded.
    cases.append(("exp2/sensing-coman", {"kind": "experiment", "name": "exp2", "baseline": None,
                                         "sensing": "coman"}))
    cases.append(("exp4/sensing-coman-10s", {"kind": "experiment", "name": "exp4",
                                             "baseline": None, "sensing": "coman",
                                             "duration_s": 10.0}))
    for spec, pick, seed, baseline in SWEEP_CASES:
        key = f"{spec}/seed{seed}/{baseline or 'stabilised'}" + "".join(
            f"/{k}={v:g}" for k, v in pick.items())
        cases.append((key, {"kind": "sweep", "spec": spec, "pick": pick, "seed": seed,
                            "baseline": baseline}))
    return cases


def _Scenario(case: dict):
    import dataclasses

    from coman_drake.runs.experiments import ApplyBaseline, LoadExperiment
    from coman_drake.runs.sweep import SWEEP_DIR, ExpandSweep, ParseSweepSpec

    if case["kind"] == "experiment":
        scenario = LoadExperiment(case["name"])
        if case.get("duration_s"):
            scenario.duration_s = end = case["duration_s"]
            # What no longer fits the shorter run leaves it (as `coman-drake sweep --dry-run`).
            scenario.pushes = [p for p in scenario.pushes if p.start_s < end]
            if scenario.analysis.event_time_s > end - 1.0:
                scenario.analysis.event_time_s = -1.0
        if case.get("sensing"):
            scenario.sensing = dataclasses.replace(scenario.sensing, preset=case["sensing"])
        if case["baseline"]:
            scenario = ApplyBaseline(scenario, case["baseline"])
        return scenario.validate()
    runs = ExpandSweep(ParseSweepSpec(SWEEP_DIR / f"{case['spec']}.yaml"))
    for run in runs:
        if run.seed == case["seed"] and run.baseline == case["baseline"] and all(
                math.isclose(run.values[k], v) for k, v in case["pick"].items()):
            return run.scenario
    raise LookupError(f"no run of {case['spec']} matches {case}")


def RunCase(item):
    """Runs one golden case; returns (key, metrics) with the unpinned keys removed."""
    key, case = item
    from coman_drake.runs.experiments import RunExperiment

    t0 = time.perf_counter()
    metrics, _ = RunExperiment(_Scenario(case))
    return key, _Pinned(metrics), time.perf_counter() - t0


def _Pinned(value):
    if isinstance(value, dict):
        return {k: _Pinned(v) for k, v in value.items() if k not in UNPINNED}
    if isinstance(value, (list, tuple)):
        return [_Pinned(v) for v in value]
    if hasattr(value, "item"):  # numpy scalars
        return value.item()
    return value


def Compare(expected, actual, path="") -> list:
    """The differences between two pinned metrics trees, as readable lines (empty: they agree)."""
    out = []
    if isinstance(expected, dict) and isinstance(actual, dict):
        for k in sorted(set(expected) | set(actual)):
            if k in UNPINNED:
                continue
            sub = f"{path}.{k}" if path else k
            if k not in actual:
                out.append(f"{sub}: missing (expected {expected[k]!r})")
            elif k not in expected:
                if k not in ADDED_KEYS:
                    out.append(f"{sub}: new key ({actual[k]!r})")
            else:
                out += Compare(expected[k], actual[k], sub)
        return out
    if isinstance(expected, list) and isinstance(actual, list):
        if len(expected) != len(actual):
            return [f"{path}: length {len(actual)} (expected {len(expected)})"]
        for i, (e, a) in enumerate(zip(expected, actual)):
            out += Compare(e, a, f"{path}[{i}]")
        return out
    if isinstance(expected, bool) or isinstance(actual, bool) or isinstance(expected, str) \
            or expected is None or actual is None:
        return [] if expected == actual else [f"{path}: {actual!r} (expected {expected!r})"]
    if isinstance(expected, int) and isinstance(actual, int):
        return [] if expected == actual else [f"{path}: {actual} (expected {expected})"]
    e, a = float(expected), float(actual)
    leaf = path.rsplit(".", 1)[-1]
    if "time" in leaf and leaf.endswith("_s"):  # an event time: within one tick
        ok = abs(a - e) <= TIME_TOLERANCE_S
    else:
        ok = math.isclose(a, e, rel_tol=REL_TOLERANCE, abs_tol=ABS_TOLERANCE)
    return [] if ok else [f"{path}: {a!r} (expected {e!r}, relative "
                          f"{abs(a - e) / max(abs(e), 1e-300):.2g})"]


def RunAll(workers: int, only=None, progress=print, short: bool = False) -> dict:
    """Runs every case (or those whose key contains one of ``only``) on ``workers`` processes."""
    cases = [c for c in Cases(short) if not only or any(o in c[0] for o in only)]
    results = {}
    context = multiprocessing.get_context("spawn")
    with concurrent.futures.ProcessPoolExecutor(workers, mp_context=context) as pool:
        for key, metrics, wall in pool.map(RunCase, cases):
            results[key] = metrics
            progress(f"{len(results)}/{len(cases)} {key}: fell={metrics.get('fell')} "
                     f"({wall:.0f} s)")
    return results


def main(argv=None) -> int:
    """Writes or checks the pin (exit code 1 when a check finds a difference)."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    mode = parser.add_mutually_exclusive_group(required=True)
    mode.add_argument("--write", action="store_true", help="run every case and write the pin")
    mode.add_argument("--check", action="store_true", help="run every case and compare")
    parser.add_argument("--workers", type=int, default=2, help="processes (default 2)")
    parser.add_argument("--only", nargs="*", help="only the cases whose key contains one of these")
    parser.add_argument("--short", action="store_true",
                        help=f"the short pin: experiments cut to {SHORT_DURATION_S:g} s")
    args = parser.parse_args(argv)
    golden = GOLDEN_SHORT if args.short else GOLDEN
    results = RunAll(args.workers, args.only, lambda m: print(m, file=sys.stderr, flush=True),
                     args.short)
    if args.write:
        pinned = json.loads(golden.read_text()) if golden.is_file() and args.only else {}
        pinned.update(results)
        golden.write_text(json.dumps(pinned, indent=1, sort_keys=True) + "\n")
        print(f"wrote {len(results)} cases to {golden}")
        return 0
    pinned = json.loads(golden.read_text())
    failures = 0
    for key, metrics in results.items():
        diff = Compare(pinned.get(key, {}), metrics) if key in pinned else ["not pinned"]
        if diff:
            failures += 1
            print(f"{key}:\n  " + "\n  ".join(diff))
    print(f"{len(results) - failures} of {len(results)} cases agree with the pin")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
