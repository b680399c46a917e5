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


def _Pid(_):
    """This process's id, after a short wait (so that every process of a pool takes a task)."""
    import os
    time.sleep(0.2)
    return os.getpid()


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
        # Every process started and warmed (its initializer has run once it answers a task).
        while len(set(pool.map(_Pid, range(4 * processes), chunksize=1))) < processes:
            pass
        t0 = time.perf_counter()
        pool.map(functools.partial(_PoolRun, duration_s=duration_s), amplitudes, chunksize=1)
        wall = time.perf_counter() - t0
    return runs / wall * 60.0


def MeasureAll(runs, duration_s, repeats, pool=True, progress=None) -> dict:
    """``repeats`` rounds, each 1 then 2 Dask workers (and, with ``pool``, 1 then 2 pool
    processes): per configuration the rates of every round and their median, and the median of
    the rounds' ratios (each ratio from two measurements minutes apart at most: the machine's
    speed drifts more than that between rounds).
    """
    import statistics

    rounds = []
    for k in range(repeats):
        one, peak1 = Measure(1, runs, duration_s)
        two, peak2 = Measure(2, runs, duration_s)
        row = {"dask_1": one, "dask_2": two, "peak_1_MB": peak1, "peak_2_MB": peak2}
        if pool:
            row.update(pool_1=MeasurePool(1, runs, duration_s),
                       pool_2=MeasurePool(2, runs, duration_s))
        rounds.append(row)
        if progress:
            progress(f"  round {k + 1}/{repeats}: Dask {one:.2f} / {two:.2f} runs/min"
                     + (f", pool {row['pool_1']:.2f} / {row['pool_2']:.2f}" if pool else ""))
    result = {"rounds": rounds}
    for kind in ("dask", "pool") if pool else ("dask",):
        for n in (1, 2):
            result[f"{kind}_{n}"] = statistics.median(r[f"{kind}_{n}"] for r in rounds)
        result[f"{kind}_ratio"] = statistics.median(r[f"{kind}_2"] / r[f"{kind}_1"]
                                                    for r in rounds)
    return result


def main():
    """Measures 1 and 2 workers and prints the comparison."""
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--runs", type=int, default=6, help="runs per measurement (default 6)")
    ap.add_argument("--duration", type=float, default=3.0, help="simulated s per run (default 3)")
    ap.add_argument("--repeats", type=int, default=3,
                    help="rounds of (1 worker, 2 workers), the medians reported (default 3)")
    args = ap.parse_args()
    if args.runs < 2 or not args.duration > 0 or args.repeats < 1:
        ap.error("--runs must be >= 2, --duration > 0 and --repeats >= 1")
    r = MeasureAll(args.runs, args.duration, args.repeats,
                   progress=lambda m: print(m, file=sys.stderr, flush=True))
    last = r["rounds"][-1]
    print(f"exp4 sweep of {args.runs} runs of {args.duration:g} s (each run builds its diagram); "
          f"median of {args.repeats} rounds")
    print(f"  1 worker:  {r['dask_1']:6.2f} runs/min   peak memory per worker "
          f"{last['peak_1_MB'][0]:.0f} MB")
    print(f"  2 workers: {r['dask_2']:6.2f} runs/min   peak memory per worker "
          f"{', '.join(f'{p:.0f}' for p in last['peak_2_MB'])} MB")
    ratios = {kind: ", ".join(f"{x[kind + '_2'] / x[kind + '_1']:.2f}" for x in r["rounds"])
              for kind in ("dask", "pool")}
    print(f"  ratio 2 / 1 workers: {r['dask_ratio']:.2f} (target >= 1.8; the rounds' ratios "
          f"{ratios['dask']})")
    print(f"  the same runs on a plain process pool (no Dask): 1 process {r['pool_1']:.2f}, "
          f"2 processes {r['pool_2']:.2f} runs/min, ratio {r['pool_ratio']:.2f} (the rounds' "
          f"{ratios['pool']})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
