"""Stance anchor: Σ_B kept on the stance sole while a foot swings (ours).

What it changes. The sensors place Σ_B's origin at the midpoint of the two sole origins (the
ankles' projections), which is right with both feet down (§3.5: Σ_B "was always in the center of
the projections of two ankle joints") but moves with the swinging foot in single support: every
position in Σ_B moves the other way, the COM the admittance law reads by ~1 cm in the walking
runs. A :class:`StanceAnchor` block between the sensors and the admittance law re-anchors those
positions on the stance sole in single support and lets the frame move over to the new midpoint
smoothly after each landing.

Why. A Σ_B origin that moved with the swing foot fed the swing into the law's measured q and,
through its rate term, into θ_d (docs: extensions/stance-anchor).

Where it acts: ``sensors.com_B``, ``sensor_position_l``, ``sensor_position_r`` →
``stance_anchor`` → the admittance law (and the COM filter), walking only, in the baseline runs
too.
"""

import dataclasses
import math
import types

import numpy as np
from pydrake.autodiffutils import AutoDiffXd
from pydrake.systems.framework import LeafSystem_
from pydrake.systems.scalar_conversion import TemplateSystem

from coman_drake._internal.config import Config, Field
from coman_drake._internal.layout import Layout
from coman_drake._internal.systems import (
    CheckNumber,
    CheckPeriod,
    DeclareTickCache,
    DeclareTickOutput,
    DeclareTickUpdate,
    ReadInput,
    ReadState,
    ScalarValue,
)
from coman_drake.extensions.base import Extension


@dataclasses.dataclass
class StanceAnchorParams(Config):
    """Settings of the stance anchor (``controller.stance_anchor``).

    Attributes:
        release_s: τ, the time constant with which the re-anchoring offset returns to 0 in
            double support, s.
    """

    release_s: float = Field(0.1, "s", "(0, inf)")


#: ``support_phase`` values (as ``coman_drake.stabilizer.gait``): both feet down, left stance, right stance.
_DOUBLE, _LEFT, _RIGHT = 0, 1, 2


