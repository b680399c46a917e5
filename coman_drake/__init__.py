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


# ---- names that moved when our extensions left the paper's blocks ---------------------------------
# Importing one by its old path still works and warns with the new one (DeprecationWarning).

import importlib as _importlib  # noqa: E402
import importlib.abc as _importlib_abc  # noqa: E402
import importlib.util as _importlib_util  # noqa: E402
import sys as _sys  # noqa: E402
import warnings as _warnings  # noqa: E402

#: Old module path → new module path.
MOVED_MODULES = {
    "coman_drake.stabilizer.sag_compensation": "coman_drake.extensions.sag_compensation",
    "coman_drake.stabilizer.swing_levelling": "coman_drake.extensions.swing_levelling",
}
#: Old module path → {name: new module path} for names that left a module that stays.
MOVED_NAMES = {
    "coman_drake.stabilizer.filters": {"StanceAnchor": "coman_drake.extensions.stance_anchor",
                                       "StanceAnchor_": "coman_drake.extensions.stance_anchor"},
    "coman_drake.stabilizer.attitude_compensation": {
        "FEEDBACK_GAIN_MAX": "coman_drake.extensions.torso_feedback"},
    "coman_drake.diagram": {"SagTableSpecOf": "coman_drake.extensions.sag_compensation"},
}


class _MovedModule(_importlib_abc.MetaPathFinder, _importlib_abc.Loader):
    """Imports an old module path as a copy of the module it moved to, with a warning."""

    def find_spec(self, fullname, path=None, target=None):
        if fullname not in MOVED_MODULES:
            return None
        return _importlib_util.spec_from_loader(fullname, self)

    def create_module(self, spec):
        return None  # the default module object

    def exec_module(self, module):
        new = MOVED_MODULES[module.__name__]
        _warnings.warn(f"{module.__name__} moved to {new}; import it from there",
                       DeprecationWarning, stacklevel=2)
        module.__dict__.update({k: v for k, v in vars(_importlib.import_module(new)).items()
                                if not k.startswith("__")})


def _MovedNameGetter(old_module: str, moved: dict):
    def __getattr__(name):
        if name not in moved:
            raise AttributeError(f"module {old_module!r} has no attribute {name!r}")
        _warnings.warn(f"{old_module}.{name} moved to {moved[name]}.{name}; import it from there",
                       DeprecationWarning, stacklevel=2)
        return getattr(_importlib.import_module(moved[name]), name)
    return __getattr__


if not any(isinstance(f, _MovedModule) for f in _sys.meta_path):
    _sys.meta_path.append(_MovedModule())
for _old, _moved in MOVED_NAMES.items():
    _importlib.import_module(_old).__getattr__ = _MovedNameGetter(_old, _moved)
