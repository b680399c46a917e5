"""Scenarios: typed dataclasses loaded from strict YAML (``yaml_load_typed``) and validated.

Every field has a default; unknown keys, malformed YAML and out-of-range values fail before any
simulation with a :class:`ScenarioError` naming the field, its value and the accepted range.
The parameter dataclasses of each block live in the block's own module and are nested here.
"""

import dataclasses
import re
import typing
from pathlib import Path

import yaml
from pydrake.common.yaml import yaml_dump_typed, yaml_load_typed

from coman_drake._internal.config import Accepted, Config, Field, PlainYaml, PopMapping, Validate
from coman_drake.extensions import EXTENSIONS, ExpandExtensions
from coman_drake.extensions.com_filter import ComFilterParams
from coman_drake.extensions.imu_latency import ImuLatencyParams
from coman_drake.extensions.sag_compensation import SagCompensationParams
from coman_drake.extensions.stance_anchor import StanceAnchorParams
from coman_drake.extensions.support_authority import SupportAuthorityParams
from coman_drake.extensions.torso_feedback import TorsoFeedbackParams
from coman_drake.robot.disturbances import PendulumParams, Push
from coman_drake.robot.model import ROBOT_MODELS, ArmServoParams, StandingPose
from coman_drake.robot.platform import PlatformParams
from coman_drake.robot.sensor_faults import SensingParams
from coman_drake.robot.series_elastic_actuators import CALIBRATED_SERVO_GAINS, SeaParams
from coman_drake.stabilizer.admittance_controller import AdmittanceParams
from coman_drake.stabilizer.com_inverse_kinematics import ComInverseKinematicsParams
from coman_drake.stabilizer.gait import WalkInPlaceParams
from coman_drake.stabilizer.terrain_estimator import TerrainEstimatorParams

CONTACT_MODELS = ("point", "hydroelastic")


class ScenarioError(ValueError):
    """A scenario that cannot be run: malformed YAML, an unknown key or a value out of range."""


@dataclasses.dataclass
class ContactParams(Config):
    """Sole–plate contact (SAP solver in a discrete plant).

    Attributes:
        model: ``point`` (4 corner spheres per sole, the default) or ``hydroelastic``
            (a compliant hydroelastic sole box against the rigid plate).
        friction_coefficient: Coulomb friction, static = dynamic (assumption: rubber on wood).
        point_stiffness_N_per_m: point-contact stiffness of each corner sphere.
        hunt_crossley_dissipation_s_per_m: Hunt–Crossley dissipation of the point contacts
            (used by Drake's TAMSI/lagged/similar solvers; SAP uses ``relaxation_time_s``).
        relaxation_time_s: SAP's linear dissipation time constant of every contact: the
            contact damping is relaxation_time_s × stiffness (0.1 s: Drake's default).
        hydroelastic_modulus_Pa: modulus of the compliant sole box (hydroelastic only).
        sole_box_thickness_m: thickness of the compliant sole box (hydroelastic only).
    """


    VALIDATE_ON_INIT = False  # a scenario section: checked with its path
    PREFIX = "contact"

    model: str = Field("point", choices=CONTACT_MODELS)
    friction_coefficient: float = Field(1.0, "", "(0, 3]")
    point_stiffness_N_per_m: float = Field(1.0e6, "N/m", "(0, inf)")
    hunt_crossley_dissipation_s_per_m: float = Field(20.0, "s/m", "[0, inf)")
    relaxation_time_s: float = Field(0.1, "s", "[0, 1]")
    hydroelastic_modulus_Pa: float = Field(5.0e6, "Pa", "(0, inf)")
    sole_box_thickness_m: float = Field(0.01, "m", "(0, 0.025]")


