"""One start: a build validates its scenario once and computes the standing posture once; the
initial state it records is the one SetInitialState sets.
"""

import numpy as np

import coman_drake
from coman_drake import diagram as diagram_module
from coman_drake.robot import model
from coman_drake.scenario import Scenario


def test_a_build_validates_once_and_solves_the_standing_posture_once(monkeypatch):
    """MakeStabilizationDiagram + SetInitialState on a pose not built before: one validation of
    the scenario, one solve of the standing posture, two static equilibria (the standing
    references', on which the pushes' points are placed, and the commanded references' at rest).
    """
    model.StandingStartOf()  # the default pose (the blocks' default warm start), once per process
    calls = {"validate": 0, "posture": 0, "statics": 0}
    validate, posture = Scenario.validate, model.StandingJointPositions
    statics = diagram_module.StaticStandingState

    def counting(name, function):
        def wrapper(*args, **kwargs):
            calls[name] += 1
            return function(*args, **kwargs)
        return wrapper
    monkeypatch.setattr(Scenario, "validate", counting("validate", validate))
    monkeypatch.setattr(model, "StandingJointPositions", counting("posture", posture))
    monkeypatch.setattr(diagram_module, "StaticStandingState", counting("statics", statics))
    scenario = Scenario()
    scenario.robot.standing.knee_rad = 0.45  # a pose no other test has built
    scenario.duration_s = 0.05
    d = coman_drake.MakeStabilizationDiagram(scenario)
    held = coman_drake.SetInitialState(d, d.CreateDefaultContext(), scenario)
    assert calls == {"validate": 1, "posture": 1, "statics": 2}, calls
    record = diagram_module._BUILDS[d]
    np.testing.assert_array_equal(held, record.reference_q)


def test_set_initial_state_recomputes_for_another_scenario():
    """Given a scenario other than the one built, SetInitialState computes that one's state."""
    scenario = coman_drake.LoadExperiment("exp4")
    d = coman_drake.MakeStabilizationDiagram(scenario)
    tilted = coman_drake.LoadExperiment("exp4")
    tilted.platform.pitch.offset_deg = 3.0
    context = d.CreateDefaultContext()
    coman_drake.SetInitialState(d, context, tilted)
    plant = d.GetSubsystemByName("plant")
    pitch = plant.GetJointByName("platform_pitch").get_angle(plant.GetMyContextFromRoot(context))
    assert abs(pitch - np.radians(3.0)) < 1e-12
