"""The stopping step: the walking pattern stops with one more step, from whose mid-swing the COM
glides from over the stance foot to the centre (ours).

What it changes. The pattern's own stop (``stabilizer.gait.FadeStop``) runs the sway's sinusoid
on past the last step under the envelope's ramp-out, so after the last landing the COM swings
out once more and back through the centre with both feet down. With this stop the N steps are
walked exactly as before (so what the walking metrics measure, the walk up to t_e = t_w + NT, is
the same) and the stop ramp begins with one more step, N, lifted and landed like the others;
from its mid single support t_m = t_e + T/2, where the COM is at its extreme y_m = σA(−1)^N over
the stance foot with zero velocity, the sway glides to the centre,

    y = y_m·(1 − S((t − t_m)/τ)),  τ = stop_ramp_s − T/2,                               (S1)

S the quintic smoothstep, reaching it at rest at t_e + ``stop_ramp_s``. The COM is still over the
stance foot as the last foot comes down and then moves to the centre with both feet down,
monotonically. The planned weight share follows the gliding COM back to 0.5 after the stopping
step's touch-down, w = 0.5 + (w_stance − 0.5)·y(t)/y(t_td). ``step_count`` counts the stopping
step. It needs ``stop_ramp_s`` > ``step_time_s``.

Why. On a turning plate the fade's swing through the centre with both feet down put both soles
on their lateral edges and starved the estimator (docs: extensions/stopping-step).

Where it acts: inside the walking pattern, as its ``stop`` strategy (walking only).
"""

from coman_drake.extensions.base import Extension
from coman_drake.stabilizer.gait import FadeStop, WalkInPlaceParams, _SmoothStep


class SettleStep(FadeStop):
    """The ``stop`` strategy of the walking pattern: one more step, then eq. S1."""

    def ExtraSteps(self, p: WalkInPlaceParams) -> int:
        """One stopping step after a walk of at least one step."""
        return 1 if p.num_steps else 0

    def Settling(self, p: WalkInPlaceParams, t: float) -> bool:
        """Whether eq. S1 sets the sway at time t (s): t ≥ t_m = t_e + T/2."""
        return self.ExtraSteps(p) > 0 and t >= p.walk_end_s() + 0.5 * p.step_time_s

    def Sway(self, p: WalkInPlaceParams, t: float) -> float:
        """Eq. S1's sway y_m·(1 − S((t − t_m)/τ)) at t ≥ t_m (s), m."""
        sign = 1.0 if p.first_swing == "right" else -1.0
        last_extreme_m = sign * p.sway_amplitude_m * (-1.0 if p.num_steps % 2 else 1.0)  # y_m
        settle_from_s = p.walk_end_s() + 0.5 * p.step_time_s  # t_m
        return last_extreme_m * (1.0 - _SmoothStep((t - settle_from_s)
                                                   / (p.stop_ramp_s - 0.5 * p.step_time_s)))

    def Check(self, p: WalkInPlaceParams, prefix: str):
        """The stopping step lies in the stop ramp: ``stop_ramp_s`` > ``step_time_s``."""
        if not p.stop_ramp_s > p.step_time_s:
            raise ValueError(f"{prefix}.stop_ramp_s = {p.stop_ramp_s!r}: with the stopping step "
                             f"it must exceed step_time_s = {p.step_time_s!r} s (the stopping step"
                             " lies in the stop ramp)")


class StoppingStepExtension(Extension):
    """The stopping step as an extension: the walking pattern's ``stop``."""

    NAME = "stopping_step"
    WALKING_ONLY = True

    def Check(self, scenario, prefix: str):
        """The stopping step lies in the pattern's stop ramp."""
        SettleStep().Check(scenario.walking.pattern, "walking.pattern")

    def GaitStrategies(self, loop) -> dict:
        """The pattern's stop: eq. S1."""
        return {"stop": SettleStep()}


__all__ = ["SettleStep", "StoppingStepExtension"]
