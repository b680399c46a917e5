"""The builders of coman_drake.diagram: the Fig. 7 wiring (DESIGN §3-§4), the prebuild hook, one
initial state for every caller, and a still robot on a still platform.
"""

import dataclasses

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import Adder, ConstantVectorSource, LogVectorOutput

import coman_drake
from coman_drake.analysis import full_loop
from coman_drake.diagram import (
    AddComanOnPlatform,
    AddStabilizer,
    MakeComanOnPlatform,
    MakeStabilizationDiagram,
    ReferenceJointPositions,
    SetInitialState,
    StabilizationParts,
)
from coman_drake.robot.sensors import SENSOR_GROUPS, SENSOR_OUTPUTS
from coman_drake.scenario import ScenarioError

#: The Fig. 7 blocks: each a difference equation at the control period (DESIGN §3).
FIG7_BLOCKS = ("terrain_estimator", "admittance", "attitude", "com_ik", "actuators")
#: Named systems the prebuild hook's ``parts.systems()`` must hand over in every loop.
HOOK_SYSTEMS = ("plant", "sensors", "actuators", "pushes", "platform_motion", "terrain_estimator",
                "admittance", "attitude", "com_ik", "sag_offset")
#: Sensor outputs the terrain estimator reads, each from the sensor output of the same name.
ESTIMATOR_INPUTS = ("imu_rpy", "foot_orientation_l", "foot_orientation_r", "cop_l", "cop_r",
                    "force_z_l", "force_z_r")


# --- helpers -------------------------------------------------------------------------------------

def _connections(diagram) -> dict:
    """The diagram's connection map by names: (system, input index) -> (system, output index)."""
    return {(dst.get_name(), int(i)): (src.get_name(), int(j))
            for (dst, i), (src, j) in diagram.connection_map().items()}


def source_of(diagram, system_name, input_port_name):
    """(system name, output port name) feeding ``system_name.input_port_name``; None if unconnected."""
    system = diagram.GetSubsystemByName(system_name)
    index = int(system.GetInputPort(input_port_name).get_index())
    source = _connections(diagram).get((system_name, index))
    if source is None:
        return None
    name, j = source
    if name.startswith("sensors_"):  # a sensor group's Demultiplexer: the output it carries
        group = name[len("sensors_"):]
        demux_input = _connections(diagram).get((name, 0))
        assert demux_input == ("sensors", int(diagram.GetSubsystemByName("sensors")
                                              .GetOutputPort(f"group_{group}").get_index()))
        return "sensors", SENSOR_GROUPS[group][j][0]
    return name, diagram.GetSubsystemByName(name).get_output_port(j).get_name()


def unconnected_inputs(diagram, system_name) -> list:
    """Names of the input ports of ``system_name`` that no output of the diagram feeds."""
    system = diagram.GetSubsystemByName(system_name)
    connected = _connections(diagram)
    return [system.get_input_port(i).get_name() for i in range(system.num_input_ports())
            if (system_name, i) not in connected]


def discrete_groups(context) -> list:
    """Copies of every discrete state group of a (root) context."""
    state = context.get_discrete_state()
    return [state.get_vector(i).CopyToVector() for i in range(state.num_groups())]


def subsystem_states(diagram, context) -> dict:
    """{subsystem name: its discrete state (all its groups, concatenated)} for stateful subsystems."""
    out = {}
    for system in diagram.GetSystems():
        sub = system.GetMyContextFromRoot(context)
        if sub.num_discrete_state_groups():
            groups = sub.get_discrete_state()
            out[system.get_name()] = np.concatenate(
                [groups.get_vector(i).CopyToVector() for i in range(groups.num_groups())])
    return out


def plant_positions(diagram, context) -> np.ndarray:
    """Every position of the diagram's plant (robot, platform)."""
    plant = diagram.GetSubsystemByName("plant")
    return plant.GetPositions(plant.GetMyContextFromRoot(context)).copy()


def assert_same_state(groups_a, groups_b):
    """Same number of discrete groups, each bit-identical."""
    assert len(groups_a) == len(groups_b)
    for a, b in zip(groups_a, groups_b):
        np.testing.assert_array_equal(a, b)