@dataclasses.dataclass
class RobotParams(Config):
    """The robot: its model, its standing pose and its actuators.

    Attributes:
        model: the robot simulated and the controller's model of it (its m, l, I: Table 1):
            ``lower_body`` (15.95 kg; the default) or ``whole_body`` (with the torso, arms and
            hands, 31.45 kg; the arms held at the named pose "arms hanging").
        arm_servo: the whole body's arm servos (:class:`ArmServoParams`).
        standing: the initial pose and the fixed joint references of the standing pose.
        actuators: SEA parameters (:class:`SeaParams`). A scenario loaded with ``model:
            whole_body`` takes the whole body's calibrated servo gains for every field it does
            not set (``SeaParamsFor``); ``runs.experiments.WithRobot`` does the same for a loaded
            scenario.
        mass_scale: the simulated robot's link masses and rotational inertias times this
            (dimensionless, 0.5-1.5; default 1.0, the model file's values). The controller keeps
            the nominal masses: a model-uncertainty parameter (the Monte Carlo of ``model_uncertainty``).
    """


    VALIDATE_ON_INIT = False  # a scenario section: checked with its path
    PREFIX = "robot"

    model: str = Field("lower_body", choices=ROBOT_MODELS)
    arm_servo: ArmServoParams = Field(factory=ArmServoParams)
    standing: StandingPose = Field(factory=StandingPose)
    actuators: SeaParams = Field(factory=SeaParams)
    mass_scale: float = Field(1.0, "", "[0.5, 1.5]")


#: The stabilisers of this package a scenario may select by name (``controller.kind``); any
#: other stabiliser is named by its import path, ``package.module:Class``
#: (``coman_drake.controllers``).
CONTROLLER_KINDS = ("paper", "dcm")
#: A stabiliser named by import path: ``package.module:Class``.
KIND_IMPORT_PATH = re.compile(r"^[A-Za-z_][\w]*(\.[A-Za-z_][\w]*)*:[A-Za-z_][\w]*$")


@dataclasses.dataclass
class ControllerParams(Config):
    """The stabiliser (used by ``MakeStabilizationDiagram``): its kind, the paper's blocks'
    parameters, and the extensions on with their settings.

    Attributes:
        kind: the stabiliser: ``paper`` (Li et al. 2016, Fig. 7), ``dcm`` (a LIPM/DCM
            stabiliser with foot damping), or one registered by its import path,
            ``package.module:Class`` (``coman_drake.controllers``).
        params: the parameters of a stabiliser other than ``paper``, as a mapping its own
            parameter dataclass validates (``controller.params.<field>`` in its messages);
            empty for ``paper``, whose parameters are the sections below.
        extensions: the extensions on (``coman_drake.extensions``): names, or a preset's name
            (``standing``, ``walking``); ``[]`` is the paper's controller alone. A YAML string
            is one name. Default: the ``standing`` preset.
        support_frame: how the sensors orient Σ_B (a choice the paper leaves; decision record):
            ``estimate`` (z along the normal of the estimated terrain α̂, so Σ_B stays on the
            terrain while the feet tilt about an edge) or ``feet`` (the mean sole normal).
        terrain: the terrain inclination estimator (eqs. 14-20); its switches give the paper's
            baselines (``use_contact_logic``, ``adapt_equilibrium``).
        admittance: the admittance controller (eqs. 10-13, 24, 25); ``enabled: false`` is the
            no-stabilisation baseline. Default: the ``measured`` discretisation (the project's
            choice where the paper leaves one; decision record) with both of eq. 5's rates
            (q̇ and q̇0) through a 2 Hz first-order low-pass (``rate_filter_hz``,
            ``filter_equilibrium_rate``; chosen on exp2 with the robot's own sensing, decision
            record). The walking scenarios set 5 Hz.
        ik: the COM inverse kinematics.
        sag_compensation: the settings of that extension (read only when it is on; the
            defaults of every extension's settings are the shipped scenarios').
        stance_anchor: the settings of that extension.
        com_filter: the settings of that extension.
        torso_feedback: the settings of that extension.
        support_authority: the settings of that extension.
        imu_latency_compensation: the settings of that extension.
    """

    VALIDATE_ON_INIT = False  # a scenario section: checked with its path
    PREFIX = "controller"

    kind: str = Field("paper")
    # Read from YAML as a plain mapping (the kind's own dataclass types it; LoadScenario).
    params: typing.Dict[str, float] = dataclasses.field(default_factory=dict)
    extensions: typing.List[str] = Field(["standing"])
    support_frame: str = Field("estimate", choices=("estimate", "feet"))
    terrain: TerrainEstimatorParams = Field(factory=TerrainEstimatorParams)
    admittance: AdmittanceParams = Field(factory=lambda: AdmittanceParams(
        discretization="measured", rate_filter_hz=2.0, filter_equilibrium_rate=True))
    ik: ComInverseKinematicsParams = Field(factory=ComInverseKinematicsParams)
    # The settings of the extensions that have some (coman_drake.extensions).
    sag_compensation: SagCompensationParams = Field(factory=SagCompensationParams)
    stance_anchor: StanceAnchorParams = Field(factory=StanceAnchorParams)
    com_filter: ComFilterParams = Field(factory=ComFilterParams)
    torso_feedback: TorsoFeedbackParams = Field(factory=TorsoFeedbackParams)
    support_authority: SupportAuthorityParams = Field(factory=SupportAuthorityParams)
    imu_latency_compensation: ImuLatencyParams = Field(factory=ImuLatencyParams)

    def ActiveExtensions(self) -> tuple:
        """The names of the extensions on, presets expanded, in the registry's order."""
        return ExpandExtensions(self.extensions)

    def _CheckConsistency(self, prefix: str):
        """Every name a known extension or preset, each with the extensions it needs; the kind
        a name of this package's or an import path; params a mapping, empty for ``paper``.
        """
        path = f"{prefix}." if prefix else ""
        ExpandExtensions(self.extensions, f"{path}extensions")
        if self.kind not in CONTROLLER_KINDS and not KIND_IMPORT_PATH.match(self.kind):
            raise ValueError(f"{path}kind = {self.kind!r}: accepted {list(CONTROLLER_KINDS)} or "
                             "an import path package.module:Class (e.g. "
                             "mypkg.stabilizers:AnkleStrategy)")
        if not isinstance(self.params, dict) or not all(isinstance(k, str) for k in self.params):
            raise ValueError(f"{path}params = {self.params!r}: expected a mapping of field names")
        if self.kind == "paper" and self.params:
            raise ValueError(f"{path}params = {self.params!r}: the paper's stabiliser takes its "
                             f"parameters from {path}terrain, {path}admittance and {path}ik; "
                             "params is for the other kinds")


