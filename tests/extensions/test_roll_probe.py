"""Tests of coman_drake.extensions.roll_probe: the double-support roll probe (a held foot's roll
from the line through both COPs, which lie in the plate) and the edge pitch (a held foot on a
lateral edge refreshes its pitch from its own α_f), the terrain estimator's ``held_foot_probe``.
"""

import math
import types

import numpy as np
import pytest

from coman_drake.extensions import ExpandExtensions
from coman_drake.extensions.roll_probe import (
    MAX_SLANT,
    MIN_COP_SPACING_M,
    DoubleSupportRollProbe,
    RollProbeExtension,
)
from coman_drake.scenario import LoadScenario, ScenarioError

from .terrain_helpers import AssertAutoDiffMatches, Estimator, MixedScenes, PlateScene, Probe


@pytest.mark.parametrize("fresh", [False, True])
@pytest.mark.parametrize("imu_rpy", [(0.0, 0.0, 0.0), (0.07, -0.05, 0.0)])
def test_double_support_roll_probe_reads_the_plate_from_two_edges(fresh, imu_rpy):
    """Both soles flat and centred give the plate (eq. 19); the plate then rolls further while
    both soles rest on a lateral edge: the paper holds α̂, the probe gives the new roll exactly
    (the held pitch is the plate's, so the COPs' offset along x costs nothing), and the pitch
    holds.
    """
    pitch = 0.09
    for probe in (False, True):
        block = Estimator(fresh, DoubleSupportRollProbe() if probe else None)
        context = block.CreateDefaultContext()
        flat, alpha_old = PlateScene(0.05, pitch, imu_rpy, edge_tilt_rad=(0.0, 0.0),
                                     cops=((0.0, 0.0), (0.0, 0.0)))
        np.testing.assert_allclose(Probe(block, context, flat), alpha_old, atol=1e-12)
        edges, alpha_new = PlateScene(0.21, pitch, imu_rpy)
        raw = Probe(block, context, edges)
        np.testing.assert_allclose(block.GetOutputPort("foot_valid").Eval(context), [0.0, 0.0])
        np.testing.assert_allclose(alpha_new[1], alpha_old[1], atol=1e-15)  # R_y·R_x: same α_y
        np.testing.assert_allclose(raw, alpha_new if probe else alpha_old, atol=1e-12)
        state = context.get_discrete_state_vector().CopyToVector()
        # Each held foot's α_t about x took the line's roll; about y it held.
        np.testing.assert_allclose(state[[0, 2]], [raw[0]] * 2 if probe else
                                   [alpha_old[0]] * 2, atol=1e-12)


def test_double_support_roll_probe_leaves_a_valid_foot_and_single_support_alone():
    """A foot that passes eq. 18 keeps its own α_f; in single support, with the COPs nearer than
    MIN_COP_SPACING_M across the feet, with their line slanted along x by more than MAX_SLANT, or
    with a sole position that is not finite, the probe does not act and eq. 17 holds.
    """
    assert MIN_COP_SPACING_M == 0.05 and MAX_SLANT == 0.2  # the scenes below straddle them
    block = Estimator(held_foot_probe=DoubleSupportRollProbe())
    context = block.CreateDefaultContext()
    flat, alpha_old = PlateScene(0.05, 0.09, (0.0, 0.0, 0.0), edge_tilt_rad=(0.0, 0.0),
                                 cops=((0.0, 0.0), (0.0, 0.0)))
    Probe(block, context, flat)
    # The left sole flat and centred on the rolled plate, the right on its edge.
    mixed, alpha_new = PlateScene(0.2, 0.09, (0.0, 0.0, 0.0), edge_tilt_rad=(0.0, 0.1),
                                  cops=((0.0, 0.0), (0.0, -0.05)))
    raw = Probe(block, context, mixed)
    np.testing.assert_allclose(block.GetOutputPort("foot_valid").Eval(context), [1.0, 0.0])
    np.testing.assert_allclose(raw, alpha_new, atol=1e-12)  # both: the plate's
    # Single support on an edge: held (the right foot unloaded).
    edges, _ = PlateScene(0.3, 0.09, (0.0, 0.0, 0.0))
    edges["force_z_r"] = [0.0]
    np.testing.assert_allclose(Probe(block, context, edges), alpha_new, atol=1e-12)
    # The COPs only 4.5 cm apart across the feet (both on their inner edges): held.
    inner, _ = PlateScene(0.3, 0.09, (0.0, 0.0, 0.0), edge_tilt_rad=(0.08, -0.08),
                          cops=((0.0, -0.05), (0.0, 0.05)), stagger_m=0.0)
    np.testing.assert_allclose(Probe(block, context, inner), alpha_new, atol=1e-12)
    # A heel-to-toe COP line (|Δx|/Δy ≈ 1.3 > MAX_SLANT): the held pitch would enter the roll
    # with the line's slant, so the probe does not act.
    slant, _ = PlateScene(0.3, 0.09, (0.0, 0.0, 0.0), cops=((-0.06, -0.05), (0.13, -0.05)))
    np.testing.assert_allclose(Probe(block, context, slant), alpha_new, atol=1e-12)
    # A sole position that is not finite (an encoder lost): held, and the outputs stay finite.
    lost, _ = PlateScene(0.3, 0.09, (0.0, 0.0, 0.0))
    lost["sole_position_r"] = [math.nan, 0.0, 0.0]
    np.testing.assert_allclose(Probe(block, context, lost), alpha_new, atol=1e-12)
    assert np.all(np.isfinite(block.GetOutputPort("equilibrium").Eval(context)))


