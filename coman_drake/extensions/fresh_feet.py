"""Fresh feet only: eq. 19 averages only the feet whose α_t was refreshed since they landed (ours).

What it changes. Eq. 19 (:func:`~coman_drake.stabilizer.terrain_estimator.SupportPhaseEstimate`)
combines every loaded foot. With this strategy a loaded foot counts only once its α_t has been
refreshed (X∩Y∩F of eq. 18 held) since it last touched down: the estimator keeps one flag per
foot in its state, set while the foot is a probe, cleared when it unloads.

Why. A swing foot lands with the α_t it had when it lifted off, one step earlier; on a slope
changing at 3.3°/s that value is ~3° stale, and averaging it in at heel strike stepped α̂ by
~1.6° in the walking runs (docs: extensions/fresh-feet).

Where it acts: inside the terrain estimator, as its ``foot_selection`` strategy; walking only.
"""

from coman_drake._internal.layout import Layout
from coman_drake.extensions.base import Extension
from coman_drake.stabilizer.terrain_estimator import LoadedFeet


class FreshFeetOnly(LoadedFeet):
    """Eq. 19's feet: the loaded feet whose α_t was refreshed since they touched down.

    State: ``fresh_l``, ``fresh_r`` (0/1): the foot has been a probe (X∩Y∩F) since it was last
    unloaded. A foot counts in eq. 19 when it is loaded and either fresh or a probe this tick.
    """

    STATE = Layout(("fresh", 2, ("fresh_l", "fresh_r")))

    def Select(self, tick, state):
        """(use_l, use_r, {"fresh": the new flags})."""
        value_of = tick.ops[4]
        use = [tick.loaded[k] and (value_of(state.fresh[k]) > 0.5 or tick.probes[k])
               for k in (0, 1)]
        return use[0], use[1], {"fresh": [tick.one if u else tick.zero for u in use]}


class FreshFeetExtension(Extension):
    """Fresh feet only as an extension: the estimator's ``foot_selection``."""

    NAME = "fresh_feet"

    def TerrainStrategies(self, loop) -> dict:
        """Eq. 19's feet: the refreshed ones."""
        return {"foot_selection": FreshFeetOnly()}


__all__ = ["FreshFeetExtension", "FreshFeetOnly"]