@dataclasses.dataclass
class WalkingParams(Config):
    """Walking in place (paper §3.5, Exp. V; ``coman_drake.stabilizer.gait``).

    Attributes:
        enabled: add the :class:`~coman_drake.stabilizer.gait.WalkInPlacePattern`: its COM offset is
            superimposed on the admittance controller's COM (as an offset of its equilibrium),
            and its sole poses are the COM IK's foot targets.
        pattern: step timing, lift height and sway of the pattern.
    """


    VALIDATE_ON_INIT = False  # a scenario section: checked with its path
    PREFIX = "walking"

    enabled: bool = Field(False)
    pattern: WalkInPlaceParams = Field(factory=WalkInPlaceParams)


@dataclasses.dataclass
class AnalysisParams(Config):
    """How a run is logged, ended on a fall, and evaluated (DESIGN.md §5, §7).

    Attributes:
        log_period_s: logging period of every signal (s).
        event_time_s: time of the release or impact from which ``settle_time_s`` counts (s),
            at most the scenario's ``duration_s − 1`` (the COP settles against its mean over
            the last second); negative: no event (settle time not computed).
        estimate_start_s: the inclination estimate's error is evaluated after this time (s).
        settle_tolerance_m: the COP has settled once it stays within this distance of its final
            mean (m).
        torso_tilt_fall_deg: waist tilt from vertical past which the run ends as a fall (deg).
        com_outside_fall_s: the run ends as a fall once the COM's ground projection has been
            outside the support polygon this long without a break (s).
        contact_force_min_N: a sole counts as in contact above this normal force (N).
        log_sway: log the body sway angle (``robot.sway``: true and as the robot's sensors
            estimate it, deg) at 100 Hz, the COMTEST benchmark's rate (``sway_true_deg``,
            ``sway_estimated_deg`` at ``t_sway`` in the log).
    """

    VALIDATE_ON_INIT = False  # a scenario section: checked with its path
    PREFIX = "analysis"

    log_period_s: float = Field(0.005, "s", "(0, 0.1]")
    event_time_s: float = Field(-1.0, "s", "[-1, inf)")
    estimate_start_s: float = Field(1.0, "s", "[0, inf)")
    settle_tolerance_m: float = Field(0.01, "m", "(0, 0.1]")
    torso_tilt_fall_deg: float = Field(35.0, "deg", "(0, 90]")
    com_outside_fall_s: float = Field(1.0, "s", "(0, inf)")
    contact_force_min_N: float = Field(10.0, "N", "[0, inf)")
    log_sway: bool = Field(False)