@TemplateSystem.define("StanceAnchor_", T_list=[float, AutoDiffXd])
def StanceAnchor_(T):
    """StanceAnchor templated on the scalar type T (float, AutoDiffXd)."""

    class Impl(LeafSystem_[T]):
        """Σ_B-expressed positions re-anchored on the stance sole in single support.

        In single support the sensors' Σ_B origin, the midpoint of both sole origins, moves with
        the swinging foot by half its excursion (its lift, and its sway with the waist about the
        stance hip), and every position in Σ_B moves the other way: the COM the admittance law
        reads (``com_B``) by ~1 cm in the walking scenarios. The stance sole stays on the ground,
        so its sensor's position in the sensors' Σ_B, s_k, measures the shift: with s_k* its
        value on the last double-support tick (latched), δ = s_k* − s_k, and every output is
        its input + δ — Σ_B fixed where it was with both feet down, the swinging foot counted at
        the ground projection it left. In double support s* follows s and δ decays to 0 as
        δ ← δ·exp(−T/τ) (τ = ``release_s``): where the foot lands a few mm from where it left,
        the frame moves over to the new midpoint smoothly instead of stepping (a step in com_B
        would kick θ_d through the admittance law's rate term). (The frame's orientation is not
        re-anchored: z comes from the terrain estimate, x from the feet's mean heading, which
        the swing foot's wobble hardly turns.)

        Input ports:
            com_B (3), sensor_position_l (3), sensor_position_r (3): in the sensors' Σ_B, m.
            support_phase (1): 0 double support, 1 left stance, 2 right stance (planned; the
                walking pattern's ``support_phase``).
        Output ports (values of the current tick): ``com_B``, ``sensor_position_l``,
            ``sensor_position_r`` (3 each), in the anchored Σ_B, m.

        Discrete state: s_l*, s_r* (6, m), δ (3, m), then a 0/1 flag ``started``; one periodic
        update.

        Args:
            period_s: the control period, s.
            release_s: τ, the time constant with which δ returns to 0 in double support, s (> 0).
        """

        _NAMES = ("com_B", "sensor_position_l", "sensor_position_r")
        # Position components are named p<x|y|z> (a trailing "_x"/"_y" names a tilt axis, see
        # ``analysis.StateAxes``).
        _STATE = Layout(
            ("s_l_star", 3, tuple(f"s_l_star_p{a}" for a in "xyz")),
            ("s_r_star", 3, tuple(f"s_r_star_p{a}" for a in "xyz")),
            ("delta", 3, tuple(f"delta_p{a}" for a in "xyz")), ("started", 1))
        _OUTPUTS = Layout(*((name, 3) for name in _NAMES))
        _TICK = _STATE + _OUTPUTS

        def _construct(self, period_s: float, release_s: float = 0.1, converter=None):
            LeafSystem_[T].__init__(self, converter)
            self._period_s = CheckPeriod(period_s)
            self._release_s = CheckNumber("StanceAnchor", "release_s", release_s, 0.0,
                                          lo_open=True, unit="s")
            self._decay = math.exp(-self._period_s / self._release_s)
            self._inputs = [self.DeclareVectorInputPort(n, 3) for n in self._NAMES]
            self._phase = self.DeclareVectorInputPort("support_phase", 1)
            self._state_index = self.DeclareDiscreteState(self._STATE.size)
            # Tick vector: the new state, then the outputs (_TICK).
            self._tick = DeclareTickCache(self, "tick", self._TICK.size, self._CalcTick, T)
            for name in self._NAMES:
                DeclareTickOutput(self, name, self._tick, *self._TICK.Slice(name))
            DeclareTickUpdate(self, self._period_s, self._tick, self._state_index, 0,
                              self._STATE.size)

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other._period_s, other._release_s, converter=converter)

        def state_names(self) -> tuple:
            """Names of the discrete state entries (see the state layout in the class docstring)."""
            return self._STATE.scalar_names()

        def _CalcTick(self, context):
            x = self._STATE.Unpack(ReadState(context, self._state_index))
            com, s_l, s_r = (ReadInput(port, context) for port in self._inputs)
            phase_value = ScalarValue(ReadInput(self._phase, context)[0])
            phase = round(phase_value) if math.isfinite(phase_value) else _DOUBLE
            started = ScalarValue(x.started) > 0.5
            delta = np.array(x.delta, dtype=com.dtype)
            if not all(math.isfinite(ScalarValue(v)) for v in list(com) + list(s_l) + list(s_r)):
                # A sensor fault (DESIGN.md §7: NaN encoders, or Σ_B without an IMU reading):
                # the state is kept and the outputs carry the NaN to the admittance law, which
                # holds its last reading.
                new = x
            elif phase in (_LEFT, _RIGHT) and started:
                latched, stance = ((x.s_l_star, s_l) if phase == _LEFT else (x.s_r_star, s_r))
                delta = np.array(latched, dtype=com.dtype) - stance
                new = types.SimpleNamespace(s_l_star=x.s_l_star, s_r_star=x.s_r_star,
                                            delta=list(delta), started=1.0)
            else:  # double support (or the first tick): latch; the offset decays to 0
                delta = delta * self._decay if started else 0.0 * com
                new = types.SimpleNamespace(s_l_star=list(s_l), s_r_star=list(s_r),
                                            delta=list(delta), started=1.0)
            started_new = new.started if T is float or not isinstance(new.started, float) \
                else T(new.started)
            tick = self._TICK.Pack(s_l_star=new.s_l_star, s_r_star=new.s_r_star,
                                   delta=new.delta, started=started_new, com_B=com + delta,
                                   sensor_position_l=s_l + delta,
                                   sensor_position_r=s_r + delta)
            return np.array(tick, dtype=float if T is float else object)

    return Impl


StanceAnchor = StanceAnchor_[None]


class StanceAnchorExtension(Extension):
    """The stance anchor as an extension: a :class:`StanceAnchor` on the positions the
    admittance law reads, driven by the pattern's planned support phase.
    """

    NAME = "stance_anchor"
    SETTINGS = StanceAnchorParams
    WALKING_ONLY = True

    def ConditionMeasurements(self, loop):
        """``com_B`` and both sensor positions through the anchor."""
        anchor = loop.AddSystem("stance_anchor", StanceAnchor(loop.period_s,
                                                              self.settings.release_s))
        loop.builder.Connect(loop.signals["support_phase"], anchor.GetInputPort("support_phase"))
        for name in ("com_B", "sensor_position_l", "sensor_position_r"):
            loop.builder.Connect(loop.signals[name], anchor.GetInputPort(name))
            loop.signals[name] = anchor.GetOutputPort(name)


__all__ = ["StanceAnchor", "StanceAnchorExtension", "StanceAnchorParams", "StanceAnchor_"]
