"""The paper's experiments as scenarios and runs of the closed loop.

``RunExperiment(scenario)`` builds :func:`MakeStabilizationDiagram`'s closed loop with loggers
(added in its ``prebuild`` hook) and a fall monitor, simulates it, and returns the metrics
(:mod:`coman_drake.runs.metrics`) and the log. The experiments ship as YAML scenarios in
``coman_drake/runs/scenarios/`` (``LoadExperiment("exp4")``); each has the paper's baseline
(``EXPERIMENTS``) which ``coman-drake run`` runs beside it.
"""

import copy
import dataclasses
from pathlib import Path

import numpy as np
from pydrake.systems.analysis import Simulator
from pydrake.systems.primitives import LogVectorOutput, Multiplexer

from coman_drake.controllers import ResolveKind
from coman_drake.controllers.paper import PaperStabilizer
from coman_drake.diagram import MakeStabilizationDiagram, SetInitialState
from coman_drake.robot.model import ROBOT_MODELS
from coman_drake.robot.series_elastic_actuators import SeaParams, SeaParamsFor
from coman_drake.robot.sway import AddSwayAngle
from coman_drake.runs.metrics import (  # noqa: F401 (re-exported: the metrics' old home)
    ComputeMetrics,
    NetCop,
    SettleTime,
    SupportMargin,
    SupportMargins,
    WalkingMetrics,
)
from coman_drake.runs.monitor import (
    ComOutsideSupport,
    FallCriteria,
    FallMonitor,
    SimulateMonitored,
)
from coman_drake.runs.stacked_log import StackedLog
from coman_drake.scenario import LoadScenario, Scenario, ScenarioError

SCENARIO_DIR = Path(__file__).resolve().parent / "scenarios"
#: The body sway's logging period with ``analysis.log_sway``, s (COMTEST's 100 Hz).
SWAY_LOG_PERIOD_S = 0.01
#: Experiment name → (description, the paper's baseline flag).
EXPERIMENTS = {
    "exp1": ("estimation under pushes on flat ground (Figs. 8-9)", "no_contact_logic"),
    "exp2": ("push the COM forward, release (Fig. 10)", "no_stabilizer"),
    "exp3": ("pendulum impact (Figs. 11-12)", "no_contact_logic"),
    "exp4": ("standing on the platform tilting 5° about x and 8° about y (Figs. 13-15)",
             "no_adaptation"),
    "exp5": ("walking in place on the flat platform (Fig. 16)", "no_stabilizer"),
    "exp5-sagittal": ("walking in place, platform pitching to −20° (Figs. 17a, 18a)",
                      "no_stabilizer"),
    "exp5-lateral": ("walking in place, platform rolling to −15° (Figs. 17b, 18b)",
                     "no_stabilizer"),
}
BASELINE_FLAGS = ("no_stabilizer", "no_contact_logic", "no_adaptation")

#: Sensor outputs logged in every run: (system name, port name); the stabiliser's own
#: diagnostics (``Stabilizer.DIAGNOSTICS``) are logged beside them.
SENSORS_LOGGED = (
    ("sensors", "imu_rpy"), ("sensors", "cop_l"), ("sensors", "cop_r"),
    ("sensors", "force_z_l"), ("sensors", "force_z_r"), ("sensors", "sensor_position_l"),
    ("sensors", "sensor_position_r"), ("sensors", "com_B"), ("sensors", "true_platform_angles"),
    ("sensors", "true_com_W"), ("sensors", "true_torso_tilt"), ("sensors", "true_sole_pose_l_W"),
    ("sensors", "true_sole_pose_r_W"), ("sensors", "true_foot_tilt"),
    ("sensors", "true_platform_pose_W"), ("pushes", "push_force"),
)
#: What a run of the paper's stabiliser logs: the sensors and the Fig. 7 blocks' diagnostics.
LOGGED = SENSORS_LOGGED + PaperStabilizer.DIAGNOSTICS

#: Logged in walking runs as well (the pattern's plan); with the swing-sole levelling also the
#: correction's angle (``swing_levelling.levelling_angle``, rad, [l_sole, r_sole]).
WALKING_LOGGED = (("gait", "com_offset"), ("gait", "support_phase"), ("gait", "step_count"),
                  ("gait", "foot_pose_l"), ("gait", "foot_pose_r"))