# --- fixtures ------------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def standing():
    """The standing closed loop on the still, flat platform, built once with a recording hook."""
    scenario = coman_drake.Scenario()
    calls = []

    def hook(builder, parts):
        calls.append({"builder": builder, "parts": parts, "already_built": builder.already_built(),
                      "reference_q": np.array(parts.stabilizer.reference_q, copy=True)})
        te = parts.systems()["terrain_estimator"]
        calls[-1]["logger"] = LogVectorOutput(te.GetOutputPort("equilibrium"), builder,
                                              scenario.control_period_s)

    diagram = MakeStabilizationDiagram(scenario, prebuild=hook)
    context = diagram.CreateDefaultContext()
    q_ref = SetInitialState(diagram, context, scenario)
    return {"scenario": scenario, "diagram": diagram, "calls": calls, "q_ref": q_ref,
            "groups": discrete_groups(context), "states": subsystem_states(diagram, context),
            "positions": plant_positions(diagram, context)}


@pytest.fixture(scope="module", params=["as shipped", "swing_levelling flipped"])
def walking(request):
    """The walking-in-place closed loop of exp5 (sag tables: slower to build), built once as
    shipped and once with the ``swing_levelling`` extension the other way (both wirings checked).
    """
    scenario = coman_drake.LoadExperiment("exp5")
    if request.param != "as shipped":
        active = list(scenario.controller.ActiveExtensions())
        flipped = ([n for n in active if n != "swing_levelling"] if "swing_levelling" in active
                   else active + ["swing_levelling"])
        controller = dataclasses.replace(scenario.controller, extensions=flipped)
        scenario = dataclasses.replace(scenario, controller=controller).validate()
    captured = {}

    def hook(builder, parts):
        captured["parts"] = parts

    diagram = MakeStabilizationDiagram(scenario, prebuild=hook)
    return {"scenario": scenario, "diagram": diagram, "parts": captured["parts"]}


# --- 1, 2: wiring ----------------------------------------------------------------------------------

def test_standing_loop_is_wired_as_fig7(standing):
    """Standing: every Fig. 7 input comes from the output DESIGN §3 names, and none is left open."""
    d, sc = standing["diagram"], standing["scenario"]
    for name in ESTIMATOR_INPUTS:
        assert source_of(d, "terrain_estimator", name) == ("sensors", name)
    assert source_of(d, "admittance", "equilibrium") == ("terrain_estimator", "equilibrium")
    assert source_of(d, "admittance", "terrain_inclination") == (
        "terrain_estimator", "terrain_inclination")
    for name in ("wrench_l", "wrench_r", "sensor_position_l", "sensor_position_r"):
        assert source_of(d, "admittance", name) == ("sensors", name)
    if d.GetSubsystemByName("admittance").HasInputPort("com_measured"):
        assert source_of(d, "admittance", "com_measured") == ("sensors", "com_B")
    assert source_of(d, "attitude", "equilibrium") == ("terrain_estimator", "equilibrium")
    assert source_of(d, "com_ik", "com_position") == ("admittance", "com_position")
    assert source_of(d, "com_ik", "torso_orientation") == ("attitude", "torso_orientation")
    stabilizer = standing["calls"][0]["parts"].stabilizer
    foot_sources = {stabilizer.systems[f"foot_pose_{side}"].get_name() for side in "lr"}
    assert stabilizer.gait is None
    for side in ("l", "r"):
        name, _ = source_of(d, "com_ik", f"foot_pose_{side}")
        assert isinstance(d.GetSubsystemByName(name), ConstantVectorSource), name
        assert name in foot_sources
    # SEA references = IK references + sag offset.
    add = d.GetSubsystemByName("reference_offsets")
    assert isinstance(add, Adder) and add.num_input_ports() == 2
    assert source_of(d, "actuators", "position_reference") == (
        "reference_offsets", add.get_output_port().get_name())
    inputs = {source_of(d, "reference_offsets", add.get_input_port(i).get_name())
              for i in range(2)}
    sag = d.GetSubsystemByName("sag_offset")
    assert inputs == {("com_ik", "joint_position_reference"),
                      ("sag_offset", sag.get_output_port().get_name())}
    if sag.HasInputPort("equilibrium"):
        assert source_of(d, "sag_offset", "equilibrium") == ("terrain_estimator", "equilibrium")
    # The actuators read the plant's joint state through a C++ selector (the springs act on the
    # true deflection); with ideal sensing it equals the sensors' joint_state bit for bit.
    assert source_of(d, "actuators", "joint_state") == ("true_joint_state", "y0")
    assert source_of(d, "true_joint_state", "u0") == ("plant", "state")
    context = d.CreateDefaultContext()
    SetInitialState(d, context, sc)
    plant = d.GetSubsystemByName("plant")
    robot = plant.GetModelInstanceByName("coman")
    plant_context = plant.GetMyMutableContextFromRoot(context)
    rng = np.random.default_rng(0)  # a moving robot: every joint velocity nonzero
    plant.SetVelocities(plant_context, robot, rng.uniform(-1.0, 1.0, plant.num_velocities(robot)))
    selector = d.GetSubsystemByName("true_joint_state")
    sensors = d.GetSubsystemByName("sensors")
    np.testing.assert_array_equal(
        selector.get_output_port().Eval(selector.GetMyContextFromRoot(context)),
        sensors.GetOutputPort("joint_state").Eval(sensors.GetMyContextFromRoot(context)))
    actuation = plant.get_actuation_input_port(robot).get_name()
    assert source_of(d, "plant", actuation) == ("actuators", "joint_torque")
    if sc.controller.support_frame == "estimate":
        assert source_of(d, "sensors", "support_inclination") == (
            "terrain_estimator", "terrain_inclination")
    for name in FIG7_BLOCKS + ("reference_offsets", "sag_offset", "sensors"):
        assert unconnected_inputs(d, name) == [], name


