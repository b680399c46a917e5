"""The stabilisers a scenario may select (``controller.kind``), each a sub-diagram between the
robot's sensors and its actuators.

A kind is an object with ``Add(builder, coman, scenario, start) -> StabilizerParts`` (it wires
itself between ``coman.sensor(name)`` and ``coman.actuators``' ``position_reference``),
``SensorOptions(scenario) -> dict`` (what it asks of the sensors) and ``EXPORTED_BLOCKS`` (the
systems whose outputs the closed loop exports as ``controller.<block>.<port>``). ``paper`` is the
controller of Li et al. 2016 (Fig. 7) with the extensions the scenario names
(:mod:`coman_drake.controllers.paper`).
"""

import types

from coman_drake.controllers import paper
from coman_drake.controllers.loop import StabilizerLoop, StabilizerParts

#: The kinds by name.
KINDS = {
    "paper": types.SimpleNamespace(
        Add=paper.AddPaperStabilizer, SensorOptions=paper.SensorOptions,
        EXPORTED_BLOCKS=("terrain_estimator", "admittance", "attitude", "com_ik")),
}

__all__ = ["KINDS", "StabilizerLoop", "StabilizerParts"]
