"""The stabilisers a scenario may select (``controller.kind``), each a sub-diagram between the
robot's sensors and its actuators, on the interface of :mod:`coman_drake.controllers.interface`
(the port contract: what a stabiliser reads, writes and logs).

A kind is a :class:`~coman_drake.controllers.interface.Stabilizer`: this package's by name
(``paper``: the controller of Li et al. 2016, Fig. 7, with the extensions the scenario names,
:mod:`coman_drake.controllers.paper`; ``dcm``: a LIPM/DCM stabiliser with foot damping,
:mod:`coman_drake.controllers.dcm`), any other by its import path ``package.module:Class``,
imported where the diagram is built (so a sweep's Dask workers import it too) without editing
this package. :func:`ResolveKind` finds one; :func:`CheckController` checks a scenario's kind
and parameters before anything is simulated.
"""

import importlib

from coman_drake.controllers import paper
from coman_drake.controllers.dcm.kind import DcmStabilizer
from coman_drake.controllers.interface import (
    NUM_JOINTS,
    READABLE_SENSORS,
    Stabilizer,
    StabilizerBuild,
)
from coman_drake.controllers.loop import StabilizerLoop, StabilizerParts
from coman_drake.scenario import CONTROLLER_KINDS, KIND_IMPORT_PATH

#: This package's kinds by name.
KINDS = {"paper": paper.PaperStabilizer(), "dcm": DcmStabilizer()}
assert tuple(KINDS) == CONTROLLER_KINDS  # the scenario's list of names is this one


def ResolveKind(kind: str, field: str = "controller.kind") -> Stabilizer:
    """The stabiliser ``kind`` names: one of :data:`KINDS`, or ``package.module:Class`` (a
    :class:`Stabilizer` subclass, instantiated without arguments, or an instance).

    Raises:
        ValueError: an unknown name, a path that does not import, or not a Stabilizer; the
            message names ``field``.
    """
    if kind in KINDS:
        return KINDS[kind]
    if not isinstance(kind, str) or not KIND_IMPORT_PATH.match(kind):
        raise ValueError(f"{field} = {kind!r}: accepted {list(KINDS)} or an import path "
                         "package.module:Class (e.g. mypkg.stabilizers:AnkleStrategy)")
    module_name, attr = kind.split(":")
    try:
        module = importlib.import_module(module_name)
    except ImportError as e:
        raise ValueError(f"{field} = {kind!r}: module {module_name!r} does not import ({e}); "
                         "is it installed or on the path?") from None
    target = getattr(module, attr, None)
    if target is None:
        raise ValueError(f"{field} = {kind!r}: module {module_name!r} has no {attr!r}")
    if isinstance(target, type) and issubclass(target, Stabilizer):
        target = target()
    if not isinstance(target, Stabilizer):
        raise ValueError(f"{field} = {kind!r}: not a coman_drake.controllers.Stabilizer "
                         f"(a {type(target).__name__})")
    return target


def CheckController(scenario):
    """Checks ``scenario.controller``'s kind (it resolves) and parameters (its dataclass
    validates them) before anything is built; returns the kind's parameters (None for
    ``paper``). ``controller.extensions`` belong to the paper's stabiliser; other kinds do not
    read them (and their metrics list none).

    Raises:
        ValueError: naming ``controller.kind`` or ``controller.params.<field>``.
    """
    kind = ResolveKind(scenario.controller.kind)
    if scenario.walking.enabled and not kind.WALKS:
        raise ValueError(f"controller.kind = {scenario.controller.kind!r} with walking.enabled: "
                         f"this stabiliser does not walk ({kind.WHY_NOT_WALKING})")
    if kind.NAME == "paper" and scenario.controller.kind == "paper":
        return None
    return kind.MakeParams(scenario.controller.params)


__all__ = ["CheckController", "KINDS", "NUM_JOINTS", "READABLE_SENSORS", "ResolveKind",
           "Stabilizer", "StabilizerBuild", "StabilizerLoop", "StabilizerParts"]
