"""The whole-body robot in the package: model selection, the controller's model of it (arms
welded at the named pose), its calibrated servo gains, Table 1's m, l, I read from it, and a
short closed loop standing on it.
"""

import dataclasses

import numpy as np
import pytest
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import ForceElementIndex, RevoluteSpring

from coman_drake.diagram import AdmittanceParamsOf, MakeStabilizationDiagram, SetInitialState
from coman_drake.robot.model import (
    ARM_JOINT_NAMES,
    AddComan,
    MakeComanPlant,
    RobotModelOf,
    StandingStartOf,
)
from coman_drake.robot.series_elastic_actuators import (
    WHOLE_BODY_SERVO_GAINS,
    SeaParams,
    SeaParamsFor,
)
from coman_drake.runs.experiments import LoadExperiment, RunExperiment, WithRobot
from coman_drake.runs.sweep import ParseSweepSpec, SweepError
from coman_drake.runs.sysid import IdentificationForce, PendulumInertia
from coman_drake.scenario import LoadScenario, RobotParams, Scenario, ScenarioError

PUBLISHED_MASS_KG = 31.45  # coman_facts.md §2, the whole robot by the published URDF


def test_standing_start_reads_table_1_from_each_model():
    """m, l, I of the paper's Table 1 come from the model: the whole body within 1 % of the
    published 31.45 kg, its COM higher and its inertia about the pivot about four times the
    lower body's; the lower body keeps its figures (15.948 kg, 0.3497 m, 2.59 / 2.53 kg·m²).
    """
    lower, whole = StandingStartOf(), StandingStartOf(model="whole_body")
    assert lower.model == "lower_body" and whole.model == "whole_body"
    assert lower.mass_kg == pytest.approx(15.9477648, abs=1e-6)
    assert abs(whole.mass_kg - PUBLISHED_MASS_KG) / PUBLISHED_MASS_KG < 0.01
    assert lower.com_height_m == pytest.approx(0.34970164, abs=1e-6)
    assert whole.com_height_m == pytest.approx(0.531, abs=0.002)
    np.testing.assert_allclose(lower.inertia_about_pivot_kgm2, (2.587, 2.526), atol=2e-3)
    np.testing.assert_allclose(whole.inertia_about_pivot_kgm2, (11.09, 10.81), atol=0.02)
    # The standing pose puts each model's COM over the ankles: the whole body's hips differ.
    assert not np.allclose(lower.standing_q, whole.standing_q)
    assert abs(whole.com_in_waist_m[0] - lower.com_in_waist_m[0]) > 1e-3


def test_controllers_model_welds_the_arms_at_the_named_pose():
    """MakeComanPlant keeps the layout [quaternion, p, 12 legs] on both models; the whole body's
    is the simulated model with its arm joints welded at 0 (same mass, same COM at q = 0).
    """
    rigid = MakeComanPlant(model="whole_body")
    assert (rigid.num_positions(), rigid.num_velocities()) == (19, 18)
    assert RobotModelOf(rigid) == "whole_body" and RobotModelOf(MakeComanPlant()) == "lower_body"
    jointed = MultibodyPlant(0.0)
    AddComan(jointed, model="whole_body")
    jointed.Finalize()
    assert jointed.num_positions() == 19 + len(ARM_JOINT_NAMES)
    c_rigid, c_jointed = rigid.CreateDefaultContext(), jointed.CreateDefaultContext()
    assert rigid.CalcTotalMass(c_rigid) == pytest.approx(jointed.CalcTotalMass(c_jointed),
                                                          rel=1e-14)
    np.testing.assert_allclose(rigid.CalcCenterOfMassPositionInWorld(c_rigid),
                               jointed.CalcCenterOfMassPositionInWorld(c_jointed), atol=1e-14)
    with pytest.raises(ValueError, match="robot.model = 'torso_only'"):
        MakeComanPlant(model="torso_only")