def test_walking_loop_feeds_gait_into_ik_and_admittance(walking):
    """Walking: gait → IK foot poses, walking_equilibrium → admittance, stance_anchor between."""
    d, sc, parts = walking["diagram"], walking["scenario"], walking["parts"]
    active = sc.controller.ActiveExtensions()
    assert sc.walking.enabled
    assert parts.stabilizer.extensions == active
    assert parts.stabilizer.gait is not None
    assert parts.stabilizer.foot_pose_l is None and parts.stabilizer.foot_pose_r is None
    # The waist command the COM IK gets: the attitude compensation's, through the torso
    # feedback (ours) where it is on.
    torso = ("attitude", "torso_orientation")
    if "torso_feedback" in active and max(sc.controller.torso_feedback.gain_xy) > 0:
        assert source_of(d, "torso_feedback", "torso_orientation") == torso
        assert source_of(d, "torso_feedback", "imu_rpy") == ("sensors", "imu_rpy")
        torso = ("torso_feedback", "torso_orientation")
    else:
        assert not d.HasSubsystemNamed("torso_feedback")
    assert source_of(d, "com_ik", "torso_orientation") == torso
    feet = "gait"
    if "swing_levelling" in active:  # ours: gait → swing_levelling → com_ik
        feet = "swing_levelling"
        assert parts.stabilizer.swing_levelling is not None
        for side in ("l", "r"):
            assert source_of(d, feet, f"foot_pose_{side}") == ("gait", f"foot_pose_{side}")
            assert source_of(d, feet, f"foot_orientation_{side}") == (
                "sensors", f"foot_orientation_{side}")
        assert source_of(d, feet, "torso_orientation") == torso  # the IK's waist command
        assert source_of(d, feet, "swing_weights") == ("gait", "swing_weights")
    else:
        assert parts.stabilizer.swing_levelling is None
        assert not d.HasSubsystemNamed("swing_levelling")
    for side in ("l", "r"):
        assert source_of(d, "com_ik", f"foot_pose_{side}") == (feet, f"foot_pose_{side}")
        assert not d.HasSubsystemNamed(f"foot_pose_{side}")
    q0 = d.GetSubsystemByName("walking_equilibrium")
    assert isinstance(q0, Adder)
    assert source_of(d, "admittance", "equilibrium") == (
        "walking_equilibrium", q0.get_output_port().get_name())
    assert {source_of(d, "walking_equilibrium", q0.get_input_port(i).get_name())
            for i in range(q0.num_input_ports())} == {("terrain_estimator", "equilibrium"),
                                                     ("gait", "equilibrium_offset")}
    # The extensions given to the blocks as strategies (ours): the estimator's state and ports,
    # the pattern's stop.
    te = d.GetSubsystemByName("terrain_estimator")
    assert ("fresh_l" in te.state_names()) == ("fresh_feet" in active)
    assert ("alpha_hat_rate_x" in te.state_names()) == ("tracking_filter" in active)
    assert te.HasInputPort("sole_position_l") == ("roll_probe" in active)
    if "roll_probe" in active:
        for side in "lr":
            assert source_of(d, "terrain_estimator", f"sole_position_{side}") == (
                "sensors", f"sole_position_{side}")
    p = sc.walking.pattern
    assert parts.stabilizer.gait.Sample(p.total_duration_s())["step_count"] == (
        p.num_steps + ("stopping_step" in active))
    # The attitude compensation and the sag offset follow the estimate, not the pattern.
    assert source_of(d, "attitude", "equilibrium") == ("terrain_estimator", "equilibrium")
    positions = "sensors"
    if "stance_anchor" in active:
        assert parts.stabilizer.stance_anchor is not None
        positions = "stance_anchor"
        assert source_of(d, "stance_anchor", "support_phase") == ("gait", "support_phase")
        for name in ("sensor_position_l", "sensor_position_r", "com_B"):
            assert source_of(d, "stance_anchor", name) == ("sensors", name)
    else:
        assert not d.HasSubsystemNamed("stance_anchor")
    for name in ("sensor_position_l", "sensor_position_r"):
        assert source_of(d, "admittance", name) == (positions, name)
    for name in ("wrench_l", "wrench_r"):
        assert source_of(d, "admittance", name) == ("sensors", name)
    ad = d.GetSubsystemByName("admittance")
    if ad.HasInputPort("support_weight_l"):
        assert source_of(d, "admittance", "support_weight_l") == ("gait", "support_weight_l")
    if ad.HasInputPort("com_measured"):
        if "com_filter" in active:
            f = d.GetSubsystemByName("com_filter")
            assert source_of(d, "admittance", "com_measured") == (
                "com_filter", f.get_output_port().get_name())
            assert source_of(d, "com_filter", f.get_input_port().get_name()) == (positions, "com_B")
        else:
            assert source_of(d, "admittance", "com_measured") == (positions, "com_B")
    assert source_of(d, "actuators", "position_reference")[0] == "reference_offsets"
    if "sag_compensation" in active and sc.controller.sag_compensation.follow_support:
        assert source_of(d, "sag_offset", "support_weight_l") == ("gait", "support_weight_l")
    checked = FIG7_BLOCKS + ("gait", "walking_equilibrium", "reference_offsets", "sag_offset",
                             "sensors")
    checked += tuple(n for n in ("stance_anchor", "com_filter", "swing_levelling",
                                 "torso_feedback") if d.HasSubsystemNamed(n))
    for name in checked:
        assert unconnected_inputs(d, name) == [], name


