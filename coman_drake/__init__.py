"""coman_drake: the COMAN slope-balance controller of Li et al. (Auton. Robots 2016) in Drake."""

from coman_drake.model import (  # noqa: F401
    COMPLIANT_JOINT_NAMES,
    LEG_JOINT_NAMES,
    PLATFORM_JOINT_NAMES,
    MakeComanPlant,
    ModelFile,
    StandingJointPositions,
    StandingPose,
)

__all__ = [
    "COMPLIANT_JOINT_NAMES",
    "LEG_JOINT_NAMES",
    "MakeComanPlant",
    "ModelFile",
    "PLATFORM_JOINT_NAMES",
    "StandingJointPositions",
    "StandingPose",
]
