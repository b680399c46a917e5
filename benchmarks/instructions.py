#!/usr/bin/env python3
"""Instructions per tick of the real-time cases, counted by valgrind's callgrind: a figure that
does not drift with the machine.

The wall-clock ratios of ``benchmarks/realtime.py`` move by tens of percent between runs on a
shared virtual machine (a case that adds work to the bare plant has been measured faster than
it). Instructions do not: callgrind counts the same total for the same binary and inputs
whatever else the machine does. Each case of ``realtime.py`` (``--case``) runs twice under
callgrind, for ``--short`` and ``--long`` simulated seconds, counting only inside
``Simulator::AdvanceTo``; the difference of the two counts over the difference of the ticks is
the case's instructions per steady-state tick (the first ticks' one-off work — the compiled
kernels' loading, the first contact solves — is in both runs and cancels; a first short run
compiles the kernels for valgrind's CPU, whose numba cache is not the machine's). Ratios are to each
case's own bare plant, as in ``realtime.py``.

An instruction is not a unit of time: the closed loop's Python runs on cold caches at a lower
rate of instructions per cycle than the plant's C++ (``benchmarks/blocks.py --cold``), so its
wall-clock ratio is lower than its instruction ratio. The count is for telling whether a change
made a case do less work, not for the real-time factor.

    python benchmarks/instructions.py              # every case, 2 processes at a time
    python benchmarks/instructions.py --cases bare,closed

Needs valgrind on the PATH. Each run starts Python and Drake under valgrind (about 2 min).
"""

import argparse
import concurrent.futures
import os
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

from realtime import BARE_OF, DEFAULT_CASES, LABELS, MIN_DURATION_S  # noqa: E402

PERIOD_S = 0.001
#: The cases whose systems run the compiled kernels (the others are the plant alone).
KERNEL_CASES = {"loop", "closed", "closed_hydro"}


def _Count(case, duration_s, folder) -> int:
    """Instructions executed inside ``Simulator::AdvanceTo`` by one run of ``case``."""
    out = Path(folder) / f"callgrind.{case}.{duration_s:g}.out"
    command = ["valgrind", "--tool=callgrind", f"--callgrind-out-file={out}",
               "--collect-atstart=no", "--toggle-collect=*Simulator*AdvanceTo*",
               sys.executable, str(HERE / "realtime.py"), "--case", case,
               "--duration", f"{duration_s:g}"]
    env = dict(os.environ, PYTHONHASHSEED="0")  # the same dict orders in every run
    run = subprocess.run(command, capture_output=True, text=True, env=env)
    if run.returncode != 0:
        raise RuntimeError(f"{case} ({duration_s:g} s): {run.stderr.strip().splitlines()[-3:]}")
    match = re.search(r"^(?:summary|totals): (\d+)", out.read_text(errors="replace"), re.M)
    if match is None:
        raise RuntimeError(f"{case}: no instruction total in {out}")
    return int(match.group(1))


def Measure(cases, short_s, long_s, processes=2, progress=None) -> dict:
    """Per case: both counts and the instructions per steady-state tick."""
    ticks = round((long_s - short_s) / PERIOD_S)
    jobs = [(case, d) for case in cases for d in (short_s, long_s)]
    counts = {}
    with tempfile.TemporaryDirectory() as folder, \
            concurrent.futures.ThreadPoolExecutor(processes) as pool:
        if set(cases) & KERNEL_CASES:
            # The compiled kernels' numba cache is per CPU, and valgrind's CPU is not the
            # machine's: one short run first compiles them for it, so that no counted run
            # compiles (two runs compiling side by side would not count the same).
            _Count("closed", MIN_DURATION_S, folder)
            if progress:
                progress("  the kernels' cache warmed for valgrind's CPU")
        futures = {pool.submit(_Count, case, d, folder): (case, d) for case, d in jobs}
        for future in concurrent.futures.as_completed(futures):
            counts[futures[future]] = future.result()
            if progress:
                case, d = futures[future]
                progress(f"  {case} ({d:g} s): {counts[(case, d)]:,} instructions")
    result = {}
    for case in cases:
        a, b = counts[(case, short_s)], counts[(case, long_s)]
        result[case] = {"instructions_short": a, "instructions_long": b,
                        "per_tick": (b - a) / ticks}
    for case, bare in BARE_OF.items():
        if case in result and bare in result:
            result[case]["ratio"] = result[bare]["per_tick"] / result[case]["per_tick"]
    return result


def main():
    """Counts every case and prints the comparison."""
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--cases", default=",".join(DEFAULT_CASES),
                    help=f"comma-separated cases of realtime.py (default: "
                         f"{','.join(DEFAULT_CASES)})")
    ap.add_argument("--short", type=float, default=0.1, help="the short run, s (default 0.1)")
    ap.add_argument("--long", type=float, default=0.3, help="the long run, s (default 0.3)")
    ap.add_argument("--processes", type=int, default=2,
                    help="valgrind runs at a time (default 2; counts do not depend on it)")
    args = ap.parse_args()
    cases = [c.strip() for c in args.cases.split(",") if c.strip()]
    unknown = [c for c in cases if c not in LABELS]
    if unknown:
        ap.error(f"--cases {unknown}: accepted {list(LABELS)}")
    if not MIN_DURATION_S <= args.short < args.long:
        ap.error(f"--short {args.short}, --long {args.long}: need {MIN_DURATION_S} <= short < "
                 "long (s)")
    if args.processes < 1:
        ap.error(f"--processes {args.processes}: accepted an integer >= 1")
    if shutil.which("valgrind") is None:
        ap.error("valgrind is not on the PATH")
    result = Measure(cases, args.short, args.long, args.processes,
                     progress=lambda m: print(m, file=sys.stderr, flush=True))
    ticks = round((args.long - args.short) / PERIOD_S)
    print(f"instructions per tick inside Simulator::AdvanceTo (callgrind), from runs of "
          f"{args.short:g} and {args.long:g} s ({ticks} ticks apart)")
    print(f"  {'case':44s} {'per tick':>12s} {'bare / case':>12s}")
    for case in cases:
        r = result[case]
        ratio = f"{r['ratio']:12.2f}" if "ratio" in r else f"{'1':>12s}"
        print(f"  {LABELS[case]:44s} {r['per_tick']:12,.0f} {ratio}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