def test_double_support_roll_probe_ports():
    """The sole-position ports (3, m) exist only with the probe, after the paper's seven inputs,
    listed as the estimator's strategy inputs, and they survive the AutoDiffXd conversion.
    """
    paper = Estimator()
    assert not paper.HasInputPort("sole_position_l") and paper.strategy_inputs() == ()
    probe = Estimator(held_foot_probe=DoubleSupportRollProbe())
    assert probe.num_input_ports() == paper.num_input_ports() + 2
    assert probe.strategy_inputs() == (("sole_position_l", 3), ("sole_position_r", 3))
    for block in (probe, probe.ToAutoDiffXd()):
        for i, side in enumerate("lr"):
            port = block.GetInputPort(f"sole_position_{side}")
            assert port.size() == 3 and port.get_index() == paper.num_input_ports() + i


def test_double_support_roll_probe_converts_to_autodiff_with_identical_values():
    """Flat ticks and ticks on both lateral edges (where the probe acts: the paper's estimator
    ends elsewhere) give the same values in float and AutoDiffXd.
    """
    inputs = MixedScenes()
    z = AssertAutoDiffMatches(Estimator(True, DoubleSupportRollProbe()), inputs)
    z_paper = AssertAutoDiffMatches(Estimator(True), inputs)
    assert abs(z[4] - z_paper[4]) > 1e-3  # α̂ about x


# ---------------------------------------------------------------------------------------------
# The edge pitch: where the roll probe acts, a held foot on a lateral edge (its COP within X)
# refreshes its pitch from its own α_f.

@pytest.mark.parametrize("fresh", [False, True])
def test_double_support_edge_pitch_refreshes_the_pitch_from_soles_on_a_lateral_edge(fresh):
    """The plate rolls and pitches further while both soles rest on a lateral edge: with the
    edge pitch α̂ about y is the plate's new pitch exactly (a sole turned about its own x axis
    keeps the plate's pitch), without it the pitch holds; the roll is the probe's either way
    (read at the held pitch); with the COPs at the heel (outside X) the pitch holds with the
    edge pitch too.
    """
    imu = (0.03, -0.04, 0.0)
    flat, alpha_old = PlateScene(0.05, 0.09, imu, edge_tilt_rad=(0.0, 0.0),
                                 cops=((0.0, 0.0), (0.0, 0.0)))
    results = {}
    for edge_pitch in (False, True):
        # COPs 1.5 cm / 0.5 cm apart along the soles: the line's slant stays below 0.2.
        for cops in (((0.01, -0.05), (-0.005, -0.05)), ((-0.05, -0.05), (-0.045, -0.05))):
            block = Estimator(fresh, DoubleSupportRollProbe(edge_pitch=edge_pitch))
            context = block.CreateDefaultContext()
            Probe(block, context, flat)
            edges, alpha_new = PlateScene(0.21, 0.16, imu, cops=cops)
            raw = Probe(block, context, edges)
            np.testing.assert_allclose(block.GetOutputPort("foot_valid").Eval(context),
                                       [0.0, 0.0])
            results[edge_pitch, cops[0][0]] = raw
            in_x = cops[0][0] > -0.03
            expected_pitch = alpha_new[1] if edge_pitch and in_x else alpha_old[1]
            assert raw[1] == pytest.approx(expected_pitch, abs=1e-12)
            assert abs(alpha_new[1] - alpha_old[1]) > 0.05
    for x in (0.01, -0.05):  # the roll: the probe's at the held pitch, with or without
        assert results[True, x][0] == pytest.approx(results[False, x][0], abs=1e-15)


def test_double_support_edge_pitch_validation_and_autodiff():
    """The edge pitch needs the roll probe (refused alone, naming the field) and switches the
    probe's pitch refresh on; its AutoDiffXd conversion gives the same values, and on edge
    ticks it differs from the probe alone.
    """
    with pytest.raises(ValueError, match=r"'edge_pitch' needs \['roll_probe'\]"):
        ExpandExtensions(["edge_pitch"])
    with pytest.raises(ScenarioError, match=r"controller\.extensions: 'edge_pitch' needs "
                                            r"\['roll_probe'\]"):
        LoadScenario("controller: {extensions: [standing, edge_pitch]}")
    for active, edge_pitch in ((("roll_probe",), False), (("roll_probe", "edge_pitch"), True)):
        probe = RollProbeExtension().TerrainStrategies(types.SimpleNamespace(active=active))
        assert probe["held_foot_probe"].edge_pitch is edge_pitch
    inputs = MixedScenes()
    z = AssertAutoDiffMatches(Estimator(True, DoubleSupportRollProbe(edge_pitch=True)), inputs)
    z_probe = AssertAutoDiffMatches(Estimator(True, DoubleSupportRollProbe()), inputs)
    assert abs(z[5] - z_probe[5]) > 1e-3  # α̂ about y
