"""Named vector layouts: a block's discrete state and its per-tick vector read and written by name.

A :class:`Layout` lists the named parts of a flat vector, each with its size::

    STATE = Layout(("alpha_t_l", 2), ("alpha_t_r", 2), ("alpha_hat", 2), ("filtered", 2))
    s = STATE.Unpack(vector)          # s.alpha_t_l == [x, y]; a part of size 1 is a scalar
    vector = STATE.Pack(alpha_t_l=..., alpha_t_r=..., alpha_hat=..., filtered=...)

so an update never does index arithmetic; a block's ``state_names()`` is the layout's
:meth:`Layout.scalar_names` (a 2-vector of angles is named ``<part>_x``, ``<part>_y``: about x
and about y, DESIGN.md §2). Layouts concatenate (``STATE + EXTRA``) where a strategy given to a
block adds state of its own. Scalar-generic: the parts are lists of whatever the vector holds
(float or AutoDiffXd).
"""

import types


class Layout:
    """The named parts of a flat vector, in order.

    Args:
        *parts: ``(name, size)`` or ``(name, size, scalar_names)``; the scalar names default to
            ``name`` (size 1), ``name_x``, ``name_y`` (size 2) or ``name0``, ``name1``, …
    """

    def __init__(self, *parts):
        self._parts = []
        self._slices = {}
        start = 0
        for part in parts:
            name, size = part[0], int(part[1])
            if size < 1:
                raise ValueError(f"Layout part {name!r}: size {size} < 1")
            if name in self._slices:
                raise ValueError(f"Layout part {name!r} given twice")
            scalars = tuple(part[2]) if len(part) > 2 else _DefaultNames(name, size)
            if len(scalars) != size:
                raise ValueError(f"Layout part {name!r}: {len(scalars)} scalar names for size "
                                 f"{size}")
            self._parts.append((name, size, scalars))
            self._slices[name] = (start, start + size)
            start += size
        self._size = start

    def __add__(self, other: "Layout") -> "Layout":
        return Layout(*(self._parts + other._parts))

    def __len__(self):
        return self._size

    @property
    def size(self) -> int:
        """The number of scalars."""
        return self._size

    def names(self) -> tuple:
        """The parts' names, in order."""
        return tuple(name for name, _, _ in self._parts)

    def scalar_names(self) -> tuple:
        """One name per scalar, in order (a block's ``state_names()``)."""
        return tuple(s for _, _, scalars in self._parts for s in scalars)

    def Slice(self, name: str) -> tuple:
        """(start, size) of part ``name`` — for output ports that read a part of a tick vector."""
        start, stop = self._slices[name]
        return start, stop - start

    def Unpack(self, vector) -> types.SimpleNamespace:
        """The parts of ``vector`` by name: a list for a part of size > 1, the scalar itself for
        a part of size 1.
        """
        values = list(vector)
        if len(values) != self._size:
            raise ValueError(f"Layout.Unpack: {len(values)} values for a layout of {self._size}")
        out = {}
        for name, (start, stop) in self._slices.items():
            out[name] = values[start] if stop - start == 1 else values[start:stop]
        return types.SimpleNamespace(**out)

    def Pack(self, **parts) -> list:
        """The flat list of the parts given by name (every part, each of its size)."""
        missing = [name for name in self._slices if name not in parts]
        extra = [name for name in parts if name not in self._slices]
        if missing or extra:
            raise ValueError(f"Layout.Pack: missing {missing}, unknown {extra}")
        out = []
        for name, size, _ in self._parts:
            value = parts[name]
            if size == 1 and not isinstance(value, (list, tuple)):
                out.append(value)
                continue
            value = list(value)
            if len(value) != size:
                raise ValueError(f"Layout.Pack: part {name!r} has {len(value)} values, not "
                                 f"{size}")
            out += value
        return out


def _DefaultNames(name: str, size: int) -> tuple:
    if size == 1:
        return (name,)
    if size == 2:
        return (f"{name}_x", f"{name}_y")
    return tuple(f"{name}{i}" for i in range(size))


__all__ = ["Layout"]
