"""The first-order discrete low-pass of §2.2 as a block of its own, a building block any
stabiliser may reuse.

:class:`LowPassFilter` is the filter the terrain estimator applies to α̂ (paper §2.2, DESIGN.md
§3: y ← y + a·(u − y), a = 1 − exp(−2π f_c T)) on a vector signal of any size, so a measurement
can be conditioned without changing the blocks of Fig. 7 (the COM filter extension does).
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


__all__ = ["LowPassFilter", "LowPassFilter_"]
