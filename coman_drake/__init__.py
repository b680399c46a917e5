"""coman_drake: the COMAN slope-balance controller of Li et al. (Auton. Robots 2016) in Drake."""

from coman_drake.admittance_controller import (  # noqa: F401
    AdmittanceController,
    AdmittanceController_,
    AdmittanceParams,
)
from coman_drake.attitude_compensation import (  # noqa: F401
    AttitudeCompensation,
    AttitudeCompensation_,
)
from coman_drake.com_inverse_kinematics import (  # noqa: F401
    ComInverseKinematics,
    ComInverseKinematics_,
    ComInverseKinematicsParams,
)
from coman_drake.diagram import (  # noqa: F401
    AddComanOnPlatform,
    MakeComanOnPlatform,
    SetInitialState,
)
from coman_drake.disturbances import Push, PushDisturbance  # noqa: F401
from coman_drake.model import (  # noqa: F401
    COMPLIANT_JOINT_NAMES,
    LEG_JOINT_NAMES,
    PLATFORM_JOINT_NAMES,
    MakeComanPlant,
    ModelFile,
    StandingJointPositions,
    StandingPose,
    StaticStandingState,
)
from coman_drake.platform import AxisMotion, PlatformMotionSource, PlatformParams  # noqa: F401
from coman_drake.scenario import (  # noqa: F401
    ContactParams,
    DumpScenario,
    LoadScenario,
    Scenario,
    ScenarioError,
)
from coman_drake.sensors import ComanSensors, ComanSensors_  # noqa: F401
from coman_drake.series_elastic_actuators import (  # noqa: F401
    SeaParams,
    SeriesElasticActuators,
    SeriesElasticActuators_,
)
from coman_drake.terrain_estimator import (  # noqa: F401
    TerrainEstimator,
    TerrainEstimator_,
    TerrainEstimatorParams,
)

__all__ = [
    "AddComanOnPlatform", "AdmittanceController", "AdmittanceController_", "AdmittanceParams",
    "AttitudeCompensation", "AttitudeCompensation_", "AxisMotion", "COMPLIANT_JOINT_NAMES",
    "ComInverseKinematics", "ComInverseKinematics_", "ComInverseKinematicsParams",
    "ComanSensors", "ComanSensors_", "ContactParams", "DumpScenario", "LEG_JOINT_NAMES",
    "LoadScenario", "MakeComanOnPlatform", "MakeComanPlant", "ModelFile", "PLATFORM_JOINT_NAMES",
    "PlatformMotionSource", "PlatformParams", "Push", "PushDisturbance", "Scenario",
    "ScenarioError", "SeaParams", "SeriesElasticActuators", "SeriesElasticActuators_",
    "SetInitialState", "StandingJointPositions", "StandingPose", "StaticStandingState",
    "TerrainEstimator", "TerrainEstimator_", "TerrainEstimatorParams",
]
