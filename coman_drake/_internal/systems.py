"""Small helpers shared by the Fig. 7 blocks (scalar-generic, TemplateSystem friendly).

Every block follows one pattern (DESIGN.md §3): a per-tick cache entry computes, from the current
inputs and the previous discrete state, the new state and every output of this tick; output ports
read that entry and the periodic discrete update stores it. A chain of blocks therefore adds no
delay and the closed loop stays a difference equation.
"""


import copy

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import ValueProducer


class BlockAccessors:
    """Accessors every block shares; mixed into a block's ``Impl(BlockAccessors, LeafSystem_[T])``
    that stores ``self._period_s`` (and ``self._params`` where it has parameters).
    """

    def params(self):
        """A copy of the parameters (changing it does not change the block)."""
        return copy.deepcopy(self._params)

    def period_s(self) -> float:
        """The control period, s."""
        return self._period_s


def ScalarValue(v) -> float:
    """The float value of a scalar: a float, or an AutoDiffXd's value (its derivatives dropped)."""
    return v.value() if hasattr(v, "value") else float(v)


def ReadState(context, index) -> np.ndarray:
    """Copy of the discrete state group ``index`` (works for float and AutoDiffXd)."""
    return context.get_discrete_state(index).CopyToVector()


def ReadInput(port, context) -> np.ndarray:
    """Copy of a vector input's value as a 1-D array (float or object dtype).

    pydrake's ``InputPort.Eval`` of a vector port already returns a fresh, writable 1-D array
    (a copy, for float and AutoDiffXd alike), so no second copy is made (this runs ~20 times per
    control tick).
    """
    value = port.Eval(context)
    return value if value.ndim == 1 else np.array(value, copy=True).reshape(-1)


def DeclareTickCache(system, name: str, size: int, calc, T=float):
    """Declares the per-tick cache entry holding a length-``size`` vector.

    Args:
        system: the LeafSystem_[T].
        name: cache entry name.
        size: number of scalars in the tick vector (new state and outputs, laid out by the block).
        calc: ``calc(context) -> np.ndarray`` of length ``size``.
        T: the scalar type (float or AutoDiffXd).

    Returns:
        The CacheEntry; ``entry.Eval(context)`` returns the tick vector.
    """
    dtype = float if T is float else object

    def allocate():
        return AbstractValue.Make(np.zeros(size, dtype=dtype))

    def calc_value(context, value):
        result = calc(context)
        if type(result) is not np.ndarray or result.ndim != 1:  # (skipped for a 1-D array)
            result = np.asarray(result).reshape(-1)
        if result.shape != (size,):
            raise RuntimeError(f"{system.get_name()}: tick vector of size {result.shape}, "
                               f"expected {size}")
        value.set_value(result)

    return system.DeclareCacheEntry(
        name, ValueProducer(allocate=allocate, calc=calc_value),
        prerequisites_of_calc={system.all_input_ports_ticket(), system.xd_ticket(),
                               system.all_parameters_ticket()})


def DeclareTickOutput(system, name: str, tick, start: int, size: int):
    """Declares a vector output port reading ``tick[start:start + size]``."""
    stop = start + size

    def calc(context, output):
        output.SetFromVector(tick.Eval(context)[start:stop])

    return system.DeclareVectorOutputPort(name, size, calc,
                                          prerequisites_of_calc={tick.ticket()})


def DeclareTickOutputs(system, tick, start: int, outputs) -> int:
    """Declares an output port per ``(name, size)`` of ``outputs``, reading consecutive slices of
    ``tick`` from ``start``; returns the index after the last.
    """
    for name, size in outputs:
        DeclareTickOutput(system, name, tick, start, size)
        start += size
    return start


def TickVector(values, T):
    """A tick vector of scalar type T from a list of floats and T values (AutoDiffXd values kept,
    floats converted), for a tick-cache calc.
    """
    if T is float:
        return np.array([float(v) for v in values])
    return np.array([v if not isinstance(v, (int, float)) else T(float(v)) for v in values],
                    dtype=object)


