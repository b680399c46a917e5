"""Robustness envelopes from a sweep's rows (``coman-drake envelope DIR``).

Success (the spec's ``success``: by default no fall and no divergence) is counted per
configuration — the stabilised runs (``stabilised``: the paper's stabiliser; another kind by its
name, e.g. ``dcm``) and each baseline — and per value of the swept axes:

- :func:`SuccessRates`: success rate and run count per configuration and axis value (one axis, or
  two, the others pooled);
- :func:`LargestSurvivable`: per axis and configuration, the envelope's edges: walking outward
  from the value nearest 0, the largest (and smallest) value at which at least half the runs
  succeed with every value on the way also at least half successful; None when the value
  nearest 0 fails;
- :func:`Envelope`: both, and for random axes (Monte Carlo) the success rate with its 95 %
  Wilson interval, as written to ``envelope.json``.
"""

import math
from collections import defaultdict
from pathlib import Path

from coman_drake.runs.sweep import LoadSweepResults, ParseSweepSpec

STABILISED = "stabilised"


def _Config(row) -> str:
    """A row's configuration: its baseline, else its stabiliser (``stabilised`` for the paper's,
    another kind by its name).
    """
    if row.get("baseline"):
        return row["baseline"]
    kind = row.get("controller")
    return STABILISED if kind in (None, "paper") else kind


def WilsonInterval(successes: int, n: int, z: float = 1.96):
    """The 95 % Wilson score interval (low, high) of a success rate ``successes / n``."""
    if n == 0:
        return None, None
    p = successes / n
    denom = 1 + z * z / n
    centre = (p + z * z / (2 * n)) / denom
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / denom
    return max(0.0, centre - half), min(1.0, centre + half)


def SuccessRates(rows, success, axes) -> dict:
    """{config: {value tuple: (rate, n)}} over ``axes`` (1 or 2 dotted fields), others pooled."""
    counts = defaultdict(lambda: defaultdict(lambda: [0, 0]))
    for row in rows:
        key = tuple(row.get(a) for a in axes)
        c = counts[_Config(row)][key]
        c[0] += bool(success(row))
        c[1] += 1
    return {config: {k: (s / n, n) for k, (s, n) in sorted(values.items())}
            for config, values in counts.items()}


def LargestSurvivable(rates_1d: dict):
    """The envelope's edges along one axis, walked outward from the value nearest 0 (the
    nominal): ``(smallest, largest)`` values reached with success ≥ 50 % at every value on the
    way; ``(None, None)`` when the nominal value itself fails.
    """
    values = sorted(k[0] for k in rates_1d)
    rate = {k[0]: r for k, (r, _) in rates_1d.items()}
    start = min(range(len(values)), key=lambda i: (abs(values[i]), values[i]))
    if rate[values[start]] < 0.5:
        return None, None
    hi = start
    while hi + 1 < len(values) and rate[values[hi + 1]] >= 0.5:
        hi += 1
    lo = start
    while lo > 0 and rate[values[lo - 1]] >= 0.5:
        lo -= 1
    return values[lo], values[hi]


def SweepRows(out_dir, *more_dirs):
    """The spec and the rows of the sweep in ``out_dir`` and of ``more_dirs``: the same spec run
    again with another stabiliser (``--controller``) or without its baselines; their axes must be
    the first's (else ``ValueError`` naming the folder).
    """
    out = Path(out_dir)
    spec = ParseSweepSpec(out / "sweep.yaml")
    rows = LoadSweepResults(out).to_pylist()
    for other in more_dirs:
        other_spec = ParseSweepSpec(Path(other) / "sweep.yaml")
        if other_spec.axes != spec.axes:
            raise ValueError(f"DIR {str(other)!r}: its sweep's axes differ from {str(out)!r}'s: "
                             "only runs of the same spec are read together")
        rows += LoadSweepResults(other).to_pylist()
    return spec, rows


def Envelope(out_dir, *more_dirs) -> dict:
    """The envelope of the sweep in ``out_dir`` (its ``sweep.yaml`` and ``runs/``), with the
    rows of ``more_dirs`` (:func:`SweepRows`) beside them.
    """
    spec, rows = SweepRows(out_dir, *more_dirs)
    grid = [a.field for a in spec.axes if a.kind == "grid" and len(a.values) > 1]
    random_axes = [a.field for a in spec.axes if a.kind != "grid"]
    result = {"name": spec.name, "runs": len(rows),
              "errors": sum(r.get("status") != "ok" for r in rows),
              "success": {"no_fall": spec.success.no_fall,
                          "no_divergence": spec.success.no_divergence},
              "axes": {}, "overall": {}}
    for field in grid:
        rates = SuccessRates(rows, spec.success, [field])
        result["axes"][field] = {}
        for config, r in rates.items():
            smallest, largest = LargestSurvivable(r)
            result["axes"][field][config] = {
                "values": [k[0] for k in r], "success_rate": [v[0] for v in r.values()],
                "runs": [v[1] for v in r.values()], "smallest_survivable": smallest,
                "largest_survivable": largest}
    by_config = defaultdict(lambda: [0, 0])
    for row in rows:
        by_config[_Config(row)][0] += bool(spec.success(row))
        by_config[_Config(row)][1] += 1
    for config, (s, n) in by_config.items():
        low, high = WilsonInterval(s, n)
        result["overall"][config] = {"success_rate": s / n, "runs": n,
                                     "wilson95": [low, high]}
    result["random_axes"] = random_axes
    result["grid_axes"] = grid
    return result


__all__ = ["Envelope", "LargestSurvivable", "STABILISED", "SuccessRates", "SweepRows",
           "WilsonInterval"]
