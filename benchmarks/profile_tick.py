#!/usr/bin/env python3
"""Where a closed-loop tick goes: a profile of Experiment IV.

Four measurements of exp4 (point contact) for ``--duration`` s each, in this process:

1. **Variants by difference** (plain wall time per 1 ms tick, no instrumentation): the closed
   loop alone (``MakeStabilizationDiagram`` + ``Simulator``), with the fall monitor, with the
   loggers, and ``RunExperiment`` (both, plus the metrics). The differences are what the
   monitor and the loggers cost.
2. **Per system and callback** (instrumented): every Python callback the C++ makes — an output
   port's calc, a cache entry's calc, a discrete update, the monitor — is wrapped with a timer
   that subtracts the nested callbacks it triggers (a block's tick reads its inputs, which runs
   the upstream blocks' ticks). The table gives calls and exclusive µs per tick for each
   (system, callback): the Python↔C++ crossings one by one. The rest of the tick — the
   plant and its contact solve, the event dispatch, the C++ primitives, the loggers — is the
   wall time minus the sum of those.
3. **Python function calls per tick** (``cProfile``, whose own overhead is not in 1-2).

    python benchmarks/profile_tick.py --duration 10
"""

import argparse
import cProfile
import pstats
import sys
import time
from collections import defaultdict

PERIOD_S = 0.001


def _Scenario(duration_s):
    from coman_drake.runs.experiments import LoadExperiment
    sc = LoadExperiment("exp4")
    sc.duration_s = duration_s
    return sc


def _Variant(duration_s, monitor: bool, loggers: bool) -> float:
    """Wall time (s) of the exp4 closed loop with or without the monitor and the loggers."""
    from pydrake.systems.analysis import Simulator
    from pydrake.systems.primitives import LogVectorOutput, Multiplexer

    from coman_drake.diagram import MakeStabilizationDiagram, SetInitialState
    from coman_drake.runs.experiments import LOGGED
    from coman_drake.runs.monitor import ComOutsideSupport, FallCriteria, FallMonitor

    sc = _Scenario(duration_s)
    built = {}

    def prebuild(builder, parts):
        built["parts"] = parts
        if loggers:  # as RunExperiment logs: the sensors' Demultiplexer ports, one logger
            systems = parts.systems()
            ports = [parts.coman.sensor(port) if sys_name == "sensors" else
                     systems[sys_name].GetOutputPort(port) for sys_name, port in LOGGED]
            mux = builder.AddSystem(Multiplexer([p.size() for p in ports]))
            for i, port in enumerate(ports):
                builder.Connect(port, mux.get_input_port(i))
            LogVectorOutput(mux.get_output_port(), builder, sc.analysis.log_period_s)

    diagram = MakeStabilizationDiagram(sc, prebuild=prebuild)
    context = diagram.CreateDefaultContext()
    SetInitialState(diagram, context, sc)
    simulator = Simulator(diagram, context)
    if monitor:
        sensors = built["parts"].coman.sensors
        simulator.set_monitor(FallMonitor(diagram, sensors, FallCriteria(), ComOutsideSupport(
            sensors, sc.analysis.contact_force_min_N, sc.analysis.com_outside_fall_s)))
    simulator.Initialize()
    t0 = time.perf_counter()
    simulator.AdvanceTo(duration_s)
    return time.perf_counter() - t0


def _RunExperiment(duration_s) -> float:
    from coman_drake.runs.experiments import RunExperiment
    t0 = time.perf_counter()
    metrics, _ = RunExperiment(_Scenario(duration_s))
    if metrics["fell"] or metrics["diverged"]:
        raise RuntimeError("exp4 did not run to its end")
    return time.perf_counter() - t0


class _ExclusiveTimer:
    """Wraps callbacks; accumulates calls and exclusive wall time per label."""

    def __init__(self):
        self.stack = []
        self.exclusive_s = defaultdict(float)
        self.calls = defaultdict(int)

    def Wrap(self, label, f):
        def wrapped(*args, **kwargs):
            t0 = time.perf_counter()
            self.stack.append(0.0)
            try:
                return f(*args, **kwargs)
            finally:
                elapsed = time.perf_counter() - t0
                nested = self.stack.pop()
                key = label()
                self.exclusive_s[key] += elapsed - nested
                self.calls[key] += 1
                if self.stack:
                    self.stack[-1] += elapsed
        return wrapped


