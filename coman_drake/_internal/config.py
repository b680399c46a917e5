"""Configuration fields declared once, checked by one routine.

Every field of a parameter dataclass is one line with its default, unit and accepted range, as
mc_rtc's ``StabilizerConfiguration.h`` declares its fields::

    force_z_min_N: float = Field(10.0, "N", "[0, inf)")
    cutoff_hz: list[float] = Field([5.0, 5.0], "Hz", "(0, inf)", size=2)
    filter_type: str = Field("first_order", choices=("first_order", "tracking"))

:func:`Validate` reads the field's type hint and its metadata and checks the value: a number is
finite (unless its range reaches an infinite end that is closed) and inside the range, a count is
an integer, a switch is a bool, a name is one of its choices, a per-axis list has its size and
each element in range, a nested configuration is checked with its path, ``None`` is accepted
only for an ``Optional`` field. A value out of range raises ``ValueError`` with one message form,
``<path> = <value>: accepted range [lo, hi] <unit>``. Checks that tie two fields together live in
the class's ``_CheckConsistency(prefix)``, called after the fields' own checks.

:class:`Config` is the mixin that gives a dataclass ``validate(prefix)`` and validates it on
construction.
"""

import dataclasses
import math
import typing

import numpy as np

#: The metadata keys of a configuration field.
UNIT, RANGE, CHOICES, SIZE = "unit", "range", "choices", "size"


@dataclasses.dataclass(frozen=True)
class Interval:
    """An accepted range ``[lo, hi]``, each end open or closed (``inf`` for unbounded)."""

    lo: float
    hi: float
    lo_open: bool = False
    hi_open: bool = False

    @staticmethod
    def Parse(text: str) -> "Interval":
        """``"[0, inf)"``, ``"(0, 1e4]"``, ``"[-0.2, 1.0]"`` → an Interval."""
        text = text.strip()
        if len(text) < 5 or text[0] not in "[(" or text[-1] not in "])" or "," not in text:
            raise ValueError(f"range {text!r}: expected an interval such as '[0, inf)'")
        lo, hi = (float(part) for part in text[1:-1].split(","))
        if not lo <= hi:
            raise ValueError(f"range {text!r}: lower end above the upper")
        return Interval(lo, hi, text[0] == "(", text[-1] == ")")

    def Contains(self, value: float) -> bool:
        """Whether ``value`` lies in the interval."""
        above_lo = value > self.lo if self.lo_open else value >= self.lo
        below_hi = value < self.hi if self.hi_open else value <= self.hi
        return above_lo and below_hi

    def AllowsInfinity(self) -> bool:
        """Whether an infinite value may be given (a closed infinite end, e.g. ``(0, inf]``)."""
        return (math.isinf(self.hi) and not self.hi_open) or (math.isinf(self.lo)
                                                              and not self.lo_open)

    def __str__(self):
        return (f"{'(' if self.lo_open else '['}{_Number(self.lo)}, {_Number(self.hi)}"
                f"{')' if self.hi_open else ']'}")


def _Number(value: float) -> str:
    """A bound as written: whole numbers in full (2147483647), others short (1e-06, 0.35)."""
    if math.isfinite(value) and value == int(value) and abs(value) < 1e16:
        return str(int(value))
    return f"{value:g}"


def Field(default=dataclasses.MISSING, unit: str = "", range: str = None, *, choices=None,
          size: int = None, factory=None):
    """A dataclass field with its unit, accepted range (interval text), choices or list size.

    A list or dict default is copied for each instance (``default_factory``); ``factory`` gives
    a default that must be built (e.g. a nested configuration's class).
    """
    metadata = {UNIT: unit, RANGE: Interval.Parse(range) if range else None,
                CHOICES: tuple(choices) if choices is not None else None, SIZE: size}
    if factory is not None:
        return dataclasses.field(default_factory=factory, metadata=metadata)
    if isinstance(default, (list, dict)):
        value = default
        return dataclasses.field(default_factory=lambda: type(value)(value), metadata=metadata)
    return dataclasses.field(default=default, metadata=metadata)


def _Path(prefix: str, name: str) -> str:
    return f"{prefix}.{name}" if prefix else name


