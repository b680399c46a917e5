"""Constants and small helpers shared by the analysis modules: the paper's gain sets, the
stability maps' periods and delays, the foot geometry of the wrong-action model and the axis names.
"""

#: Paper, Section 3: (K_d [x, y] in N·m/rad, B_d [x, y] in N·m·s/rad) for standing ...
STANDING_GAINS = ([225.0, 110.0], [135.0, 50.0])
#: ... and for walking in place.
WALKING_GAINS = ([800.0, 110.0], [400.0, 80.0])

#: Control periods (s) and sensor delays (ticks) of the stability maps.
MAP_PERIODS_S = (0.001, 0.002, 0.005, 0.01)
MAP_DELAYS_TICKS = (0, 1, 2, 3, 4, 5)

#: Foot geometry for ``WrongActionSpectralRadius`` (coman_facts.md, "recommended foot"): the ankle
#: axis is 0.09 m above the sole, 0.06 m in front of the heel and 0.05 m from the sides.
ANKLE_HEIGHT_M = 0.09
EDGE_DISTANCE_M = {"x": 0.05, "y": 0.06}

AXES = ("x", "y")


def AxisIndex(axis) -> int:
    """0 for ``"x"``/0, 1 for ``"y"``/1; ValueError otherwise."""
    if axis in ("x", 0):
        return 0
    if axis in ("y", 1):
        return 1
    raise ValueError(f"axis = {axis!r}: accepted values 'x', 'y'")


__all__ = ["ANKLE_HEIGHT_M", "AXES", "AxisIndex", "EDGE_DISTANCE_M", "MAP_DELAYS_TICKS", "MAP_PERIODS_S",
           "STANDING_GAINS", "WALKING_GAINS"]
