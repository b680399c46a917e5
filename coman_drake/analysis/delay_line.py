"""A sensor delay line for the reduced loop: ``ticks`` control periods of pure delay, as a
TemplateSystem so the reduced loop converts to AutoDiffXd (analysis only; not a block of Fig. 7).
"""


import numpy as np
from pydrake.systems.framework import LeafSystem_
from pydrake.systems.scalar_conversion import TemplateSystem

from coman_drake._internal.systems import CheckPeriod, DeclareTickCache, DeclareTickUpdate, ReadInput, ReadState


@TemplateSystem.define("DelayLine_")
def DelayLine_(T):
    """The delay line, templated on the scalar type T (float, AutoDiffXd)."""

    class Impl(LeafSystem_[T]):
        """Pure delay of a vector signal by a whole number of control periods.

        Input port:
            u (size): the signal, any unit.

        Output port:
            delayed (size): u(i − ticks), a function of the state only; ``initial_value`` until
                ``ticks`` samples have been taken.

        Discrete state (one group, updated every ``period_s``): [u(i−1), u(i−2), ..., u(i−ticks)],
        ``initial_value`` in every slot by default. ``state_names()`` are ``"u<j>_d<k>"`` for
        component j of the sample k ticks old.

        Args:
            size: signal dimension (>= 1).
            ticks: delay in control periods (>= 1).
            period_s: control period T, s.
            component_axes: optional, per component, the axis ``"x"``/``"y"`` (or None) the component
                belongs to, for splitting the linearised loop by axis (``StateAxes``).
            initial_value: optional (size), the signal assumed before the first sample (default
                zeros), e.g. the upright COM, so that a loop at rest starts at its fixed point.
        """

        def _construct(self, size, ticks, period_s=0.001, component_axes=None, initial_value=None,
                       converter=None):
            LeafSystem_[T].__init__(self, converter)
            if not (isinstance(size, (int, np.integer)) and size >= 1):
                raise ValueError(f"size = {size!r}: must be an integer in [1, inf)")
            if not (isinstance(ticks, (int, np.integer)) and ticks >= 1):
                raise ValueError(f"ticks = {ticks!r}: must be an integer in [1, inf)")
            axes = tuple(component_axes) if component_axes is not None else (None,) * size
            if len(axes) != size or any(a not in (None, "x", "y") for a in axes):
                raise ValueError(f"component_axes = {component_axes!r}: {size} entries of 'x', 'y' "
                                 f"or None")
            self._size, self._ticks, self._axes = int(size), int(ticks), axes
            initial = np.zeros(self._size) if initial_value is None else np.asarray(
                initial_value, dtype=float).reshape(-1)
            if initial.shape != (self._size,) or not np.all(np.isfinite(initial)):
                raise ValueError(f"initial_value = {initial_value!r}: {size} finite numbers")
            self._initial = initial
            self._period_s = CheckPeriod(period_s)
            self._u = self.DeclareVectorInputPort("u", self._size)
            n = self._size * self._ticks
            self._state_index = self.DeclareDiscreteState(np.tile(initial, self._ticks))
            self._names = tuple(f"u{j}_d{k}" for k in range(1, self._ticks + 1)
                                for j in range(self._size))
            self.DeclareVectorOutputPort("delayed", self._size, self._CalcDelayed,
                                         prerequisites_of_calc={self.xd_ticket()})
            self._tick = DeclareTickCache(self, "tick", n, self._CalcNext, T)
            DeclareTickUpdate(self, self._period_s, self._tick, self._state_index, 0, n)

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other._size, other._ticks, other._period_s, other._axes,
                            other._initial, converter=converter)

        def state_names(self) -> tuple:
            """Names of the discrete state entries, in order."""
            return self._names

        def state_axes(self) -> tuple:
            """Per state entry, the axis ``"x"``/``"y"`` of its component, or None."""
            return self._axes * self._ticks

        def _CalcDelayed(self, context, output):
            output.SetFromVector(ReadState(context, self._state_index)[-self._size:])

        def _CalcNext(self, context):
            x = ReadState(context, self._state_index)
            return np.concatenate([ReadInput(self._u, context), x[:-self._size]])

    return Impl


DelayLine = DelayLine_[None]

#: Which pendulum axis each component of the delayed signals belongs to (q_y moves the COM along x).