@dataclasses.dataclass
class Scenario(Config):
    """One simulation: plant, platform motion, disturbances, duration.

    Attributes:
        name: a label for the run.
        description: free text.
        duration_s: simulated time (s).
        control_period_s: control period = plant time step (s); every block uses it (DESIGN §3).
        contact: sole–plate contact model.
        platform: platform motion and actuator gains.
        robot: standing pose and actuators.
        pushes: external forces on the waist.
        controller: the stabiliser's parameters (closed-loop runs only).
        analysis: logging, fall detection and evaluation of the run.
        pendulum: the impact pendulum of Exp. III (off by default).
        sensing: the robot's sensing (``ideal`` by default; ``coman``: noise, resolution, range
            and delay of the robot's sensors; timed faults), ``robot.sensor_faults``.
        walking: walking in place, Exp. V (off by default).
    """

    VALIDATE_ON_INIT = False  # checked as a whole (LoadScenario, the builders, the runners)

    name: str = Field("custom")
    description: str = Field("")
    duration_s: float = Field(10.0, "s", "(0, 3600]")
    control_period_s: float = Field(0.001, "s", "(0, 0.01]")
    contact: ContactParams = Field(factory=ContactParams)
    platform: PlatformParams = Field(factory=PlatformParams)
    robot: RobotParams = Field(factory=RobotParams)
    pushes: typing.List[Push] = Field([])
    controller: ControllerParams = Field(factory=ControllerParams)
    analysis: AnalysisParams = Field(factory=AnalysisParams)
    pendulum: PendulumParams = Field(factory=PendulumParams)
    sensing: SensingParams = Field(factory=SensingParams)
    walking: WalkingParams = Field(factory=WalkingParams)

    def validate(self, prefix: str = ""):
        """Raises ScenarioError naming the first field out of its accepted range.

        Every field is checked against its declared range (``_internal.config.Validate``),
        then the times that depend on ``duration_s`` (s) (:meth:`_validate_timing`), so a
        changed duration is checked again here.
        """
        try:
            Validate(self, prefix)
        except ScenarioError:
            raise
        except ValueError as e:
            raise ScenarioError(str(e)) from None
        return self

    def _CheckConsistency(self, prefix: str):
        """The times that must fit in the run (:meth:`_validate_timing`), and the extensions on
        against the rest of the scenario (:meth:`_validate_extensions`).
        """
        self._validate_timing()
        self._validate_extensions()

    def _validate_extensions(self):
        """A walking-only extension needs ``walking.enabled``; each extension's own checks."""
        for name in self.controller.ActiveExtensions():
            extension = EXTENSIONS[name]
            if extension.WALKING_ONLY and not self.walking.enabled:
                raise ValueError(f"controller.extensions: {name!r} acts on the walking pattern: it "
                                 "needs walking.enabled: true (or take it off the list)")
            extension(None).Check(self, "controller")

    def _validate_timing(self):
        """Checks the times that must fit in the run of ``duration_s`` seconds.

        Each field has passed its own range check already. Refused, naming the field:
        ``analysis.event_time_s`` ≥ 0 later than ``duration_s − 1`` s (the settle time compares
        the COP with its mean over the run's last second, ``runs.metrics.SettleTime``; negative:
        no event, always accepted); a push whose ``start_s`` is at or after the run's end (it
        would never act); a ``ramp`` push whose ``rise_s`` exceeds its ``duration_s``, or whose
        ``rise_s + fall_s`` does (either way it is released before it reaches ``force_N``, its
        documented peak). The other shapes ignore ``rise_s`` and ``fall_s``.

        Raises:
            ValueError: ``"<field> = <value>: accepted range [lo, hi] s"``, the bound named.
        """
        end = self.duration_s
        for i, push in enumerate(self.pushes):
            prefix = f"pushes[{i}]"
            _at_most(f"{prefix}.start_s", push.start_s, end, f"duration_s = {end:g}",
                     hi_open=True, note="a push must start before the run ends")
            if push.shape == "ramp":
                _at_most(f"{prefix}.rise_s", push.rise_s, push.duration_s,
                         f"{prefix}.duration_s = {push.duration_s:g}")
                hi = push.duration_s - push.rise_s
                _at_most(f"{prefix}.fall_s", push.fall_s, hi,
                         f"{prefix}.duration_s − {prefix}.rise_s = {hi:g}",
                         note="a ramp push must reach its peak force_N")
        for i, fault in enumerate(self.sensing.faults):
            _at_most(f"sensing.faults[{i}].start_s", fault.start_s, end, f"duration_s = {end:g}",
                     hi_open=True, note="a fault must start before the run ends")
        event = self.analysis.event_time_s
        if event >= 0.0:
            hi = end - 1.0
            _at_most("analysis.event_time_s", event, hi, f"duration_s − 1 = {hi:g}",
                     extra=" or < 0 for no event",
                     note="the settle time needs the run's last second after the event")


