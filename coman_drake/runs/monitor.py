"""How a closed-loop run ends: a fall, a numerical divergence, or the end (DESIGN.md §7).

:class:`FallMonitor` is a ``Simulator`` monitor. Every step it checks that the discrete state is
finite (cheap: one sum per group); every 10th step the torso tilt and the COM height; every 50th
step an optional slower check such as :class:`ComOutsideSupport`. :func:`SimulateMonitored`
advances the simulator in chunks and turns a ``RuntimeError`` of ``AdvanceTo`` (a contact-solver
failure, a non-finite value caught by Drake) into a clean end of the run.

Two kinds of failure are told apart:

- **fell** (``fell``): the robot fell — a physical outcome (torso tilt past the threshold, the COM
  too low, the COM outside the support polygon for too long);
- **diverged** (``diverged``): the numbers failed — a non-finite state or a solver failure. A
  diverged run says nothing about balance.
"""

import dataclasses
import math
import time

import numpy as np
from pydrake.systems.framework import EventStatus

from coman_drake._internal.config import Config, Field
from coman_drake.runs.support import SupportMargins

#: The sensor outputs :class:`ComOutsideSupport` reads.
SUPPORT_PORTS = ("force_z_l", "force_z_r", "true_sole_pose_l_W", "true_sole_pose_r_W",
                 "true_platform_pose_W", "true_com_W")


@dataclasses.dataclass
class FallCriteria(Config):
    """When a run counts as a fall.

    Attributes:
        torso_tilt_max_deg: waist tilt from the world vertical past which the robot cannot
            recover (deg).
        com_height_min_m: lowest COM height above the plate's pivot plane (m).
    """

    torso_tilt_max_deg: float = Field(35.0, "deg", "(0, 90]")
    com_height_min_m: float = Field(0.15, "m", "(0, 0.35)")


class ComOutsideSupport:
    """The slower fall criterion: the COM's ground projection outside the support polygon (or
    no support at all) for longer than ``hold_s``.

    Callable on the root context; returns the reason of a fall, or "" while all is well. Reads
    ``SUPPORT_PORTS`` of ``sensors`` and :func:`SupportMargins` (a sole is loaded above
    ``force_min_N``). Meant to be called every 50 ms (``FallMonitor``'s ``extra_check``), so the
    time outside is known to that resolution.

    Attributes after a call: ``margin_m`` (the last margin, m; −inf without support).
    """

    def __init__(self, sensors, force_min_N: float, hold_s: float):
        self._sensors = sensors
        self._ports = [sensors.GetOutputPort(n) for n in SUPPORT_PORTS]
        self._force_min_N = float(force_min_N)
        self._hold_s = float(hold_s)
        self._since = None
        self.margin_m = None

    def __call__(self, root_context) -> str:
        """The reason of a fall at this check, or ""."""
        context = self._sensors.GetMyContextFromRoot(root_context)
        t = root_context.get_time()
        sample = {n: np.atleast_2d(p.Eval(context)) for n, p in zip(SUPPORT_PORTS, self._ports)}
        sample["t"] = np.array([t])
        self.margin_m = float(SupportMargins(sample, self._force_min_N)[0])
        if self.margin_m > 0:
            self._since = None
        elif self._since is None:
            self._since = t
        elif t - self._since > self._hold_s:
            what = "no foot in contact" if self.margin_m == -np.inf else \
                "COM outside the support polygon"
            return f"{what} for {self._hold_s} s (since {self._since:.3f} s)"
        return ""