def LoadExperiment(name: str) -> Scenario:
    """The shipped scenario of experiment ``name`` (``exp1`` … ``exp4``)."""
    if name not in EXPERIMENTS:
        raise ScenarioError(f"unknown experiment {name!r}: accepted {sorted(EXPERIMENTS)} or a "
                            "path to a YAML scenario")
    return LoadScenario(SCENARIO_DIR / f"{name}.yaml")


def PaperOnly(scenario: Scenario) -> Scenario:
    """A copy of ``scenario`` with the paper's controller alone: ``controller.kind`` paper and no
    extension (``--paper-only``). The paper's own parameters (and the choices it leaves, such as
    the discretisation of eq. 5) are kept.
    """
    sc = copy.deepcopy(scenario)
    sc.controller.kind = "paper"
    sc.controller.extensions = []
    return sc.validate()


def WithController(scenario: Scenario, kind: str) -> Scenario:
    """A copy of ``scenario`` with the stabiliser ``kind`` (``--controller``): its parameters
    kept when the kind is the scenario's own, else the kind's defaults (``params: {}``).
    """
    sc = copy.deepcopy(scenario)
    if kind != sc.controller.kind:
        sc.controller.kind = kind
        sc.controller.params = {}
    return sc.validate()


def WithRobot(scenario, model: str):
    """A copy of ``scenario`` on robot ``model`` (``lower_body`` | ``whole_body``): the model set,
    and every actuator field still at the former model's calibrated value moved to the new
    model's (a field the scenario changed is kept). What ``--robot`` does on the runners.
    """
    if model not in ROBOT_MODELS:
        raise ValueError(f"--robot {model!r}: accepted {' | '.join(ROBOT_MODELS)}")
    old = scenario.robot.model
    if old == model:
        return scenario
    before, after = SeaParamsFor(old), SeaParamsFor(model)
    actuators = dataclasses.replace(scenario.robot.actuators, **{
        f.name: getattr(after, f.name) for f in dataclasses.fields(SeaParams)
        if getattr(scenario.robot.actuators, f.name) == getattr(before, f.name)})
    robot = dataclasses.replace(scenario.robot, model=model, actuators=actuators)
    return dataclasses.replace(scenario, robot=robot).validate()


def ApplyBaseline(scenario: Scenario, flag: str) -> Scenario:
    """A copy of ``scenario`` with one of the paper's baselines switched on: the paper's
    stabiliser (kind ``paper``, whatever the scenario's kind) with that switch.
    """
    if flag not in BASELINE_FLAGS:
        raise ValueError(f"baseline {flag!r}: accepted {list(BASELINE_FLAGS)}")
    sc = dataclasses.replace(scenario)
    ctrl = dataclasses.replace(sc.controller, kind="paper", params={})
    ctrl.terrain = dataclasses.replace(ctrl.terrain)
    ctrl.admittance = dataclasses.replace(ctrl.admittance)
    if flag == "no_stabilizer":
        ctrl.admittance.enabled = False
    elif flag == "no_contact_logic":
        ctrl.terrain.use_contact_logic = False
    else:
        ctrl.terrain.adapt_equilibrium = False
    sc.controller = ctrl
    sc.name = f"{scenario.name}-{flag.replace('_', '-')}"
    return sc.validate()