# --- 3: difference equations -------------------------------------------------------------------------

def test_fig7_blocks_are_difference_equations_at_control_period(standing, walking):
    """Each Fig. 7 block in the built loops is a difference equation at the control period."""
    for loop in (standing, walking):
        d, period = loop["diagram"], loop["scenario"].control_period_s
        for name in FIG7_BLOCKS:
            assert d.GetSubsystemByName(name).IsDifferenceEquationSystem() == (True, period), name


# --- 4: the prebuild hook ------------------------------------------------------------------------------

def test_prebuild_hook_called_once_before_build_and_its_logger_records(standing):
    """The prebuild hook runs once, before Build, with (builder, parts); its logger records."""
    d, sc, calls = standing["diagram"], standing["scenario"], standing["calls"]
    assert len(calls) == 1
    call = calls[0]
    assert isinstance(call["builder"], DiagramBuilder)
    assert call["already_built"] is False
    assert isinstance(call["parts"], StabilizationParts)
    systems = call["parts"].systems()
    for name in HOOK_SYSTEMS:
        assert name in systems, name
        assert systems[name].get_name() == name
        assert systems[name] is d.GetSubsystemByName(name), name
    logger = call["logger"]
    assert any(s is logger for s in d.GetSystems())
    context = d.CreateDefaultContext()
    SetInitialState(d, context, sc)
    simulator = Simulator(d, context)
    simulator.AdvanceTo(0.005)
    log = logger.FindLog(context)
    assert log.num_samples() >= 5
    assert log.data().shape[0] == 2
    assert np.all(np.isfinite(log.data()))


# --- 5: one builder, one initial state -------------------------------------------------------------