def Accepted(meta) -> str:
    """The accepted range (or values) of a field, for its message."""
    if meta.get(CHOICES) is not None:
        return f"accepted values {list(meta[CHOICES])}"
    interval = meta.get(RANGE)
    if interval is None:
        return ""
    unit = f" {meta[UNIT]}" if meta.get(UNIT) else ""
    return f"accepted range {interval}{unit}"


def _IsNumber(value) -> bool:
    return not isinstance(value, (bool, np.bool_)) and isinstance(
        value, (int, float, np.integer, np.floating))


def CheckFloat(path: str, value, meta) -> float:
    """A finite number in its range (an infinite one only where the range has a closed infinite
    end); returns it as a float.
    """
    interval = meta.get(RANGE)
    accepted = Accepted(meta)
    if not _IsNumber(value) or math.isnan(value) or (
            math.isinf(value) and not (interval and interval.AllowsInfinity())):
        raise ValueError(f"{path} = {value!r}: must be a finite number"
                         + (f"; {accepted}" if accepted else ""))
    if interval is not None and not interval.Contains(float(value)):
        raise ValueError(f"{path} = {value!r}: {accepted}")
    return float(value)


def CheckInt(path: str, value, meta) -> int:
    """An integer (not a bool, not 2.5) in its range; returns it as an int."""
    accepted = Accepted(meta)
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
        raise ValueError(f"{path} = {value!r}: must be an integer"
                         + (f"; {accepted}" if accepted else ""))
    interval = meta.get(RANGE)
    if interval is not None and not interval.Contains(float(value)):
        raise ValueError(f"{path} = {value!r}: {accepted}")
    return int(value)


def CheckBool(path: str, value) -> bool:
    """A switch: True or False (numpy bools accepted)."""
    if not isinstance(value, (bool, np.bool_)):
        raise ValueError(f"{path} = {value!r}: must be true or false")
    return bool(value)


def CheckStr(path: str, value, meta) -> str:
    """A string, one of its choices where the field has them."""
    if not isinstance(value, str):
        raise ValueError(f"{path} = {value!r}: must be a string"
                         + (f"; {Accepted(meta)}" if meta.get(CHOICES) else ""))
    if meta.get(CHOICES) is not None and value not in meta[CHOICES]:
        raise ValueError(f"{path} = {value!r}: {Accepted(meta)}")
    return value


def _CheckList(path: str, value, item_type, meta):
    if isinstance(value, np.ndarray):
        value = value.tolist()
    if not isinstance(value, (list, tuple)):
        raise ValueError(f"{path} = {value!r}: expected a list")
    size = meta.get(SIZE)
    if size is not None and len(value) != size:
        what = "[x, y] of two numbers" if size == 2 and item_type is float else \
            f"of {size} entries"
        raise ValueError(f"{path} = {value!r}: must be a list {what}"
                         + (f"; {Accepted(meta)}" if meta.get(RANGE) else ""))
    return [_CheckValue(f"{path}[{i}]", v, item_type, meta, element=True)
            for i, v in enumerate(value)]


def _CheckValue(path: str, value, hint, meta, element: bool = False):
    """Checks one value against its type hint and the field's metadata; returns it converted."""
    origin, args = typing.get_origin(hint), typing.get_args(hint)
    if origin is typing.Union:
        if value is None and type(None) in args:
            return None
        (hint,) = [a for a in args if a is not type(None)]
        origin, args = typing.get_origin(hint), typing.get_args(hint)
    if value is None:
        raise ValueError(f"{path} = None: a value is required"
                         + (f"; {Accepted(meta)}" if Accepted(meta) else ""))
    if origin in (list, typing.List):
        if element:
            raise TypeError(f"{path}: nested lists are not configuration fields")
        return _CheckList(path, value, args[0] if args else typing.Any, meta)
    if hint is bool:
        return CheckBool(path, value)
    if hint is int:
        return CheckInt(path, value, meta)
    if hint is float:
        return CheckFloat(path, value, meta)
    if hint is str:
        return CheckStr(path, value, meta)
    if dataclasses.is_dataclass(hint):
        if not isinstance(value, hint):
            raise ValueError(f"{path}: expected {hint.__name__}, got {type(value).__name__}")
        if not isinstance(value, Config) and hasattr(value, "validate"):
            value.validate(path)  # a configuration with its own checks
        else:
            Validate(value, path)
        return value
    return value