#: Slack (s) of the timing checks, so that e.g. rise_s + fall_s = 0.1 + 0.2 fits 0.3 s.
_TIME_TOLERANCE_S = 1e-9


def _at_most(field, value, hi, hi_label, hi_open=False, extra="", note=""):
    """Raises ValueError unless 0 ≤ ``value`` ≤ ``hi`` (< with ``hi_open``), times in s.

    The message names ``field``, its value and the accepted range with the bound's name,
    e.g. ``pushes[0].rise_s = 3.0: accepted range [0, pushes[0].duration_s = 2] s``.
    """
    above = value >= hi - _TIME_TOLERANCE_S if hi_open else value > hi + _TIME_TOLERANCE_S
    if value < 0.0 or above:
        raise ValueError(f"{field} = {value}: accepted range [0, {hi_label}{')' if hi_open else ']'}"
                         f" s{extra}" + (f" ({note})" if note else ""))


#: Keys of earlier versions that moved with their concept (an extension, named in
#: ``controller.extensions``) or were tried and rejected: an unknown key that is one of them is
#: refused with where it went. The CHANGELOG lists the same moves.
_MOVED_KEYS = {
    "controller.sag_slope_range_deg": "controller.sag_compensation.slope_range_deg",
    "controller.sag_single_support": "controller.sag_compensation.follow_support",
    "controller.com_filter_hz": "the extension 'com_filter' (controller.com_filter.cutoff_hz)",
    "controller.admittance.equilibrium_filter_hz":
        "the extension 'com_filter' (controller.com_filter.match_equilibrium)",
    "controller.swing_levelling": "the extension 'swing_levelling' in controller.extensions",
    "controller.torso_feedback_gain_xy":
        "the extension 'torso_feedback' (controller.torso_feedback.gain_xy)",
    "controller.torso_feedback_filter_hz":
        "the extension 'torso_feedback' (controller.torso_feedback.filter_hz)",
    "controller.admittance.single_support_authority_xy":
        "the extension 'support_authority' (controller.support_authority.authority_xy)",
    "controller.terrain.fresh_feet_only": "the extension 'fresh_feet' in controller.extensions",
    "controller.terrain.double_support_roll_probe":
        "the extension 'roll_probe' in controller.extensions",
    "controller.terrain.double_support_edge_pitch":
        "the extension 'edge_pitch' in controller.extensions",
    "controller.terrain.filter_type":
        "'tracking' is the extension 'tracking_filter' in controller.extensions; the paper's "
        "first-order filter is the block's own",
    "walking.pattern.sway_stop":
        "'settle_step' is the extension 'stopping_step' in controller.extensions",
    "sensing.imu_latency_compensation_ticks":
        "the extension 'imu_latency_compensation' (controller.imu_latency_compensation.ticks)",
    "controller.terrain.edge_hold_max_s":
        "removed: tried and rejected (docs/decisions/0040-rejected-edge-hold.md)",
    "controller.terrain.per_axis_bands":
        "removed: tried and rejected (docs/decisions/0041-rejected-per-axis-bands.md)",
    "controller.admittance.single_support_stiffness":
        "removed: tried and rejected (docs/decisions/0042-rejected-one-foot-stiffness-schedule.md)",
    "controller.admittance.single_support_damping":
        "removed: tried and rejected (docs/decisions/0042-rejected-one-foot-stiffness-schedule.md)",
    "controller.admittance.single_support_authority":
        "removed: tried and rejected (docs/decisions/0043-rejected-scalar-authority.md)",
}


