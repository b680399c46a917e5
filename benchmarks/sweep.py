#!/usr/bin/env python3
"""Sweep throughput: runs per minute with 1 and with 2 Dask workers, in one run.

The same small sweep (exp4, ``--runs`` values of the pitch amplitude, ``--duration`` s each) runs
twice on a LocalCluster of worker processes bound to 127.0.0.1: with 1 worker, then with 2. Each
worker is started before the clock starts (imports and Drake load excluded); each run builds its
own diagram (included: that is what a sweep pays per run). Prints runs per minute, their ratio
(target ≥ 1.8 on 2 cores) and the peak memory (max RSS) of each worker.

Beside it, the machine's own ceiling: the same runs on a plain process pool (``multiprocessing``,
1 then 2 processes, warmed the same way, no Dask), whose ratio is what two processes achieve
side by side on this machine (shared caches, memory bandwidth, the hypervisor); Dask's own cost
is the gap between the two ratios.

    python benchmarks/sweep.py --runs 6 --duration 3
"""

import argparse
import resource
import sys
import tempfile
import time


def _PeakMB():
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def _Warm():
    import coman_drake.runs.experiments  # noqa: F401 (imports Drake and the package)
    return True


def Measure(workers, runs, duration_s):
    """(runs per minute, peak MB per worker) for ``workers`` local worker processes."""
    from distributed import Client, LocalCluster

    from coman_drake.runs.sweep import ParseSweepSpec, RunSweep

    values = ", ".join(f"{1.0 + i:.1f}" for i in range(runs))
    spec = ParseSweepSpec(f"base: exp4\nduration_s: {duration_s}\n"
                          f"axes: {{platform.pitch.amplitude_deg: [{values}]}}\n")
    with LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                      host="127.0.0.1", dashboard_address=None) as cluster, \
            Client(cluster) as client, tempfile.TemporaryDirectory() as out:
        client.run(_Warm)
        t0 = time.perf_counter()
        summary = RunSweep(spec, out, scheduler=cluster.scheduler_address)
        wall = time.perf_counter() - t0
        if summary["failed"]:
            raise RuntimeError(f"{summary['failed']} runs failed")
        peaks = sorted(client.run(_PeakMB).values())
    return runs / wall * 60.0, peaks


def _PoolRun(amplitude_deg, duration_s):
    """One run of the sweep's (exp4, pitch amplitude ``amplitude_deg``), built and simulated."""
    from coman_drake.runs.experiments import LoadExperiment, RunExperiment
    scenario = LoadExperiment("exp4")
    scenario.duration_s = duration_s
    scenario.platform.pitch.amplitude_deg = amplitude_deg
    return RunExperiment(scenario)[0]["fell"]


def MeasurePool(processes, runs, duration_s):
    """Runs per minute of the same runs on a plain pool of ``processes`` processes (no Dask)."""
    import functools
    import multiprocessing

    amplitudes = [1.0 + i for i in range(runs)]
    with multiprocessing.get_context("spawn").Pool(processes, initializer=_Warm) as pool:
        pool.map(abs, range(processes), chunksize=1)  # every process started and warmed
        t0 = time.perf_counter()
        pool.map(functools.partial(_PoolRun, duration_s=duration_s), amplitudes, chunksize=1)
        wall = time.perf_counter() - t0
    return runs / wall * 60.0


def main():
    """Measures 1 and 2 workers and prints the comparison."""
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--runs", type=int, default=6, help="runs per measurement (default 6)")
    ap.add_argument("--duration", type=float, default=3.0, help="simulated s per run (default 3)")
    args = ap.parse_args()
    if args.runs < 2 or not args.duration > 0:
        ap.error("--runs must be >= 2 and --duration > 0")
    one, peak1 = Measure(1, args.runs, args.duration)
    two, peak2 = Measure(2, args.runs, args.duration)
    print(f"exp4 sweep of {args.runs} runs of {args.duration:g} s (each run builds its diagram)")
    print(f"  1 worker:  {one:6.2f} runs/min   peak memory per worker {peak1[0]:.0f} MB")
    print(f"  2 workers: {two:6.2f} runs/min   peak memory per worker "
          f"{', '.join(f'{p:.0f}' for p in peak2)} MB")
    print(f"  ratio 2 / 1 workers: {two / one:.2f} (target >= 1.8)")
    pool_one = MeasurePool(1, args.runs, args.duration)
    pool_two = MeasurePool(2, args.runs, args.duration)
    print(f"  the machine's ceiling, the same runs on a plain process pool (no Dask): 1 process "
          f"{pool_one:.2f}, 2 processes {pool_two:.2f} runs/min, ratio {pool_two / pool_one:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
