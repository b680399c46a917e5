"""A Simulator monitor that ends a run cleanly on a fall or a non-finite state (DESIGN.md §7)."""

import dataclasses

import numpy as np
from pydrake.systems.framework import EventStatus


@dataclasses.dataclass
class FallCriteria:
    """When a run counts as a fall.

    Attributes:
        torso_tilt_max_deg: waist tilt from the world vertical past which the robot cannot
            recover (deg).
        com_height_min_m: lowest COM height above the plate's pivot plane (m).
    """

    torso_tilt_max_deg: float = 35.0
    com_height_min_m: float = 0.15

    def validate(self, prefix="fall"):
        """Raises ValueError naming the first field out of its accepted range."""
        if not 0 < self.torso_tilt_max_deg <= 90:
            raise ValueError(f"{prefix}.torso_tilt_max_deg = {self.torso_tilt_max_deg}: "
                             "accepted range (0, 90] deg")
        if not 0 < self.com_height_min_m < 0.35:
            raise ValueError(f"{prefix}.com_height_min_m = {self.com_height_min_m}: accepted "
                             "range (0, 0.35) m")


class FallMonitor:
    """Callable for ``Simulator.set_monitor``: returns ``ReachedTermination`` on a fall or NaN.

    NaN state, torso tilt and COM height are checked every 10th step; ``extra_check(root_context)``
    (returning a reason, or "" when all is well) every 50th step. After the run, ``fell`` (bool),
    ``reason`` (str) and ``time_s`` tell what happened.
    """

    def __init__(self, diagram, sensors, criteria: FallCriteria = FallCriteria(),
                 extra_check=None):
        self._diagram = diagram
        self._sensors = sensors
        self._criteria = criteria
        self._extra = extra_check
        self._tilt = sensors.GetOutputPort("true_torso_tilt")
        self._com = sensors.GetOutputPort("true_com_W")
        self.fell = False
        self.reason = ""
        self.time_s = None
        self._count = 0

    def __call__(self, root_context):
        """Checks the state every 10th step; ends the run on a fall."""
        self._count += 1
        if self._count % 10:  # check every 10th step (10 ms at 1 kHz)
            return EventStatus.DidNothing()
        context = self._sensors.GetMyContextFromRoot(root_context)
        xd = root_context.get_discrete_state()
        t = root_context.get_time()
        if not all(np.all(np.isfinite(xd.get_vector(i).value())) for i in range(xd.num_groups())):
            return self._stop(t, "non-finite state")
        tilt = float(self._tilt.Eval(context)[0])
        if np.degrees(tilt) > self._criteria.torso_tilt_max_deg:
            return self._stop(t, f"torso tilt {np.degrees(tilt):.1f} deg > "
                                 f"{self._criteria.torso_tilt_max_deg} deg")
        com = self._com.Eval(context)
        if com[2] < self._criteria.com_height_min_m:
            return self._stop(t, f"COM height {com[2]:.3f} m < {self._criteria.com_height_min_m} m")
        if self._extra is not None and self._count % 50 == 0:  # every 50 ms: slower criteria
            reason = self._extra(root_context)
            if reason:
                return self._stop(t, reason)
        return EventStatus.DidNothing()

    def _stop(self, t, reason):
        self.fell, self.reason, self.time_s = True, reason, float(t)
        return EventStatus.ReachedTermination(self._diagram, f"fall: {reason}")


__all__ = ["FallCriteria", "FallMonitor"]