def _check_keys(data, schema, path):
    """Walks YAML data against a dataclass schema; an unknown key or a value of the wrong type
    raises ScenarioError naming its dotted path (and the field's accepted range, where it has one).
    """
    if not dataclasses.is_dataclass(schema):
        return
    if not isinstance(data, dict):
        name = path.removeprefix("controller.")
        switch = (f"; an extension is switched on by naming {name!r} in controller.extensions, "
                  "this section holds its settings" if isinstance(data, bool)
                  and name in EXTENSIONS else "")
        raise ScenarioError(f"{path or 'scenario'}: expected a mapping of fields, got {data!r}"
                            + switch)
    hints = typing.get_type_hints(schema)
    fields = {f.name: f for f in dataclasses.fields(schema)}
    for key, value in data.items():
        if key not in hints:
            full = f"{path + '.' if path else ''}{key}"
            if full in _MOVED_KEYS:
                raise ScenarioError(f"{full}: no longer a key; now {_MOVED_KEYS[full]}")
            known = ", ".join(sorted(hints))
            raise ScenarioError(f"{full}: unknown key (accepted: {known})")
        _CheckType(value, hints[key], f"{path + '.' if path else ''}{key}",
                   fields[key].metadata if key in fields else {})


#: What a YAML value of each scalar type must be, for the message.
_MUST_BE = {float: "a number", int: "a whole number", bool: "true or false", str: "a string"}


def _CheckType(value, ftype, sub: str, meta):
    """Checks one YAML value against its field's type hint (scalars, nested dataclasses, lists,
    optionals); raises ScenarioError naming ``sub``.
    """
    if typing.get_origin(ftype) is typing.Union:
        if value is None:
            return
        ftype = next(a for a in typing.get_args(ftype) if a is not type(None))
    is_number = isinstance(value, (int, float)) and not isinstance(value, bool)
    wrong = {float: not is_number, int: not (isinstance(value, int) and is_number),
             bool: not isinstance(value, bool), str: not isinstance(value, str)}
    if wrong.get(ftype, False):
        accepted = Accepted(meta)
        raise ScenarioError(f"{sub} = {value!r}: must be {_MUST_BE[ftype]}"
                            + (f"; {accepted}" if accepted else ""))
    if dataclasses.is_dataclass(ftype):
        _check_keys(value, ftype, sub)
    elif typing.get_origin(ftype) in (list, typing.List):
        (item_type,) = typing.get_args(ftype)
        if not isinstance(value, list):
            raise ScenarioError(f"{sub} = {value!r}: expected a list")
        for i, item in enumerate(value):
            _CheckType(item, item_type, f"{sub}[{i}]", meta)


def _ScalarsToLists(data) -> bool:
    """Turns the YAML scalars that stand for one-element lists into lists: ``sensing.faults[i].
    value`` (a scalar means every axis) and ``controller.extensions`` (a string is one name, e.g.
    a preset's). Returns whether anything changed.
    """
    controller = data.get("controller") if isinstance(data, dict) else None
    changed = False
    if isinstance(controller, dict) and isinstance(controller.get("extensions"), str):
        controller["extensions"] = [controller["extensions"]]
        changed = True
    sensing = data.get("sensing") if isinstance(data, dict) else None
    faults = sensing.get("faults") if isinstance(sensing, dict) else None
    for fault in faults if isinstance(faults, list) else []:
        if isinstance(fault, dict) and isinstance(fault.get("value"), (int, float)) \
                and not isinstance(fault.get("value"), bool):
            fault["value"] = [fault["value"]]
            changed = True
    return changed


#: The shipped scenarios (``coman_drake/runs/scenarios/*.yaml``): what ``base: <name>`` names.
SHIPPED_SCENARIOS_DIR = Path(__file__).resolve().parent / "runs" / "scenarios"


def DeepMerge(base, overlay):
    """``overlay`` over ``base`` (YAML data): mappings merge key by key, recursively; any other
    value of ``overlay`` (a number, a string, a list, null) replaces ``base``'s.
    """
    if isinstance(base, dict) and isinstance(overlay, dict):
        merged = dict(base)
        for key, value in overlay.items():
            merged[key] = DeepMerge(base[key], value) if key in base else value
        return merged
    return overlay


def _ReadSource(source):
    """(YAML text, the file's path or None) of a path or of YAML text."""
    if isinstance(source, Path) or (isinstance(source, str) and "\n" not in source
                                    and ":" not in source):
        path = Path(source)
        if not str(source) or not path.is_file():
            raise ScenarioError(f"scenario file {str(source)!r} does not exist or is not a file")
        try:
            return path.read_text(), path
        except (OSError, UnicodeDecodeError) as e:
            raise ScenarioError(f"scenario file {str(source)!r} cannot be read: {e}") from None
    return source, None