def _Instrument(timer):
    """Patches the callback-declaring methods so every Python callback is timed."""
    import pydrake.systems.framework as framework
    from pydrake.systems.framework import LeafSystem

    import coman_drake
    from coman_drake.runs import monitor as monitor_module

    def Name(system, what):
        return lambda: (system.get_name(), what)

    def Patch(method, calc_index, calc_kw, what):
        original = getattr(LeafSystem, method)

        def patched(self, *args, **kwargs):
            args = list(args)
            label = Name(self, f"{what} {args[0] if args and isinstance(args[0], str) else ''}")
            if len(args) > calc_index:
                args[calc_index] = timer.Wrap(label, args[calc_index])
            elif calc_kw in kwargs:
                kwargs[calc_kw] = timer.Wrap(label, kwargs[calc_kw])
            return original(self, *args, **kwargs)
        setattr(LeafSystem, method, patched)

    Patch("DeclareVectorOutputPort", 2, "calc", "output")
    Patch("DeclareAbstractOutputPort", 2, "calc", "output")
    Patch("DeclarePeriodicDiscreteUpdateEvent", 2, "update", "update")
    original_producer = framework.ValueProducer

    def Producer(*args, allocate=None, calc=None, **kwargs):
        # The system is not known here: the label is the calc's owner (a block's tick).
        owner = getattr(calc, "__qualname__", "cache")
        module = getattr(calc, "__module__", "")
        return original_producer(allocate=allocate, calc=timer.Wrap(
            lambda: (module.rsplit(".", 1)[-1], f"cache {owner}"), calc))
    for name, module in list(sys.modules.items()):
        if name.startswith("coman_drake") and getattr(module, "ValueProducer", None) is \
                original_producer:
            module.ValueProducer = Producer
    from coman_drake._internal import systems as internal
    original_tick_cache = internal.DeclareTickCache

    def TickCache(system, name, size, calc, T=float):
        return original_tick_cache(system, name, size, timer.Wrap(
            Name(system, f"tick {name}"), calc), T)
    for name, module in list(sys.modules.items()):
        if name.startswith("coman_drake") and getattr(module, "DeclareTickCache", None) is \
                original_tick_cache:
            module.DeclareTickCache = TickCache
    call = monitor_module.FallMonitor.__call__
    monitor_module.FallMonitor.__call__ = timer.Wrap(lambda: ("monitor", "__call__"), call)
    return coman_drake


def main():
    """Profiles exp4 and prints the tables."""
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--duration", type=float, default=10.0, help="simulated time, s (default 10)")
    ap.add_argument("--top", type=int, default=40, help="rows of the callback table (default 40)")
    ap.add_argument("--repeats", type=int, default=2,
                    help="interleaved repeats of the plain variants, fastest kept (default 2)")
    args = ap.parse_args()
    if not args.duration > 0:
        ap.error("--duration: must be > 0 s")
    ticks = int(round(args.duration / PERIOD_S))
    us = 1e6 / ticks

    _Variant(min(args.duration, 1.0), True, True)  # warm-up: imports, parsing, caches
    # Interleaved repeats, the fastest of each kept (the machine's speed drifts between runs).
    times = defaultdict(list)
    for _ in range(args.repeats):
        times["loop"].append(_Variant(args.duration, False, False))
        times["monitor"].append(_Variant(args.duration, True, False))
        times["loggers"].append(_Variant(args.duration, False, True))
        times["full"].append(_RunExperiment(args.duration))
    loop, with_monitor, with_loggers, full = (min(times[k]) for k in (
        "loop", "monitor", "loggers", "full"))
    print(f"Experiment IV (point contact), {args.duration:g} s = {ticks} ticks of 1 ms")
    print(f"1. wall per tick, plain (no instrumentation; fastest of {args.repeats} interleaved)")
    print(f"   closed loop alone (diagram + simulator):   {loop * us:8.1f} µs  (RTF "
          f"{args.duration / loop:.2f})")
    print(f"   + fall monitor:                            {with_monitor * us:8.1f} µs  "
          f"(monitor {(with_monitor - loop) * us:+.1f})")
    print(f"   + loggers ({len(__import__('coman_drake.runs.experiments').runs.experiments.LOGGED)}"
          f" signals every 5 ms, one logger):  {with_loggers * us:8.1f} µs  "
          f"(loggers {(with_loggers - loop) * us:+.1f})")
    print(f"   RunExperiment (both, and the metrics):     {full * us:8.1f} µs  (RTF "
          f"{args.duration / full:.2f})")

    timer = _ExclusiveTimer()
    _Instrument(timer)
    t0 = time.perf_counter()
    _Variant(args.duration, True, True)
    wall = time.perf_counter() - t0
    python_s = sum(timer.exclusive_s.values())
    crossings = sum(timer.calls.values())
    print("2. per Python callback (instrumented run: wall "
          f"{wall * us:.1f} µs per tick)")
    print(f"   Python callbacks, exclusive:  {python_s * us:8.1f} µs per tick in "
          f"{crossings / ticks:.1f} crossings")
    print(f"   everything else (C++: plant, contact solve, events, primitives, loggers): "
          f"{(wall - python_s) * us:8.1f} µs per tick")
    by_system = defaultdict(lambda: [0, 0.0])
    for (system, what), t in timer.exclusive_s.items():
        by_system[system][0] += timer.calls[(system, what)]
        by_system[system][1] += t
    print("   per system                              calls/tick   µs/tick")
    for system, (n, t) in sorted(by_system.items(), key=lambda x: -x[1][1]):
        print(f"     {system:38s} {n / ticks:9.2f} {t * us:9.1f}")
    print("   per callback                                               calls/tick   µs/tick")
    rows = sorted(timer.exclusive_s.items(), key=lambda x: -x[1])[:args.top]
    for (system, what), t in rows:
        print(f"     {system[:22]:22s} {what[:36]:36s} {timer.calls[(system, what)] / ticks:9.2f}"
              f" {t * us:9.1f}")

    profiler = cProfile.Profile()
    profiler.enable()
    _Variant(min(args.duration, 2.0), True, True)
    profiler.disable()
    stats = pstats.Stats(profiler)
    calls = sum(v[1] for v in stats.stats.values())
    print(f"3. Python function calls per tick (cProfile, {min(args.duration, 2.0):g} s): "
          f"{calls / (min(args.duration, 2.0) / PERIOD_S):.0f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