class FallMonitor:
    """Callable for ``Simulator.set_monitor``: returns ``ReachedTermination`` on a fall or a
    non-finite state.

    Every step: the discrete state is finite, else the run has **diverged**. Every 10th step
    (10 ms at 1 kHz): torso tilt and COM height, else the robot **fell**. Every 50th step:
    ``extra_check(root_context)`` (a reason, or "" when all is well), a **fall** too.

    After the run: ``fell`` and ``diverged`` (bool), ``reason`` (str, "" when neither),
    ``time_s`` (s, when it happened, else None). :meth:`RecordDivergence` marks a divergence
    found outside the monitor (a solver failure in ``AdvanceTo``).
    """

    def __init__(self, diagram, sensors, criteria: FallCriteria = FallCriteria(),
                 extra_check=None):
        self._diagram = diagram
        self._sensors = sensors
        self._criteria = criteria.validate()
        self._extra = extra_check
        self._tilt = sensors.GetOutputPort("true_torso_tilt")
        self._com = sensors.GetOutputPort("true_com_W")
        self._tilt_max_rad = math.radians(criteria.torso_tilt_max_deg)
        self.fell = False
        self.diverged = False
        self.reason = ""
        self.time_s = None
        self._count = 0
        self._views, self._views_of = [], None

    @property
    def ended(self) -> bool:
        """True once the run fell or diverged."""
        return self.fell or self.diverged

    def __call__(self, root_context):
        """Checks the state (see the class docstring); ends the run on a fall or divergence."""
        self._count += 1
        # One sum over every group: non-finite iff some entry is NaN or ±inf (inf − inf is NaN
        # too). The groups' arrays are views of the context's storage, which the simulator
        # updates in place, so they are taken once per context (~8 µs a step instead of ~40).
        if self._views_of is not root_context:
            xd = root_context.get_discrete_state()
            self._views = [xd.get_vector(i).value() for i in range(xd.num_groups())]
            self._views_of = root_context
        if self._views and not math.isfinite(np.concatenate(self._views).sum()):
            return self._diverge(root_context.get_time(), "non-finite state")
        if self._count % 10:  # the physical criteria every 10th step (10 ms at 1 kHz)
            return EventStatus.DidNothing()
        t = root_context.get_time()
        context = self._sensors.GetMyContextFromRoot(root_context)
        tilt_rad = float(self._tilt.Eval(context)[0])
        if tilt_rad > self._tilt_max_rad:
            return self._fall(t, f"torso tilt {math.degrees(tilt_rad):.1f} deg > "
                                 f"{self._criteria.torso_tilt_max_deg} deg")
        com = self._com.Eval(context)
        if com[2] < self._criteria.com_height_min_m:
            return self._fall(t, f"COM height {com[2]:.3f} m < {self._criteria.com_height_min_m} m")
        if self._extra is not None and self._count % 50 == 0:  # every 50 ms: slower criteria
            reason = self._extra(root_context)
            if reason:
                return self._fall(t, reason)
        return EventStatus.DidNothing()

    def RecordDivergence(self, time_s: float, reason: str):
        """Marks the run as diverged at ``time_s`` (s) for ``reason`` (e.g. a solver failure)."""
        self.fell, self.diverged, self.reason, self.time_s = False, True, reason, float(time_s)

    def _fall(self, t, reason):
        self.fell, self.reason, self.time_s = True, reason, float(t)
        return EventStatus.ReachedTermination(self._diagram, f"fall: {reason}")

    def _diverge(self, t, reason):
        self.RecordDivergence(t, reason)
        return EventStatus.ReachedTermination(self._diagram, f"diverged: {reason}")


def SimulateMonitored(simulator, monitor: FallMonitor, duration_s: float, chunk_s: float = 0.5,
                      progress=None, label: str = "run"):
    """Advances ``simulator`` (with ``monitor`` set) to ``duration_s`` in chunks of ``chunk_s``.

    Stops early on a fall or divergence. A ``RuntimeError`` from ``AdvanceTo`` (e.g. a
    contact-solver failure) ends the run as diverged (``monitor.RecordDivergence``) with the
    error's first line as the reason — never a traceback. ``progress(msg)`` is called every 2 s
    of simulated time and at the end.

    Returns:
        Wall-clock time spent, s.
    """
    context = simulator.get_context()
    t0 = time.perf_counter()
    n = max(1, int(math.ceil(duration_s / chunk_s - 1e-9)))
    for k in range(1, n + 1):
        try:
            simulator.AdvanceTo(min(duration_s, k * chunk_s))
        except RuntimeError as e:
            first = (str(e).strip().splitlines() or [type(e).__name__])[0]
            monitor.RecordDivergence(context.get_time(), f"solver failure: {first}")
        if progress and (k % 4 == 0 or k == n or monitor.ended):
            wall = time.perf_counter() - t0
            progress(f"{label}: {context.get_time():6.1f} / {duration_s:.1f} s simulated, "
                     f"{wall:6.1f} s wall")
        if monitor.ended:
            break
    return time.perf_counter() - t0


__all__ = ["ComOutsideSupport", "FallCriteria", "FallMonitor", "SUPPORT_PORTS",
           "SimulateMonitored"]
