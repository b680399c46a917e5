"""Signal conditioning between the sensors and the controller blocks.

:class:`LowPassFilter` is the first-order discrete low-pass the terrain estimator uses for α̂
(DESIGN.md §3: y ← y + a·(u − y), a = 1 − exp(−2π f_c T)), as a block of its own, so a scenario
can condition a measurement without changing the blocks of Fig. 7. The walking scenarios use it
on the COM measurement read by the admittance law (``controller.com_filter_hz``, README).

:class:`StanceAnchor` keeps Σ_B on the ground while a foot swings: the sensors place its origin
at the midpoint of the two sole origins (the ankles' projections), which is right with both feet
down (§3.5: Σ_B "was always in the center of the projections of two ankle joints") but moves with
the swinging foot in single support.

Both blocks are this package's extensions, not blocks of the paper's Fig. 7.
"""

import math

import numpy as np
from pydrake.autodiffutils import AutoDiffXd
from pydrake.systems.framework import LeafSystem_
from pydrake.systems.scalar_conversion import TemplateSystem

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


@TemplateSystem.define("LowPassFilter_", T_list=[float, AutoDiffXd])
def LowPassFilter_(T):
    """The low-pass filter, templated on the scalar type T (float, AutoDiffXd)."""

    class Impl(LeafSystem_[T]):
        """First-order discrete low-pass filter of a vector signal, at the control period.

        Input port ``u`` (size n); output port ``y`` (size n), the value of the current tick
        (the tick-cache pattern of DESIGN.md §3, so the filter adds no tick of delay):
        y(i) = y(i−1) + a·(u(i) − y(i−1)), a = 1 − exp(−2π f_c T). On the first tick the
        filter takes the input (y = u: no start-up transient); a non-finite input element is
        held at its last output (a sensor fault is data, DESIGN.md §7).

        Discrete state: [y (n), started (1)], one periodic update every ``period_s``.

        Args:
            size: n, the number of channels (≥ 1).
            cutoff_hz: f_c, the −3 dB frequency, Hz, in (0, 1/(2T)].
            period_s: T, the control period, s.
        """

        def _construct(self, size: int, cutoff_hz: float, period_s: float, converter=None):
            LeafSystem_[T].__init__(self, converter)
            if isinstance(size, bool) or not isinstance(size, (int, np.integer)) or size < 1:
                raise ValueError(f"LowPassFilter.size = {size!r}: must be an integer >= 1")
            self._size = int(size)
            self._period_s = CheckPeriod(period_s)
            self._cutoff_hz = CheckNumber("LowPassFilter", "cutoff_hz", cutoff_hz, 0.0,
                                          0.5 / self._period_s, lo_open=True, unit="Hz")
            self._a = 1.0 - math.exp(-2.0 * math.pi * self._cutoff_hz * self._period_s)
            n = self._size
            self._u = self.DeclareVectorInputPort("u", n)
            self._state_index = self.DeclareDiscreteState(n + 1)
            self._tick = DeclareTickCache(self, "tick", n + 1, self._CalcTick, T)
            self._y = DeclareTickOutput(self, "y", self._tick, 0, n)
            DeclareTickUpdate(self, self._period_s, self._tick, self._state_index, 0, n + 1)

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other._size, other._cutoff_hz, other._period_s,
                            converter=converter)

        def state_names(self) -> tuple:
            """Names of the discrete state entries: the filtered value y (units of u) per
            component, then the ``started`` flag.
            """
            return tuple([f"y{k}" for k in range(self._size)] + ["started"])

        def cutoff_hz(self) -> float:
            """f_c, Hz."""
            return self._cutoff_hz

        def gain(self) -> float:
            """The per-tick gain a = 1 − exp(−2π f_c T)."""
            return self._a

        def _CalcTick(self, context):
            x = ReadState(context, self._state_index)
            u = ReadInput(self._u, context)
            y_prev, started = x[:-1], ScalarValue(x[-1]) > 0.5
            y = []
            for k in range(self._size):
                if not math.isfinite(ScalarValue(u[k])):
                    y.append(y_prev[k])
                elif not started:
                    y.append(u[k])
                else:
                    y.append(y_prev[k] + self._a * (u[k] - y_prev[k]))
            if T is float:
                return np.array(y + [1.0])
            return np.array(y + [T(1.0)], dtype=object)

    return Impl


LowPassFilter = LowPassFilter_[None]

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
        _STATE_NAMES = tuple([f"s_{side}_star_p{a}" for side in "lr" for a in "xyz"]
                             + [f"delta_p{a}" for a in "xyz"] + ["started"])

        def _construct(self, period_s: float, release_s: float = 0.1, converter=None):
            LeafSystem_[T].__init__(self, converter)
            self._period_s = CheckPeriod(period_s)
            self._release_s = CheckNumber("StanceAnchor", "release_s", release_s, 0.0,
                                          lo_open=True, unit="s")
            self._decay = math.exp(-self._period_s / self._release_s)
            self._inputs = [self.DeclareVectorInputPort(n, 3) for n in self._NAMES]
            self._phase = self.DeclareVectorInputPort("support_phase", 1)
            self._state_index = self.DeclareDiscreteState(10)
            # Tick vector: [new state (10), com_B (3), sensor_position_l (3), sensor_position_r].
            self._tick = DeclareTickCache(self, "tick", 19, self._CalcTick, T)
            for k, name in enumerate(self._NAMES):
                DeclareTickOutput(self, name, self._tick, 10 + 3 * k, 3)
            DeclareTickUpdate(self, self._period_s, self._tick, self._state_index, 0, 10)

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other._period_s, other._release_s, converter=converter)

        def state_names(self) -> tuple:
            """Names of the discrete state entries (see the state layout in the class docstring)."""
            return self._STATE_NAMES

        def _CalcTick(self, context):
            x = ReadState(context, self._state_index)
            com, s_l, s_r = (ReadInput(port, context) for port in self._inputs)
            phase_value = ScalarValue(ReadInput(self._phase, context)[0])
            phase = round(phase_value) if math.isfinite(phase_value) else _DOUBLE
            latched = [x[0:3], x[3:6]]
            started = ScalarValue(x[9]) > 0.5
            if not all(math.isfinite(ScalarValue(v)) for v in list(com) + list(s_l) + list(s_r)):
                # A sensor fault (DESIGN.md §7: NaN encoders, or Σ_B without an IMU reading):
                # the state is kept and the outputs carry the NaN to the admittance law, which
                # holds its last reading.
                outputs = list(com + x[6:9]) + list(s_l + x[6:9]) + list(s_r + x[6:9])
                if T is float:
                    return np.array(list(x) + outputs)
                return np.array(list(x) + outputs, dtype=object)
            if phase in (_LEFT, _RIGHT) and started:
                k = 0 if phase == _LEFT else 1
                delta = latched[k] - (s_l if k == 0 else s_r)
                state = list(x[0:6])
            else:  # double support (or the first tick): latch; the offset decays to 0
                delta = x[6:9] * self._decay if started else 0.0 * com
                state = list(s_l) + list(s_r)
            outputs = list(com + delta) + list(s_l + delta) + list(s_r + delta)
            if T is float:
                return np.array(state + list(delta) + [1.0] + outputs)
            return np.array(state + list(delta) + [T(1.0)] + outputs, dtype=object)

    return Impl


StanceAnchor = StanceAnchor_[None]

__all__ = ["LowPassFilter", "LowPassFilter_", "StanceAnchor", "StanceAnchor_"]
