"""Sag compensation: the offsets hold the IK's posture statically, flat and on a slope."""

import numpy as np
import pytest
from pydrake.autodiffutils import AutoDiffXd, InitializeAutoDiff

from coman_drake.diagram import SagTableSpecOf
from coman_drake.robot.model import MakeComanPlant, StandingJointPositions, StaticStandingState
from coman_drake.robot.series_elastic_actuators import JointStiffness
from coman_drake.scenario import LoadScenario, Scenario, ScenarioError
from coman_drake.stabilizer.sag_compensation import (
    PendulumGravity,
    SagCompensation,
    SagCompensationTable,
    SagCompensator,
    SagOffset,
    SlopePosture,
)

PITCH_JOINTS = [0, 3, 5, 6, 9, 11]  # HipSag, KneeSag, AnkSag of both legs


@pytest.fixture(scope="module")
def setup():
    scenario = Scenario()
    plant = MakeComanPlant()
    standing_q = StandingJointPositions(plant)
    return scenario, plant, standing_q


def test_pendulum_gravity_is_along_minus_b():
    g = PendulumGravity([0.0, 0.0])
    np.testing.assert_allclose(g, [0.0, 0.0, -9.81])
    g = PendulumGravity([0.0, np.radians(8.0)])  # leaning forward: gravity has −x... along −b
    np.testing.assert_allclose(np.linalg.norm(g), 9.81)
    np.testing.assert_allclose(np.degrees(np.arctan2(-g[0], -g[2])), 8.0)
    g = PendulumGravity([np.radians(5.0), 0.0])
    np.testing.assert_allclose(np.degrees(np.arctan2(g[1], -g[2])), 5.0)


def test_flat_offset_holds_the_standing_pose(setup):
    scenario, plant, standing_q = setup
    k = JointStiffness(scenario.robot.actuators)
    offset = SagCompensation(standing_q, SagTableSpecOf(scenario))
    q, _, tau = StaticStandingState(standing_q + offset, k, plant=plant)
    np.testing.assert_allclose(q, standing_q, atol=1e-8)
    # The offset is the deflection τ/K of each joint (K (q_ref − q) = τ).
    np.testing.assert_allclose(offset, tau / k, atol=1e-8)
    assert np.max(np.abs(np.degrees(offset[PITCH_JOINTS]))) > 0.5  # the knees sag 0.84°


@pytest.mark.parametrize("q0_deg", [(0.0, 8.0), (0.0, -8.0), (4.0, 0.0)])
def test_slope_offset_holds_the_slope_posture(setup, q0_deg):
    scenario, plant, standing_q = setup
    q0 = np.radians(q0_deg)
    posture = SlopePosture(standing_q, SagTableSpecOf(scenario), q0)
    assert posture is not None
    k = JointStiffness(scenario.robot.actuators)
    offset = SagOffset(posture, k, q0, plant)
    q, _, _ = StaticStandingState(posture + offset, k, PendulumGravity(q0), plant=plant)
    np.testing.assert_allclose(q, posture, atol=1e-8)
    # On a slope the load differs from flat ground: the flat offset would leave the joints
    # deflected by more than 0.3° somewhere.
    flat = SagCompensation(standing_q, SagTableSpecOf(scenario))
    assert np.max(np.abs(np.degrees(offset - flat))) > 0.3


def test_slope_posture_is_unreachable_far_out_laterally(setup):
    scenario, _, standing_q = setup
    assert SlopePosture(standing_q, SagTableSpecOf(scenario), np.radians([12.0, 0.0])) is None


def test_table_and_compensator(setup):
    scenario, plant, standing_q = setup
    grid, table = SagCompensationTable(standing_q, SagTableSpecOf(scenario))
    assert grid[0] == pytest.approx(-np.radians(20.0)) and grid[-1] == pytest.approx(
        np.radians(20.0))
    centre = grid.size // 2
    # At q0 = 0 the table holds the offset of the IK's own flat posture, within 0.1° of the
    # fixed flat-ground offset of the standing pose.
    flat = table[1, centre]
    np.testing.assert_allclose(table[0, centre], flat, atol=1e-12)
    k = JointStiffness(scenario.robot.actuators)
    np.testing.assert_allclose(flat, SagOffset(SlopePosture(standing_q, SagTableSpecOf(scenario), [0.0, 0.0]), k),
                               atol=1e-8)
    np.testing.assert_allclose(flat, SagCompensation(standing_q, SagTableSpecOf(scenario)), atol=np.radians(0.1))
    assert SagCompensationTable(standing_q, SagTableSpecOf(scenario))[1] is table  # cached
    sag = SagCompensator(grid, table)
    context = sag.CreateDefaultContext()

    def offset(q0):
        sag.GetInputPort("equilibrium").FixValue(context, q0)
        return np.array(sag.GetOutputPort("joint_offset").Eval(context))

    np.testing.assert_allclose(offset([0.0, 0.0]), flat, atol=1e-12)
    np.testing.assert_allclose(offset([0.0, grid[centre + 2]]), table[1, centre + 2], atol=1e-12)
    mid = 0.5 * (grid[centre + 1] + grid[centre + 2])
    np.testing.assert_allclose(offset([0.0, mid]),
                               0.5 * (table[1, centre + 1] + table[1, centre + 2]), atol=1e-12)
    # The axes superpose: Δ(q0x, q0y) = Δx(q0x) + Δy(q0y) − Δ(0).
    np.testing.assert_allclose(offset([grid[centre - 1], grid[centre + 3]]),
                               table[0, centre - 1] + table[1, centre + 3] - flat, atol=1e-12)
    # Held beyond the range.
    np.testing.assert_allclose(offset([0.0, 1.0]), table[1, -1], atol=1e-12)
    # AutoDiff: the value matches and the derivative is the table's slope.
    ad = sag.ToAutoDiffXd()
    ad_context = ad.CreateDefaultContext()
    ad.GetInputPort("equilibrium").FixValue(ad_context, InitializeAutoDiff(
        np.array([0.0, mid])).reshape(-1))
    out = ad.GetOutputPort("joint_offset").Eval(ad_context)
    assert isinstance(out[0], AutoDiffXd)
    values = np.array([v.value() for v in out])
    derivs = np.array([v.derivatives() for v in out])
    np.testing.assert_allclose(values, offset([0.0, mid]), atol=1e-12)
    slope = (table[1, centre + 2] - table[1, centre + 1]) / (grid[centre + 2] - grid[centre + 1])
    np.testing.assert_allclose(derivs[:, 1], slope, atol=1e-9)


def test_compensator_rejects_bad_tables():
    with pytest.raises(ValueError, match="grid_rad"):
        SagCompensator([0.0, 0.0], np.zeros((2, 2, 12)))
    with pytest.raises(ValueError, match="offsets"):
        SagCompensator([0.0, 1.0], np.zeros((2, 3, 12)))


def test_range_is_validated():
    with pytest.raises(ScenarioError, match="controller.sag_slope_range_deg"):
        LoadScenario("controller: {sag_slope_range_deg: -1.0}")