def test_arm_servos_are_springs_and_dampers_in_the_plant():
    """Each arm joint gets a RevoluteSpring to 0 rad (300 N·m/rad) and 30 N·m·s/rad of joint
    damping (coman_facts.md §3, CGM); the actuators stay the 12 leg joints.
    """
    plant = MultibodyPlant(0.001)
    AddComan(plant, model="whole_body")
    plant.Finalize()
    springs = [plant.get_force_element(ForceElementIndex(i))
               for i in range(plant.num_force_elements())]
    springs = [f for f in springs if isinstance(f, RevoluteSpring)]
    assert sorted(f.joint().name() for f in springs) == sorted(ARM_JOINT_NAMES)
    assert all(f.default_stiffness() == 300.0 and f.default_nominal_angle() == 0.0
               for f in springs)
    assert all(plant.GetJointByName(n).default_damping() == 30.0 for n in ARM_JOINT_NAMES)
    assert plant.num_actuators() == 12


def test_whole_body_scenario_takes_its_calibrated_servo_gains():
    """robot.model: whole_body in YAML gives the whole body's gains for every actuator field the
    scenario does not set; a field it sets is kept; an unknown model names the field.
    """
    scenario = LoadScenario("robot: {model: whole_body}\n")
    assert scenario.robot.actuators == SeaParamsFor("whole_body")
    for field, value in WHOLE_BODY_SERVO_GAINS.items():
        assert getattr(scenario.robot.actuators, field) == value
    kept = LoadScenario("robot: {model: whole_body, actuators: {ankle_kp_Nm_per_rad: 170.0}}\n")
    assert kept.robot.actuators.ankle_kp_Nm_per_rad == 170.0
    assert kept.robot.actuators.stiff_kp_Nm_per_rad == WHOLE_BODY_SERVO_GAINS["stiff_kp_Nm_per_rad"]
    assert LoadScenario("robot: {model: lower_body}\n").robot.actuators == SeaParams()
    with pytest.raises(ScenarioError, match="robot.model"):
        LoadScenario("robot: {model: half_body}\n")


def test_with_robot_moves_the_calibrated_fields_and_keeps_the_changed_ones():
    """WithRobot (``--robot``): the former model's calibrated values move to the new model's, a
    field the scenario changed stays; there and back restores the scenario.
    """
    base = LoadExperiment("exp4")
    base.robot.actuators = dataclasses.replace(base.robot.actuators,
                                               spring_stiffness_Nm_per_rad=380.0)
    whole = WithRobot(base, "whole_body")
    assert whole.robot.model == "whole_body"
    assert whole.robot.actuators.ankle_kp_Nm_per_rad == WHOLE_BODY_SERVO_GAINS["ankle_kp_Nm_per_rad"]
    assert whole.robot.actuators.spring_stiffness_Nm_per_rad == 380.0
    back = WithRobot(whole, "lower_body")
    assert back.robot == base.robot
    assert WithRobot(base, "lower_body") is base
    with pytest.raises(ValueError, match="--robot 'upper_body'"):
        WithRobot(base, "upper_body")


def test_identification_push_and_inertia_follow_the_model():
    """The default sysid push deflects each model as far as 20 N the lower body (quasi-static
    pendulum with the paper's K_s): 20 / 20 N and 12.7 / 4.3 N; I is the model's.
    """
    lower, whole = Scenario(), Scenario(robot=RobotParams(model="whole_body"))
    assert (IdentificationForce(lower, "x"), IdentificationForce(lower, "y")) == (20.0, 20.0)
    assert IdentificationForce(whole, "x") == pytest.approx(12.65, abs=0.01)
    assert IdentificationForce(whole, "y") == pytest.approx(4.31, abs=0.01)
    for scenario in (lower, whole):
        start = StandingStartOf(scenario.robot.standing, scenario.robot.model)
        assert PendulumInertia(scenario) == start.inertia_about_pivot_kgm2