def Validate(config, prefix: str = ""):
    """Checks every field of the dataclass ``config`` (recursively), converting numbers to float
    or int and per-axis values to lists, then its ``_CheckConsistency(prefix)`` if it has one.

    Raises:
        ValueError: naming the field's path from ``prefix``, its value and the accepted range.

    Returns:
        ``config``.
    """
    hints = typing.get_type_hints(type(config))
    for field in dataclasses.fields(config):
        if not field.init:
            continue
        value = getattr(config, field.name)
        checked = _CheckValue(_Path(prefix, field.name), value, hints[field.name],
                              field.metadata)
        if checked is not value:
            object.__setattr__(config, field.name, checked)
    consistency = getattr(config, "_CheckConsistency", None)
    if consistency is not None:
        consistency(prefix)
    return config


class Config:
    """Mixin of a parameter dataclass: ``validate(prefix)`` by :func:`Validate`, and the check
    on construction (so ``TerrainEstimatorParams(force_z_min_N=-1)`` fails at once) unless the
    class sets ``VALIDATE_ON_INIT = False`` (a scenario section, checked with its path when the
    scenario is). Loaders that set fields after construction (``yaml_load_typed``) validate the
    whole scenario at the end.

    Class attributes:
        VALIDATE_ON_INIT: check the fields on construction (default True).
        PREFIX: the path ``validate()`` names the fields by when given none (default: the
            class name; a scenario section gives its key, e.g. ``sensing``).
    """

    VALIDATE_ON_INIT = True
    PREFIX = None

    def __post_init__(self):
        if self.VALIDATE_ON_INIT:
            self.validate()

    def validate(self, prefix: str = None):
        """Checks every field; raises ``ValueError`` naming ``<prefix>.<field>`` and the range.

        Args:
            prefix: the path of this configuration in its scenario (default: ``PREFIX``, or the
                class name).

        Returns:
            self.
        """
        if prefix is None:
            prefix = self.PREFIX or type(self).__name__
        return Validate(self, prefix)


def FieldRanges(config_type, prefix: str = "") -> list:
    """Every numeric field under the dataclass ``config_type`` that declares a range, as
    (path, type hint, metadata) — the generated out-of-range tests walk this. Nested
    configurations are followed; lists of configurations are named ``<path>[0]``.
    """
    out = []
    hints = typing.get_type_hints(config_type)
    for field in dataclasses.fields(config_type):
        hint = hints[field.name]
        path = _Path(prefix, field.name)
        if typing.get_origin(hint) is typing.Union:
            hint = next(a for a in typing.get_args(hint) if a is not type(None))
        origin = typing.get_origin(hint)
        item = typing.get_args(hint)[0] if origin in (list, typing.List) else None
        if dataclasses.is_dataclass(hint):
            out += FieldRanges(hint, path)
        elif item is not None and dataclasses.is_dataclass(item):
            out += FieldRanges(item, f"{path}[0]")
        elif field.metadata.get(RANGE) is not None:
            out.append((path, hint, field.metadata))
    return out





def PopMapping(data, section: str, key: str, error=ValueError) -> dict:
    """Takes ``data[section][key]`` out of YAML data: a mapping of any values (checked by its
    own dataclass later), which a typed loader cannot read; ``{}`` when absent.

    Raises:
        ``error``: the value is not a mapping of names to values (naming ``section.key``).
    """
    holder = data.get(section) if isinstance(data, dict) else None
    if not isinstance(holder, dict) or key not in holder:
        return {}
    value = holder.pop(key)
    value = {} if value is None else value
    if not isinstance(value, dict) or not all(isinstance(k, str) for k in value):
        raise error(f"{section}.{key} = {value!r}: expected a mapping of field names to values")
    return value


def PlainYaml(value):
    """A parameter mapping as YAML-safe values (tuples and numpy values to lists and numbers)."""
    if isinstance(value, dict):
        return {str(k): PlainYaml(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [PlainYaml(v) for v in value]
    return value.item() if hasattr(value, "item") else value


__all__ = ["Accepted", "CHOICES", "CheckBool", "CheckFloat", "CheckInt", "CheckStr", "Config", "Field",
           "FieldRanges", "Interval", "PlainYaml", "PopMapping", "RANGE", "SIZE", "UNIT", "Validate"]
