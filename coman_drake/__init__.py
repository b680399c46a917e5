"""coman_drake: the COMAN slope-balance controller of Li et al. (Auton. Robots 2016) in Drake.

The public API, re-exported from the packages that hold it (DESIGN.md §1): the plant side
(:mod:`coman_drake.robot`), the controller of Fig. 7 (:mod:`coman_drake.stabilizer`), the scenario,
the builders (:mod:`coman_drake.diagram`) and the runs (:mod:`coman_drake.runs`). Our extensions
of the paper's controller are :mod:`coman_drake.extensions`, the stabiliser kinds
:mod:`coman_drake.controllers`; the analysis and the figures are :mod:`coman_drake.analysis` and
:mod:`coman_drake.plotting`.
"""

from coman_drake.diagram import (  # noqa: F401
    AddComanOnPlatform,
    AddStabilizer,
    MakeComanOnPlatform,
    MakeStabilizationDiagram,
    SetInitialState,
)
from coman_drake.robot.disturbances import Push, PushDisturbance  # noqa: F401
from coman_drake.robot.model import (  # noqa: F401
    COMPLIANT_JOINT_NAMES,
    LEG_JOINT_NAMES,
    PLATFORM_JOINT_NAMES,
    MakeComanPlant,
    ModelFile,
    StandingJointPositions,
    StandingPose,
    StaticStandingState,
)
from coman_drake.robot.platform import AxisMotion, PlatformMotionSource, PlatformParams  # noqa: F401
from coman_drake.robot.sensors import ComanSensors, ComanSensors_  # noqa: F401
from coman_drake.robot.series_elastic_actuators import (  # noqa: F401
    SeaParams,
    SeriesElasticActuators,
    SeriesElasticActuators_,
)
from coman_drake.runs.experiments import (  # noqa: F401
    EXPERIMENTS,
    ApplyBaseline,
    LoadExperiment,
    PaperOnly,
    RunExperiment,
)
from coman_drake.scenario import (  # noqa: F401
    ContactParams,
    ControllerParams,
    DumpScenario,
    LoadScenario,
    Scenario,
    ScenarioError,
)
from coman_drake.stabilizer.admittance_controller import (  # noqa: F401
    AdmittanceController,
    AdmittanceController_,
    AdmittanceParams,
)
from coman_drake.stabilizer.attitude_compensation import (  # noqa: F401
    AttitudeCompensation,
    AttitudeCompensation_,
)
from coman_drake.stabilizer.com_inverse_kinematics import (  # noqa: F401
    ComInverseKinematics,
    ComInverseKinematics_,
    ComInverseKinematicsParams,
)
from coman_drake.stabilizer.terrain_estimator import (  # noqa: F401
    TerrainEstimator,
    TerrainEstimator_,
    TerrainEstimatorParams,
)

__all__ = [
    "AddComanOnPlatform", "AddStabilizer", "ApplyBaseline", "EXPERIMENTS", "LoadExperiment",
    "MakeStabilizationDiagram", "PaperOnly", "RunExperiment", "ControllerParams",
    "AdmittanceController", "AdmittanceController_",
    "AdmittanceParams",
    "AttitudeCompensation", "AttitudeCompensation_", "AxisMotion", "COMPLIANT_JOINT_NAMES",
    "ComInverseKinematics", "ComInverseKinematics_", "ComInverseKinematicsParams",
    "ComanSensors", "ComanSensors_", "ContactParams", "DumpScenario", "LEG_JOINT_NAMES",
    "LoadScenario", "MakeComanOnPlatform", "MakeComanPlant", "ModelFile", "PLATFORM_JOINT_NAMES",
    "PlatformMotionSource", "PlatformParams", "Push", "PushDisturbance", "Scenario",
    "ScenarioError", "SeaParams", "SeriesElasticActuators", "SeriesElasticActuators_",
    "SetInitialState", "StandingJointPositions", "StandingPose", "StaticStandingState",
    "TerrainEstimator", "TerrainEstimator_", "TerrainEstimatorParams",
]