def test_one_initial_state_with_or_without_hook(standing):
    """SetInitialState gives the same state with or without a hook; its q = the loop's references."""
    sc = standing["scenario"]
    plain = MakeStabilizationDiagram(sc)
    context = plain.CreateDefaultContext()
    q_ref = SetInitialState(plain, context, sc)
    assert_same_state(discrete_groups(context), standing["groups"])
    states = subsystem_states(plain, context)
    assert states.keys() == standing["states"].keys()
    for name, x in states.items():
        np.testing.assert_array_equal(x, standing["states"][name], err_msg=name)
    np.testing.assert_array_equal(plant_positions(plain, context), standing["positions"])
    expected = ReferenceJointPositions(sc)
    assert q_ref.shape == (12,)
    np.testing.assert_allclose(q_ref, expected, rtol=0, atol=1e-12)
    np.testing.assert_allclose(standing["q_ref"], expected, rtol=0, atol=1e-12)
    np.testing.assert_allclose(standing["calls"][0]["reference_q"], expected, rtol=0, atol=1e-12)


def test_quiet_standing_starts_from_the_builders_initial_state(standing, monkeypatch):
    """QuietStanding builds with MakeStabilizationDiagram and starts from SetInitialState's state."""
    built, started = [], []
    real_make, real_set = full_loop.MakeStabilizationDiagram, full_loop.SetInitialState

    def make(*args, **kwargs):
        built.append(real_make(*args, **kwargs))
        return built[-1]

    def set_state(diagram, context, scenario, *args, **kwargs):
        q = real_set(diagram, context, scenario, *args, **kwargs)
        started.append({"diagram": diagram, "q": np.array(q, copy=True),
                        "groups": discrete_groups(context),
                        "positions": plant_positions(diagram, context)})
        return q

    monkeypatch.setattr(full_loop, "MakeStabilizationDiagram", make)
    monkeypatch.setattr(full_loop, "SetInitialState", set_state)
    sc = standing["scenario"]
    diagram, context, info = full_loop.QuietStanding(sc, settle_s=0.01, newton_steps=1)
    assert len(built) == 1 and len(started) == 1
    assert started[0]["diagram"] is built[0] is diagram
    assert_same_state(started[0]["groups"], standing["groups"])
    np.testing.assert_array_equal(started[0]["positions"], standing["positions"])
    np.testing.assert_array_equal(started[0]["q"], standing["q_ref"])
    assert info["settle_s"] == pytest.approx(0.01)


# --- 6: still platform, still robot -------------------------------------------------------------------

def test_still_platform_gives_still_robot(standing):
    """From SetInitialState on the still platform, 20 ms: waist moves < 1e-4 m, torso tilt < 1e-3 rad."""
    d, sc = standing["diagram"], standing["scenario"]
    assert np.all(sc.platform.evaluate(0.0) == 0.0) and np.all(sc.platform.evaluate(0.02) == 0.0)
    context = d.CreateDefaultContext()
    q_held = SetInitialState(d, context, sc)
    sea = d.GetSubsystemByName("actuators")
    # Diagnostic for the message: the SEA reference the loop commands at t = 0 vs the one held.
    commanded = sea.GetInputPort("position_reference").Eval(sea.GetMyContextFromRoot(context))
    step = float(np.max(np.abs(commanded - q_held)))
    plant = d.GetSubsystemByName("plant")
    plant_context = plant.GetMyContextFromRoot(context)
    waist = plant.GetBodyByName("waist", plant.GetModelInstanceByName("coman"))
    tilt_port = d.GetOutputPort("coman.true_torso_tilt")
    p0 = waist.EvalPoseInWorld(plant_context).translation().copy()
    simulator = Simulator(d, context)
    simulator.Initialize()
    moved, tilt = 0.0, abs(float(tilt_port.Eval(context)[0]))
    for k in range(1, 21):
        simulator.AdvanceTo(k * sc.control_period_s)
        moved = max(moved, float(np.linalg.norm(waist.EvalPoseInWorld(plant_context).translation()
                                                - p0)))
        tilt = max(tilt, abs(float(tilt_port.Eval(context)[0])))
    assert context.get_time() == pytest.approx(0.02)
    report = (f"waist moved {moved:.3g} m, torso tilt max {tilt:.3g} rad; at t = 0 the SEA reference "
              f"differs from the references SetInitialState holds by up to {step:.3g} rad")
    assert moved < 1e-4, report
    assert tilt < 1e-3, report


# --- 7: bad input ------------------------------------------------------------------------------------