def RunExperiment(scenario: Scenario, meshcat=None, progress=None):
    """Simulates the closed loop of ``scenario``; ends cleanly on a fall or a divergence.

    The run stops at a fall (``metrics["fell"]``) or a numerical failure (``metrics["diverged"]``:
    a non-finite state, or a ``RuntimeError`` of the simulator such as a contact-solver failure);
    the metrics are computed from what was logged until then (:mod:`coman_drake.runs.monitor`).

    Returns:
        (metrics, log): the metrics dict (DESIGN.md §5) and the log (every logged signal, with
        ``t``; time series sampled every ``analysis.log_period_s``; walking runs add
        ``force_z_tick`` (N, 2: [left, right] F_z, N) sampled every control tick at ``t_tick``;
        with ``analysis.log_sway``, ``sway_true_deg``, ``sway_estimated_deg`` and
        ``sway_platform_deg`` (N, 2: about x, about y; the plate's true angles) at ``t_sway``,
        every 0.01 s).
    """
    scenario.validate()
    period = scenario.analysis.log_period_s
    loggers, built = {}, {}

    def prebuild(builder, parts):
        # One logger for every signal (StackedLog: one logging event per period).
        systems = parts.systems()
        logged = SENSORS_LOGGED + ResolveKind(scenario.controller.kind).DIAGNOSTICS + (
            WALKING_LOGGED if parts.stabilizer.gait is not None else ())
        if parts.stabilizer.swing_levelling is not None:
            logged += (("swing_levelling", "levelling_angle"),)
        ports = {name: parts.coman.sensor(name) if sys == "sensors" else
                 systems[sys].GetOutputPort(name) for sys, name in logged}
        loggers["all"] = StackedLog(builder, ports, period)
        if scenario.analysis.log_sway:
            sway = AddSwayAngle(builder, parts.coman.plant, parts.coman.robot, parts.coman.sensor)
            both = builder.AddNamedSystem("logged_sway", Multiplexer([2, 2, 2]))
            builder.Connect(sway.GetOutputPort("sway_true_deg"), both.get_input_port(0))
            builder.Connect(sway.GetOutputPort("sway_estimated_deg"), both.get_input_port(1))
            builder.Connect(parts.coman.sensor("true_platform_angles"), both.get_input_port(2))
            loggers["sway"] = LogVectorOutput(both.get_output_port(), builder, SWAY_LOG_PERIOD_S)
        if parts.stabilizer.gait is not None:
            # The vertical forces at every control tick as well: the walking metrics average
            # them over each logging period (an impact lasts a tick or two, and a sample every
            # log_period_s would catch it or not by chance; runs.metrics.PhaseAveragedForce).
            ticks = builder.AddNamedSystem("logged_force_ticks", Multiplexer([1, 1]))
            for i, side in enumerate("lr"):
                builder.Connect(parts.coman.sensor(f"force_z_{side}"), ticks.get_input_port(i))
            loggers["ticks"] = LogVectorOutput(ticks.get_output_port(), builder,
                                               scenario.control_period_s)
        built["parts"] = parts

    diagram = MakeStabilizationDiagram(scenario, meshcat, prebuild=prebuild)
    parts = built["parts"]
    coman = parts.coman
    context = diagram.CreateDefaultContext()
    SetInitialState(diagram, context, scenario)
    simulator = Simulator(diagram, context)
    a = scenario.analysis
    monitor = FallMonitor(
        diagram, coman.sensors, FallCriteria(torso_tilt_max_deg=a.torso_tilt_fall_deg),
        extra_check=ComOutsideSupport(coman.sensors, a.contact_force_min_N, a.com_outside_fall_s))
    simulator.set_monitor(monitor)
    if coman.visualizer is not None:
        coman.visualizer.StartRecording()
    simulator.Initialize()
    wall = SimulateMonitored(simulator, monitor, scenario.duration_s, progress=progress,
                             label=scenario.name)
    if coman.visualizer is not None:
        coman.visualizer.StopRecording()
        coman.visualizer.PublishRecording()
    log = loggers["all"].Read(context)
    if "sway" in loggers:
        sway_log = loggers["sway"].FindLog(context).data()
        log["sway_true_deg"], log["sway_estimated_deg"] = sway_log[:2].T.copy(), sway_log[2:4].T.copy()
        log["sway_platform_deg"] = np.degrees(sway_log[4:]).T
        log["t_sway"] = loggers["sway"].FindLog(context).sample_times().copy()
    if "ticks" in loggers:
        log["force_z_tick"] = loggers["ticks"].FindLog(context).data().T.copy()
        log["t_tick"] = loggers["ticks"].FindLog(context).sample_times().copy()
    counters = {"nonfinite_command_ticks": coman.actuators.NonfiniteCommandTicks(
        coman.actuators.GetMyContextFromRoot(context))}
    ik = parts.stabilizer.com_ik
    if ik is not None and hasattr(ik, "HeldTicks"):
        counters["ik_held_ticks"] = ik.HeldTicks(ik.GetMyContextFromRoot(context))
    metrics = ComputeMetrics(log, scenario, monitor, wall, counters)
    return metrics, log


__all__ = ["ApplyBaseline", "BASELINE_FLAGS", "EXPERIMENTS", "LOGGED", "LoadExperiment", "PaperOnly",
           "RunExperiment", "SENSORS_LOGGED", "WALKING_LOGGED", "WithController"]