def test_admittance_law_takes_m_and_l_from_the_simulated_model():
    """AdmittanceParamsOf resolves m and l from the scenario's model unless the scenario sets
    them (Table 1: m, l of the robot simulated).
    """
    whole = LoadScenario("base: exp4\nrobot: {model: whole_body}\n")
    law = AdmittanceParamsOf(whole)
    start = StandingStartOf(whole.robot.standing, "whole_body")
    assert (law.mass_kg, law.length_m) == (start.mass_kg, start.com_height_m)
    lower = AdmittanceParamsOf(LoadExperiment("exp4"))
    assert lower.mass_kg == pytest.approx(15.9477648, abs=1e-6)
    fixed = LoadScenario("base: exp4\nrobot: {model: whole_body}\n"
                         "controller: {admittance: {mass_kg: 25.0}}\n")
    assert AdmittanceParamsOf(fixed).mass_kg == 25.0


def test_sweep_spec_takes_a_robot():
    """A sweep spec may name the robot model of every run; an unknown one is refused."""
    spec = ParseSweepSpec("base: exp4\nrobot: whole_body\naxes: {platform.pitch.amplitude_deg: [2.0]}\n")
    assert spec.robot == "whole_body"
    with pytest.raises(SweepError, match="robot = 'torso'"):
        ParseSweepSpec("base: exp4\nrobot: torso\naxes: {platform.pitch.amplitude_deg: [2.0]}\n")


def test_whole_body_stands_in_closed_loop_with_its_arms_held():
    """exp4 on the whole body for 1.5 s: no fall; the arm servos hold the arms within 0.05 rad
    of the named pose; the sensors' COM (the controller's model, arms welded) is the plant's
    COM within 5 mm.
    """
    scenario = WithRobot(LoadExperiment("exp4"), "whole_body")
    scenario.duration_s = 1.5
    metrics, log = RunExperiment(scenario)
    assert metrics["fall_time_s"] is None, metrics["fall_reason"]
    assert metrics["torso_tilt_max_deg"] < 5.0
    diagram = MakeStabilizationDiagram(scenario)
    context = diagram.CreateDefaultContext()
    SetInitialState(diagram, context, scenario)
    from pydrake.systems.analysis import Simulator
    simulator = Simulator(diagram, context)
    simulator.AdvanceTo(0.5)
    plant = diagram.GetSubsystemByName("plant")
    plant_context = plant.GetMyContextFromRoot(context)
    arms = [plant.GetJointByName(n).get_angle(plant_context) for n in ARM_JOINT_NAMES]
    assert np.max(np.abs(arms)) < 0.05
    sensors = diagram.GetSubsystemByName("sensors")
    com_sensed = sensors.GetOutputPort("com_B").Eval(sensors.GetMyContextFromRoot(context))
    com_true = sensors.GetOutputPort("true_com_B").Eval(sensors.GetMyContextFromRoot(context))
    assert np.linalg.norm(np.asarray(com_sensed) - np.asarray(com_true)) < 5e-3


def test_cli_robot_flag(tmp_path, capsys):
    """``--robot whole_body`` on a runner: the run stands on the whole body's weight, its
    effective scenario names the model and its calibrated gains; an unknown model is refused by
    the parser before anything runs.
    """
    import json

    from coman_drake import cli

    out = tmp_path / "stand"
    assert cli.main(["stand", "--robot", "whole_body", "--duration", "1.5", "--out", str(out),
                     "--quiet"]) == 0
    metrics = json.loads((out / "metrics.json").read_text())
    weight_N = StandingStartOf(model="whole_body").mass_kg * 9.81
    assert metrics["force_z_sum_mean_N"] == pytest.approx(weight_N, rel=0.03)
    run = tmp_path / "run"
    assert cli.main(["run", "exp4", "--robot", "whole_body", "--duration", "0.3",
                     "--no-baseline", "--out", str(run), "--quiet"]) == 0
    scenario = LoadScenario(run / "scenario.yaml")
    assert scenario.robot.model == "whole_body"
    assert scenario.robot.actuators == SeaParamsFor("whole_body")
    with pytest.raises(SystemExit):
        cli.main(["stand", "--robot", "half_body", "--out", str(tmp_path / "x"), "--quiet"])
    assert "half_body" in capsys.readouterr().err
