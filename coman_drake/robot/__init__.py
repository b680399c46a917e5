"""The plant side of Fig. 7: what the real robot and its lab are.

The COMAN lower body and its model files (:mod:`.model`), the tilting platform's motion
(:mod:`.platform`), the robot's sensors (:mod:`.sensors`), its position-controlled series-elastic
actuators (:mod:`.series_elastic_actuators`) and the disturbances applied to it
(:mod:`.disturbances`). Imports only :mod:`coman_drake._internal`.
"""
