"""What an extension is: one of our additions to the paper's controller, as a named part.

An :class:`Extension` has a name (an entry of ``controller.extensions`` and the key of its
settings section ``controller.<name>``), its settings dataclass, and the hooks where it acts.
A hook left alone leaves the paper's loop as it is. The paper's stabiliser
(``coman_drake.controllers.paper``) calls the hooks of the extensions a scenario names, in the
order of the registry (``coman_drake.extensions.EXTENSIONS``), at these points of Fig. 7:

- strategies given to the paper's blocks, where an extension changes an equation:
  :meth:`Extension.SensorStrategies` (the sensors), :meth:`Extension.TerrainStrategies`
  (eqs. 17, 19 and the filter on α̂), :meth:`Extension.AdmittanceStrategies` (eq. 5),
  :meth:`Extension.GaitStrategies` (the walking pattern);
- signal paths added to the loop, where an extension adds a LeafSystem:
  :meth:`Extension.ConditionMeasurements` (between the sensors and the admittance law),
  :meth:`Extension.CommandTorso` (between the attitude compensation and the COM IK),
  :meth:`Extension.CommandFeet` (between the walking pattern and the COM IK),
  :meth:`Extension.OffsetReferences` (added to the COM IK's joint references).

The hooks that add systems receive the loop under construction (``controllers.loop.
StabilizerLoop``): its builder, scenario, control period, standing start, blocks and the named
signals they may replace.
"""


class Extension:
    """Base of an extension (module docstring).

    Class attributes:
        NAME: the extension's name in ``controller.extensions``.
        SETTINGS: its settings dataclass (``controller.<NAME>``), or None.
        WALKING_ONLY: it acts on the walking pattern and needs ``walking.enabled``.
        REQUIRES: the names of the extensions it needs beside it.
    """

    NAME = ""
    SETTINGS = None
    WALKING_ONLY = False
    REQUIRES = ()

    def __init__(self, settings=None):
        self.settings = settings

    def Check(self, scenario, prefix: str):
        """Raises ValueError where the scenario cannot hold this extension (beyond the
        registry's checks of WALKING_ONLY and REQUIRES).
        """

    def SensorStrategies(self, scenario) -> dict:
        """Keyword arguments for the sensors (``robot.sensors.ComanSensors``)."""
        return {}

    def TerrainStrategies(self, loop) -> dict:
        """Keyword arguments for the ``TerrainEstimator`` (its strategies)."""
        return {}

    def AdmittanceStrategies(self, loop) -> dict:
        """Keyword arguments for the ``AdmittanceController`` (its strategies)."""
        return {}

    def GaitStrategies(self, loop) -> dict:
        """Keyword arguments for the ``WalkInPlacePattern`` (its strategies)."""
        return {}

    def ConditionMeasurements(self, loop):
        """Adds systems between the sensors and the admittance law (``loop.signals``:
        ``com_B``, ``sensor_position_l``, ``sensor_position_r``).
        """

    def CommandTorso(self, loop):
        """Adds systems between the attitude compensation and the COM IK
        (``loop.signals["torso_orientation"]``).
        """

    def CommandFeet(self, loop):
        """Adds systems between the walking pattern and the COM IK
        (``loop.signals["foot_pose_l"]``, ``["foot_pose_r"]``).
        """

    def OffsetReferences(self, loop):
        """An output port (12, rad) added to the COM IK's joint references, or None; its value
        at rest is ``loop``'s to read (``OffsetAtRest``).
        """
        return None

    def OffsetAtRest(self, system):
        """The offset (12, rad) of the system :meth:`OffsetReferences` added, at rest."""
        raise NotImplementedError(f"{self.NAME}: no reference offset")


__all__ = ["Extension"]