def DeclareTickUpdate(system, period_s: float, tick, state_index, start: int, size: int):
    """Declares the periodic update that stores ``tick[start:start + size]`` as the new state."""
    stop = start + size

    def update(context, discrete_state):
        # DiscreteValues.set_value(index, vector): one binding call instead of two.
        discrete_state.set_value(state_index, tick.Eval(context)[start:stop])

    system.DeclarePeriodicDiscreteUpdateEvent(period_s, 0.0, update)


def QuaternionProduct(a, b):
    """Hamilton product a ⊗ b of quaternions given as lists [w, x, y, z] (any scalar type)."""
    aw, ax, ay, az = a
    bw, bx, by, bz = b
    return [aw * bw - ax * bx - ay * by - az * bz,
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw]


def CheckPeriod(period_s) -> float:
    """Validates a control period (s): finite and > 0."""
    try:
        value = float(period_s)
    except (TypeError, ValueError):
        raise ValueError(f"period_s = {period_s!r}: must be a number of seconds > 0") from None
    if not np.isfinite(value) or value <= 0.0:
        raise ValueError(f"period_s = {period_s}: accepted range (0, inf) s")
    return value


def CheckPair(name: str, value, positive: bool = False, nonnegative: bool = False) -> list:
    """Validates a per-axis ``[x, y]`` parameter; returns it as a list of two floats."""
    try:
        arr = np.asarray(value, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise ValueError(f"{name} = {value!r}: must be a list [x, y] of two numbers") from None
    if arr.shape != (2,) or not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} = {value!r}: must be a list [x, y] of two finite numbers")
    if positive and np.any(arr <= 0):
        raise ValueError(f"{name} = {value!r}: accepted range (0, inf) for each axis")
    if nonnegative and np.any(arr < 0):
        raise ValueError(f"{name} = {value!r}: accepted range [0, inf) for each axis")
    return [float(arr[0]), float(arr[1])]


def CheckNumber(prefix: str, name: str, value, lo=-np.inf, hi=np.inf, lo_open=False,
                hi_open=False, unit: str = "") -> float:
    """Validates one scalar parameter; returns it as a float.

    Raises ValueError ``"<prefix>.<name> = <value>: accepted range [lo, hi] <unit>"`` (brackets
    open or closed as asked) for a non-number, a non-finite value or a value out of range.
    """
    field = f"{prefix}.{name}" if prefix else name
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)) \
            or not np.isfinite(value):
        raise ValueError(f"{field} = {value!r}: must be a finite number")
    below = value <= lo if lo_open else value < lo
    above = value >= hi if hi_open else value > hi
    if below or above:
        suffix = f" {unit}" if unit else ""
        raise ValueError(f"{field} = {value}: accepted range {'(' if lo_open else '['}{lo:g}, "
                         f"{hi:g}{')' if hi_open or np.isinf(hi) else ']'}{suffix}")
    return float(value)


def CheckInteger(prefix: str, name: str, value, lo: int, hi: int) -> int:
    """Validates one integer parameter (a count); returns it as an int.

    Raises ValueError ``"<prefix>.<name> = <value>: must be an integer in [lo, hi]"`` for a
    non-integer (a bool, a float such as 2.5) or a value out of range.
    """
    field = f"{prefix}.{name}" if prefix else name
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise ValueError(f"{field} = {value!r}: must be an integer in [{lo}, {hi}]")
    if not lo <= value <= hi:
        raise ValueError(f"{field} = {value}: accepted range [{lo}, {hi}]")
    return int(value)


def CheckChoice(prefix: str, name: str, value, accepted) -> str:
    """Validates one named option; returns it.

    Raises ValueError ``"<prefix>.<name> = <value>: accepted values [...]"`` unless ``value`` is
    one of ``accepted``.
    """
    field = f"{prefix}.{name}" if prefix else name
    if value not in accepted:
        raise ValueError(f"{field} = {value!r}: accepted values {list(accepted)}")
    return value