def test_single_support_authority_without_walking_is_refused():
    """The one-foot authority without walking is refused, naming the extension and
    walking.enabled, by the scenario's check and so by the builder; the bare AddStabilizer of
    an unchecked scenario fails too, the pattern's support weight missing.
    """
    base = coman_drake.Scenario()
    controller = dataclasses.replace(base.controller,
                                     extensions=["standing", "support_authority"])
    scenario = dataclasses.replace(base, controller=controller)
    assert not scenario.walking.enabled
    with pytest.raises(ScenarioError, match="'support_authority'.*walking.enabled"):
        scenario.validate()
    with pytest.raises(ValueError, match="'support_authority'.*walking.enabled"):
        MakeStabilizationDiagram(scenario)
    builder = DiagramBuilder()
    parts = AddComanOnPlatform(builder, scenario,
                               support_from_estimate=scenario.controller.support_frame == "estimate")
    with pytest.raises(ValueError, match="support_weight_l"):
        AddStabilizer(builder, parts, scenario)


def test_swing_levelling_without_walking_is_refused():
    """The swing-sole levelling levels a walking pattern's swing sole: refused without one."""
    base = coman_drake.Scenario()
    controller = dataclasses.replace(base.controller, extensions=["standing", "swing_levelling"])
    scenario = dataclasses.replace(base, controller=controller)
    with pytest.raises(ValueError, match="swing_levelling.*walking.enabled"):
        MakeStabilizationDiagram(scenario)


# --- 8: the open-loop builder ----------------------------------------------------------------------

def test_coman_on_platform_ports():
    """MakeComanOnPlatform: one input coman.position_reference (12) → SEA; every sensor output exported."""
    d = MakeComanOnPlatform(coman_drake.Scenario())
    assert d.num_input_ports() == 1
    port = d.get_input_port(0)
    assert port.get_name() == "coman.position_reference"
    assert port.size() == 12
    assert [(s.get_name(), d_port.get_name()) for s, d_port in
            ((system, system.get_input_port(int(i))) for system, i in d.GetInputPortLocators(
                port.get_index()))] == [("actuators", "position_reference")]
    for name, size in SENSOR_OUTPUTS:
        assert d.HasOutputPort(f"coman.{name}"), name
        assert d.GetOutputPort(f"coman.{name}").size() == size, name


def test_scheduled_authority_without_walking_is_refused_before_simulation():
    """The one-foot authority on exp4 (no walking) is refused while building, naming it."""
    scenario = coman_drake.LoadExperiment("exp4")
    scenario.controller.extensions = list(scenario.controller.extensions) + ["support_authority"]
    with pytest.raises(ValueError, match="support_authority.*walking.enabled"):
        coman_drake.MakeStabilizationDiagram(scenario)


def test_mass_scale_scales_the_simulated_robot_only(standing):
    """``robot.mass_scale`` scales the plant's robot; the COM IK's model keeps the nominal masses
    (model uncertainty: the controller does not know the robot is heavier).
    """
    scenario = coman_drake.LoadExperiment("exp4")
    scenario.robot.mass_scale = 1.1
    diagram = MakeStabilizationDiagram(scenario)
    nominal = standing["diagram"].GetSubsystemByName("plant")
    scaled = diagram.GetSubsystemByName("plant")

    def robot_mass(plant):
        return plant.CalcTotalMass(plant.CreateDefaultContext(),
                                   [plant.GetModelInstanceByName("coman")])

    assert robot_mass(scaled) == pytest.approx(1.1 * robot_mass(nominal), rel=1e-12)
    ik_plant = diagram.GetSubsystemByName("com_ik")._plant
    assert ik_plant.CalcTotalMass(ik_plant.CreateDefaultContext()) == pytest.approx(
        robot_mass(nominal), rel=1e-12)


def test_double_support_roll_probe_reads_the_sole_positions_from_the_sensors():
    """The roll probe extension: the estimator's sole-position ports are fed by the sensors'
    (the paper's estimator has none), and the built loop evaluates.
    """
    base = coman_drake.Scenario()
    scenario = dataclasses.replace(base, controller=dataclasses.replace(
        base.controller, extensions=["standing", "roll_probe"])).validate()
    diagram = MakeStabilizationDiagram(scenario)
    for side in "lr":
        assert source_of(diagram, "terrain_estimator", f"sole_position_{side}") == (
            "sensors", f"sole_position_{side}")
    context = diagram.CreateDefaultContext()
    SetInitialState(diagram, context, scenario)
    te = diagram.GetSubsystemByName("terrain_estimator")
    raw = te.GetOutputPort("terrain_inclination_raw").Eval(
        te.GetMyContextFromRoot(context))
    np.testing.assert_allclose(raw, [0.0, 0.0], atol=1e-6)  # flat, still platform