def _BasePath(base, folder) -> Path:
    """The file ``base:`` names: a shipped scenario's name (``exp5``), or a YAML file, relative
    to the folder of the scenario that names it.
    """
    if not isinstance(base, str) or not base:
        raise ScenarioError(f"base = {base!r}: a shipped scenario's name or a YAML file")
    candidates = []
    if base.endswith((".yaml", ".yml")):
        candidates.append(Path(base) if Path(base).is_absolute() else folder / base)
    else:
        candidates += [SHIPPED_SCENARIOS_DIR / f"{base}.yaml", folder / f"{base}.yaml"]
    for path in candidates:
        if path.is_file():
            return path.resolve()
    shipped = sorted(p.stem for p in SHIPPED_SCENARIOS_DIR.glob("*.yaml"))
    raise ScenarioError(f"base = {base!r}: no such scenario (shipped: {shipped}; or a YAML file "
                        f"relative to {str(folder)!r})")


def ScenarioData(source, _chain=()) -> dict:
    """The YAML data of a scenario, its ``base`` merged in (:func:`DeepMerge`, recursively).

    A scenario names its base with ``base: <name or file>`` and then gives only the fields it
    overrides. Malformed YAML, a base that does not exist and a cycle of bases are
    :class:`ScenarioError`.
    """
    text, path = _ReadSource(source)
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as e:
        raise ScenarioError(f"malformed YAML{f' in {str(path)!r}' if path else ''}: {e}") \
            from None
    data = {} if data is None else data
    if not isinstance(data, dict):
        raise ScenarioError(f"scenario: expected a mapping of fields, got {data!r}")
    if "base" not in data:
        return data
    base = _BasePath(data.pop("base"), path.resolve().parent if path else Path.cwd())
    if base in _chain or (path is not None and base == path.resolve()):
        raise ScenarioError(f"base {str(base)!r}: a cycle of bases")
    chain = _chain + ((path.resolve(),) if path else ())
    return DeepMerge(ScenarioData(base, chain + (base,)), data)


def _WithModelDefaults(data: dict) -> dict:
    """``data`` over its robot model's calibrated servo gains (the lower body's: the defaults)."""
    robot = data.get("robot")
    model = robot.get("model") if isinstance(robot, dict) else None
    gains = CALIBRATED_SERVO_GAINS.get(model) if isinstance(model, str) else None
    return DeepMerge({"robot": {"actuators": dict(gains)}}, data) if gains else data


def LoadScenario(source, schema=Scenario):
    """Loads and validates a scenario.

    Args:
        source: a path to a YAML file, or YAML text (a string containing a newline or ``:``).
            It may name a base (``base: exp5``, or a YAML file relative to it) and give only
            the fields it overrides (:func:`ScenarioData`).
        schema: the scenario dataclass (``Scenario`` or a subclass).

    Raises:
        ScenarioError: on malformed YAML, unknown keys, wrong types or out-of-range values.
    """
    data = _WithModelDefaults(ScenarioData(source))
    _ScalarsToLists(data)  # ``value: 3`` is ``value: [3]``; ``extensions: walking`` a list
    params = PopMapping(data, "controller", "params", ScenarioError)
    _check_keys(data, schema, "")
    try:
        scenario = yaml_load_typed(schema=schema, data=yaml.safe_dump(data))
    except (RuntimeError, ValueError, TypeError) as e:
        raise ScenarioError(f"scenario does not match its schema: {e}") from None
    scenario.controller.params = params
    return scenario.validate()


def DumpScenario(scenario) -> str:
    """The scenario as YAML text (``yaml_dump_typed``; ``controller.params`` as plain YAML), for
    writing beside results; :func:`LoadScenario` reads it back.
    """
    params = scenario.controller.params
    if not params:  # no params line: the text (and every run id hashed from it) as before
        return yaml_dump_typed(scenario).replace("\n  params: {}\n", "\n", 1)
    bare = dataclasses.replace(scenario, controller=dataclasses.replace(scenario.controller,
                                                                         params={}))
    data = yaml.safe_load(yaml_dump_typed(bare))
    data["controller"]["params"] = PlainYaml(params)
    return yaml.safe_dump(data, sort_keys=False)


__all__ = ["CONTACT_MODELS", "CONTROLLER_KINDS", "KIND_IMPORT_PATH", "ContactParams", "ControllerParams",
           "DeepMerge", "DumpScenario", "LoadScenario", "RobotParams", "SHIPPED_SCENARIOS_DIR",
           "Scenario", "ScenarioData", "ScenarioError"]
