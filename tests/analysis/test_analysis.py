"""Tests of coman_drake.analysis.

The reduced loop of Fig. 2 linearised; Fig. 5; DESIGN.md §6; the whole closed loop linearised at
quiet standing and a release fitted beside it.
"""

import collections
import json
import math

import numpy as np
import pytest
from pydrake.autodiffutils import AutoDiffXd
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.analysis import Simulator

from coman_drake.analysis import (
    STANDING_GAINS,
    WALKING_GAINS,
    AxisBlocks,
    ContinuousEquivalent,
    CopyPdControllerGains,
    DelayLine,
    DesiredPoles,
    Equilibrium,
    FitPolePair,
    FitReleaseDamping,
    GetDiscreteState,
    LinearizeDiscrete,
    LinearizeDiscreteFD,
    LinearizeFullLoop,
    MakeReducedLoop,
    ReducedEigenvalues,
    StabilityMap,
    StateAxes,
    StateLabels,
    WrongActionSpectralRadius,
)
from coman_drake.analysis.reduced_model import ReducedPendulumParams
from coman_drake.diagram import MakeStabilizationDiagram
from coman_drake.plotting import PlotStabilityMaps
from coman_drake.scenario import Scenario
from coman_drake.stabilizer.admittance_controller import AdmittanceParams

I_KGM2 = 2.7
ON_LINK = ReducedPendulumParams(damper="on_link")


def test_delay_line_delays_by_whole_ticks():
    """DelayLine outputs u(i − N) from its state; starts at initial_value; converts to AutoDiff."""
    delay = DelayLine(2, 3, 0.001, ("x", "y"), [7.0, 8.0])
    assert delay.IsDifferenceEquationSystem() == (True, 0.001)
    assert not delay.HasDirectFeedthrough(0, 0)
    context = delay.CreateDefaultContext()
    outputs = []
    for i in range(5):
        delay.get_input_port().FixValue(context, [float(i), -float(i)])
        outputs.append(delay.get_output_port().Eval(context).copy())
        context.SetDiscreteState(delay.EvalUniquePeriodicDiscreteUpdate(context).get_vector()
                                 .CopyToVector())
    np.testing.assert_array_equal(outputs, [[7, 8], [7, 8], [7, 8], [0, 0], [1, -1]])
    assert delay.state_axes() == ("x", "y") * 3
    assert isinstance(delay.ToScalarType[AutoDiffXd](), type(delay.ToAutoDiffXd()))


def test_reduced_loop_layout_and_labels():
    """The loop holds pendulum + controller (+ delay lines); labels and axes cover every state entry."""
    diagram = MakeReducedLoop(admittance_params=AdmittanceParams(discretization="measured"),
                              sensor_delay_ticks=2)
    for system in diagram.GetSystems():  # every stateful block: one periodic update at the same period
        if system.num_discrete_state_groups() > 0:
            assert system.IsDifferenceEquationSystem() == (True, 0.001)
    names = [system.get_name() for system in diagram.GetSystems()]
    assert {"pendulum", "admittance", "wrench_delay", "com_delay"} <= set(names)
    labels, axes = StateLabels(diagram), StateAxes(diagram)
    assert len(labels) == len(axes) == GetDiscreteState(diagram.CreateDefaultContext()).size
    assert axes[labels.index("pendulum/q_y")] == "y"
    assert axes[labels.index("admittance/initialised")] is None
    assert axes[labels.index("com_delay/u0_d1")] == "y"  # the COM's x component moves with q_y
    assert axes[labels.index("wrench_delay/u0_d2")] == "x"


def test_reduced_loop_simulates_a_torque_step():
    """In a Simulator, a 2 N·m push about y settles at τ/K_d (gravity compensated, eq. 3 at rest)."""
    diagram = MakeReducedLoop(admittance_params=AdmittanceParams(discretization="measured"))
    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    diagram.GetInputPort("external_torque").FixValue(context, [0.0, 2.0])
    simulator.AdvanceTo(3.0)
    q = diagram.GetOutputPort("angle").Eval(context)
    assert q[0] == 0.0
    assert q[1] == pytest.approx(2.0 / 110.0, rel=0.02)


@pytest.mark.parametrize("discretization, delay", [("consistent", 0), ("consistent", 1), ("paper", 0),
                                                   ("measured", 3)])
def test_equilibrium_is_an_initialised_fixed_point(discretization, delay):
    """On a slope with q0 ≠ 0, stable loop or not: f(x*) = x*, controller initialised, q = q0 (eq. 4)."""
    slope, q0 = [0.04, -0.06], [0.02, 0.05]
    diagram = MakeReducedLoop(ReducedPendulumParams(slope_rad=slope),
                              AdmittanceParams(discretization=discretization), sensor_delay_ticks=delay,
                              equilibrium_rad=q0)
    context = Equilibrium(diagram)
    labels, x = StateLabels(diagram), GetDiscreteState(context)
    assert x[labels.index("admittance/initialised")] == 1.0
    np.testing.assert_allclose(x[[labels.index("pendulum/q_x"), labels.index("pendulum/q_y")]], q0,
                               atol=1e-12)
    update = diagram.EvalUniquePeriodicDiscreteUpdate(context)
    after = np.concatenate([update.get_vector(i).CopyToVector() for i in range(update.num_groups())])
    np.testing.assert_allclose(after, x, atol=1e-12)


@pytest.mark.parametrize("discretization, delay", [("consistent", 0), ("paper", 1), ("measured", 2),
                                                   ("measured_rate", 0)])
def test_autodiff_jacobian_matches_central_differences(discretization, delay):
    """LinearizeDiscrete equals LinearizeDiscreteFD to 1e-6 relative, away from upright (axes coupled)."""
    diagram = MakeReducedLoop(ReducedPendulumParams(slope_rad=[0.05, -0.08]),
                              AdmittanceParams(discretization=discretization, rate_filter_hz=5.0),
                              sensor_delay_ticks=delay, equilibrium_rad=[0.03, 0.06])
    context = Equilibrium(diagram)
    A, x0 = LinearizeDiscrete(diagram, context)
    A_fd, x0_fd = LinearizeDiscreteFD(diagram, context, h=1e-6)
    np.testing.assert_array_equal(x0, x0_fd)
    assert np.linalg.norm(A - A_fd) <= 1e-6 * np.linalg.norm(A)
    assert np.max(np.abs(A - A_fd)) <= 1e-6 * np.max(np.abs(A))


def test_axes_decouple_at_upright_and_the_blocks_hold_the_spectrum():
    """At upright the x and y blocks do not couple; their eigenvalues are the loop's nonzero ones."""
    diagram = MakeReducedLoop(admittance_params=AdmittanceParams(discretization="measured"),
                              sensor_delay_ticks=1)
    A, _ = LinearizeDiscrete(diagram, Equilibrium(diagram))
    blocks = AxisBlocks(A, StateAxes(diagram))
    assert blocks["coupling"] == 0.0
    whole = np.linalg.eigvals(A)
    parts = np.concatenate([np.linalg.eigvals(blocks["x"]), np.linalg.eigvals(blocks["y"])])
    np.testing.assert_allclose(np.sort(np.abs(whole[np.abs(whole) > 1e-9])),
                               np.sort(np.abs(parts[np.abs(parts) > 1e-9])), rtol=1e-9)


def test_desired_poles_and_their_discrete_map():
    """DesiredPoles solves I s² + B_d s + K_d = 0 (eq. 3), slow pole first, and maps z = exp(sT)."""
    s, z = DesiredPoles(I_KGM2, 110.0, 50.0, 0.002)
    np.testing.assert_allclose(I_KGM2 * s ** 2 + 50.0 * s + 110.0, 0.0, atol=1e-9)
    assert s[0].real == pytest.approx(-2.552, abs=1e-3) and s[1].real < s[0].real
    np.testing.assert_allclose(z, np.exp(0.002 * s))
    np.testing.assert_allclose(ContinuousEquivalent(z, 0.002), s, rtol=1e-12)


def _AcrossSpringSlowPole(axis, gains, params=None):
    """The slow root of the continuous reduced loop with eq. 1's damper across the spring (1/s).

    A hand calculation, independent of the discrete loop: linearise eq. 1 with eq. 2 about upright,
    I q̈ = m g l q + K_s(θ_d − q) + B(θ̇_d − q̇), and close it with eq. 5 taken continuously (q̂ = q,
    q0 = 0): K_s(θ_d − q) = −K_d q − (B_d − B) q̇ − m g l q. So θ_d = (1 − (K_d + m g l)/K_s) q
    − ((B_d − B)/K_s) q̇, and the B θ̇_d that eq. 5 leaves out feeds back
    B(1 − (K_d + m g l)/K_s) q̇ − (B (B_d − B)/K_s) q̈:

        (I + B (B_d − B)/K_s) s² + (B_d − B (1 − (K_d + m g l)/K_s)) s + K_d = 0.

    (The controller's m, l are the pendulum's here, so gravity cancels in the law.)
    """
    params = ReducedPendulumParams() if params is None else params
    k = "xy".index(axis)
    inertia, Ks, B = params.inertia_kgm2, params.physical_stiffness[k], params.physical_damping[k]
    mgl = params.mass_kg * params.gravity_mps2 * params.length_m
    Kd, Bd = gains[0][k], gains[1][k]
    roots = np.roots([inertia + B * (Bd - B) / Ks, Bd - B * (1.0 - (Kd + mgl) / Ks), Kd])
    return float(roots[np.argmax(roots.real)].real)


# The discrete loop's slow pole differs from the continuous one of _AcrossSpringSlowPole by O(T):
# the rates it uses (eq. 9's θ̇_d, the law's q̂̇ or q̇) are backward differences, half a tick late,
# a relative shift of the order of T |s_fast| with s_fast the other root of the same quadratic
# (−19.5 1/s about x, −11.5 about y at the standing gains: 2 % and 1.1 % at 1 ms). Band: 3 % of
# the pole; that the deviation halves from 1 ms to 0.5 ms checks it is the first-order term.
SLOW_POLE_REL = 0.03


def _LeadingPole(result, axis, period_s):
    """The leading eigenvalue of one axis as a continuous pole (1/s); it must be real and positive."""
    lead = result[axis]["eigenvalues"][0]
    assert abs(lead.imag) < 1e-12 and lead.real > 0, (axis, lead)
    return math.log(lead.real) / period_s


@pytest.mark.parametrize("discretization", ["consistent", "measured"])
def test_standing_gains_are_stable_at_1ms(discretization):
    """Standing gains (Section 3): the spectral radius is exp(s T) of the slow pole the continuous
    loop (hand calculation, eq. 1's damper included) predicts, < 1, for both forms of the law.
    """
    results = {T: ReducedEigenvalues(*STANDING_GAINS, discretization=discretization, period_s=T)
               for T in (0.001, 0.0005)}
    for axis in ("x", "y"):
        expected = _AcrossSpringSlowPole(axis, STANDING_GAINS)  # −2.774 (x), −2.780 (y) 1/s
        s = {T: _LeadingPole(result, axis, T) for T, result in results.items()}
        assert s[0.001] == pytest.approx(expected, rel=SLOW_POLE_REL), axis
        assert (s[0.001] - expected) / (s[0.0005] - expected) == pytest.approx(2.0, rel=0.1), axis
    assert results[0.001]["spectral_radius"] < 1.0


@pytest.mark.parametrize("discretization", ["consistent", "measured"])
def test_walking_gains_stable_about_y_not_x_with_the_damper_across_the_spring(discretization):
    """Walking gains, eq. 1's damper: y is stable at the hand-calculated slow pole; x (B_d = 400)
    keeps that slow pole but has a growing fast pair.
    """
    result = ReducedEigenvalues(*WALKING_GAINS, discretization=discretization, period_s=0.001)
    assert _LeadingPole(result, "y", 0.001) == pytest.approx(
        _AcrossSpringSlowPole("y", WALKING_GAINS), rel=SLOW_POLE_REL)
    assert result["y"]["spectral_radius"] < 1.0
    slow_x = ContinuousEquivalent(result["x"]["matched_eigenvalues"][0], 0.001)
    assert slow_x.real == pytest.approx(_AcrossSpringSlowPole("x", WALKING_GAINS), rel=SLOW_POLE_REL)
    assert abs(slow_x.imag) < 1e-9
    # The reference's steps reach the link through B every tick; with the law's q̇ gain
    # (B_d − B)/(K_s T) that loop grows once B (B_d − B) / (2 I K_s) passes about 1 (1.09 here;
    # the threshold is about 1.08 at 1 ms, B_d ≈ 397). Claimed here: the lead is that pair, growing,
    # at a tick-rate frequency (measured ~355 Hz) far above the designed poles (eq. 3:
    # |s|/2π ≤ 23 Hz) and below Nyquist (500 Hz): a discretisation effect, not the designed
    # spring-damper.
    lead = result["x"]["eigenvalues"][0]
    assert abs(lead) > 1.0
    assert 100.0 < abs(np.angle(lead)) / (2 * np.pi * 0.001) < 500.0


@pytest.mark.parametrize("discretization", ["consistent", "measured"])
@pytest.mark.parametrize("gains", [STANDING_GAINS, WALKING_GAINS], ids=["standing", "walking"])
def test_paper_gains_stable_with_the_damper_on_the_link(discretization, gains):
    """With the damper on the link (the model eq. 5 inverts) both gain sets are stable on both axes."""
    result = ReducedEigenvalues(*gains, discretization=discretization, period_s=0.001,
                                pendulum_params=ON_LINK)
    assert result["x"]["spectral_radius"] < 0.999
    assert result["y"]["spectral_radius"] < 0.999


def test_paper_form_has_a_growing_mode():
    """The literal eqs. 10-11 grow on both axes: about y the ~12 Hz mode of DESIGN §3 (radius ≈ 1.005)."""
    result = ReducedEigenvalues(*STANDING_GAINS, discretization="paper", period_s=0.001)
    lead_y, lead_x = result["y"]["eigenvalues"][0], result["x"]["eigenvalues"][0]
    # DESIGN §3's figures (reduced model, 1 ms) to the precision it quotes them: 1.005 per tick,
    # 12 Hz; one unit of the last quoted digit either side (measured 1.00542, 12.4 Hz).
    assert abs(lead_y) == pytest.approx(1.005, abs=1e-3)
    assert abs(np.angle(lead_y)) / (2 * np.pi * 0.001) == pytest.approx(12.0, abs=1.0)
    assert abs(lead_x) > 1.0  # grows about x too (measured 1.0047)
    # Its continuous growth rate ln ρ / T (≈ 5.4 1/s about y) does not vanish with the period: a
    # discretisation artefact of order T would halve with each halving of T; this one stays
    # within 10 % from 0.5 to 2 ms.
    growth = [np.log(ReducedEigenvalues(discretization="paper", period_s=T)["y"]["spectral_radius"]) / T
              for T in (0.0005, 0.001, 0.002)]
    assert min(growth) > 0.0 and max(growth) < 1.1 * min(growth), growth


@pytest.mark.parametrize("axis", ["x", "y"])
def test_poles_approach_the_desired_spring_damper_as_the_period_shrinks(axis):
    """Damper on the link: the slow pole's distance to eq. 3's falls 10 → 5 → 2 → 1 ms (< 2 % at 1 ms)."""
    distances = []
    for T in (0.01, 0.005, 0.002, 0.001):
        result = ReducedEigenvalues(*STANDING_GAINS, discretization="consistent", period_s=T,
                                    pendulum_params=ON_LINK)
        distances.append(result[axis]["pole_distance_rad_s"][0])
        np.testing.assert_allclose(result[axis]["desired_poles_z"],
                                   np.exp(result[axis]["desired_poles_s"] * T))
    assert all(a > b for a, b in zip(distances, distances[1:])), distances
    slow = result[axis]["desired_poles_s"][0].real
    assert distances[-1] < 0.02 * abs(slow)


@pytest.mark.parametrize("axis", ["x", "y"])
def test_damper_across_the_spring_renders_about_B_d_minus_B(axis):
    """Eq. 1's damper, which eq. 5 leaves out: the slow pole sits near I s² + (B_d − B) s + K_d's."""
    k = "xy".index(axis)
    result = ReducedEigenvalues(*STANDING_GAINS, discretization="consistent", period_s=0.0005)
    slow = ContinuousEquivalent(result[axis]["matched_eigenvalues"][0], 0.0005).real
    Kd, Bd, B = STANDING_GAINS[0][k], STANDING_GAINS[1][k], (47.0, 3.5)[k]
    designed = DesiredPoles(I_KGM2, Kd, Bd, 0.0005)[0][0].real
    reduced = DesiredPoles(I_KGM2, Kd, Bd - B, 0.0005)[0][0].real
    assert abs(slow - reduced) < 0.3 * abs(slow - designed)


def test_measuring_the_damper_torque_breaks_the_torque_based_forms():
    """F/T reading spring + damper (eq. 1): consistent and paper forms blow up; measured stays stable."""
    pendulum = ReducedPendulumParams(measured_torque="spring_damper")
    assert ReducedEigenvalues(discretization="consistent", pendulum_params=pendulum)["spectral_radius"] > 100
    assert ReducedEigenvalues(discretization="paper", pendulum_params=pendulum)["spectral_radius"] > 10
    assert ReducedEigenvalues(discretization="measured", pendulum_params=pendulum)["spectral_radius"] < 1


def test_sensor_delay_breaks_consistent_not_measured():
    """One tick of sensor delay makes the consistent form explode; measured is stable up to 5 ticks."""
    assert ReducedEigenvalues(discretization="consistent", delay_ticks=1)["spectral_radius"] > 10
    for delay in (1, 5):
        result = ReducedEigenvalues(discretization="measured", delay_ticks=delay)
        assert result["x"]["spectral_radius"] < 0.998 and result["y"]["spectral_radius"] < 0.998


def test_stability_map_shape_and_values():
    """StabilityMap is (B_d, K_d)-shaped, equals ReducedEigenvalues at the paper's gains, NaN if undefined."""
    stiffness, damping = [60.0, 110.0, 250.0], [20.0, 50.0]
    rho = StabilityMap(stiffness, damping, period_s=0.001, delay_ticks=0, discretization="consistent",
                       axis="y")
    assert rho.shape == (2, 3)
    assert np.all(rho < 1.0)  # the standing gains' neighbourhood is stable at 1 ms
    assert rho[1, 1] == pytest.approx(ReducedEigenvalues()["y"]["spectral_radius"], rel=1e-12)
    paper = StabilityMap([110.0], [1.0, 50.0], discretization="paper", axis="y")
    assert np.isnan(paper[0, 0]) and paper[1, 0] > 1.0  # eq. 10 needs K_d T + B_d − B > 0
    x_map = StabilityMap([225.0], [135.0, 500.0], discretization="measured", axis="x")
    assert x_map[0, 0] < 1.0 < x_map[1, 0]  # too much damping about x: the fast pair grows


def test_plot_stability_maps_writes_a_png(tmp_path):
    """PlotStabilityMaps writes one PNG with one map per (period, delay)."""
    path, maps = PlotStabilityMaps(tmp_path / "maps_y.png", axis="y", discretization="measured",
                                   desired_stiffness_grid=[50.0, 110.0], desired_damping_grid=[20.0, 50.0],
                                   periods_s=(0.001, 0.01), delays_ticks=(0, 5))
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert sorted(maps) == [(0.001, 0), (0.001, 5), (0.01, 0), (0.01, 5)]
    assert all(m.shape == (2, 2) for m in maps.values())
    assert maps[(0.001, 0)][1, 1] < 1.0


# For reference, not asserted (1 ms, 5 Hz filter, consistent form): damper on the link, y: wrong
# 1.00132 / held 0.99697, x: 1.00024 / 0.99805. Damper across the spring (default): tilt modes
# y 1.00177 / 0.99675, x 1.00108 / 0.99702, spectral radii y 1.354 / 1.372, x 3.70 / 3.82 (the
# tick-alternating kick mode).
@pytest.mark.parametrize("discretization", ["consistent", "measured"])
@pytest.mark.parametrize("axis", ["x", "y"])
def test_wrong_action_grows_held_estimate_does_not(axis, discretization):
    """Fig. 5: q0 from the foot inclination gives a radius > 1, the held estimate < 1 (damper on link)."""
    result = WrongActionSpectralRadius(axis, discretization, period_s=0.001, filter_hz=5.0,
                                       pendulum_params=ON_LINK)
    assert result["wrong_action"] > 1.0 > result["held_estimate"]
    assert result["wrong_action"] == result["wrong_action_tilt_mode"]


@pytest.mark.parametrize("axis", ["x", "y"])
def test_wrong_action_tilt_mode_with_the_damper_across_the_spring(axis):
    """Eq. 1's damper: the tilt mode still grows only with the wrong action; a kick mode masks ρ."""
    result = WrongActionSpectralRadius(axis, "consistent", period_s=0.001, filter_hz=5.0)
    assert result["wrong_action_tilt_mode"] > 1.0 > result["held_estimate_tilt_mode"]
    # Both spectral radii are set by a growing fast mode with negative real part (ticks
    # alternate), above the tilt mode it masks.
    for key in ("wrong_action", "held_estimate"):
        lead = result[f"{key}_eigenvalues"][0]
        assert abs(lead) > max(1.0, result[f"{key}_tilt_mode"]) and lead.real < 0


@pytest.mark.parametrize("pendulum, rel", [(ON_LINK, 0.05), (None, 0.05)], ids=["on_link", "across"])
def test_unfiltered_wrong_action_grows_at_the_predicted_rate(pendulum, rel):
    """Without the estimator's filter the y tilt grows as the lever of the docstring predicts."""
    result = WrongActionSpectralRadius("y", "consistent", period_s=0.0005, filter_hz=0.0,
                                       pendulum_params=pendulum)
    assert result["wrong_action_growth_rate_1_per_s"] == pytest.approx(
        result["predicted_growth_rate_1_per_s"], rel=rel)


# --- the whole closed loop -------------------------------------------------------------------------

BOX_MASS_KG, BOX_SIZE_M = 20.0, (1.0, 1.0, 0.1)


def _one_joint_pd_plant(kp=2e5, kd=2e3):
    """A discrete SAP plant: one 20 kg box on a revolute joint (about x) held by a PD-controlled
    actuator.
    """
    from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
    from pydrake.multibody.tree import PdControllerGains, RevoluteJoint, SpatialInertia
    from pydrake.systems.framework import DiagramBuilder
    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlant(MultibodyPlantConfig(time_step=0.001,
                                                      discrete_contact_approximation="sap",
                                                      use_sampled_output_ports=False), builder)
    body = plant.AddRigidBody("box", SpatialInertia.SolidBoxWithMass(BOX_MASS_KG, *BOX_SIZE_M))
    joint = plant.AddJoint(RevoluteJoint("hinge", plant.world_frame(), body.body_frame(), [1, 0, 0]))
    plant.AddJointActuator("motor", joint, 2000.0).set_controller_gains(PdControllerGains(p=kp, d=kd))
    plant.Finalize()
    builder.ExportInput(plant.get_desired_state_input_port(
        plant.GetModelInstanceByName("DefaultModelInstance")), "desired_state")
    builder.ExportInput(plant.get_actuation_input_port(), "actuation")
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    diagram.GetInputPort("desired_state").FixValue(context, [0.01, 0.0])
    diagram.GetInputPort("actuation").FixValue(context, [0.0])
    context.SetDiscreteState([0.02, 0.1])
    return diagram, context


def test_pd_gains_restored_on_the_autodiff_copy():
    """Drake 1.51 drops PD gains in ToAutoDiffXd; restored, AutoDiff matches central differences."""
    diagram, context = _one_joint_pd_plant()
    converted = diagram.ToAutoDiffXd()
    plant_ad = converted.GetSubsystemByName("plant")
    lost = not plant_ad.get_joint_actuator(plant_ad.GetJointActuatorIndices()[0]).has_controller()
    restored = CopyPdControllerGains(diagram, converted)
    assert restored == (["plant/motor"] if lost else [])
    assert plant_ad.get_joint_actuator(plant_ad.GetJointActuatorIndices()[0]).has_controller()
    A, x0 = LinearizeDiscrete(diagram, context)  # goes through the workaround
    A_fd, _ = LinearizeDiscreteFD(diagram, context, h=1e-6)
    np.testing.assert_allclose(A, A_fd, rtol=1e-6, atol=1e-6)
    # Implicit PD (SAP): I (v' − v) = T (−kp (q + T v' − q_d) − kd v'), so
    # ∂v'/∂q = −T kp / (I + T (T kp + kd)) with I = m (b² + c²)/12 about x: −51.50 1/s (0 without
    # the gains). The box's COM lies on the hinge axis, so gravity exerts no torque about it.
    T, kp, kd = 0.001, 2e5, 2e3
    inertia = BOX_MASS_KG * (BOX_SIZE_M[1] ** 2 + BOX_SIZE_M[2] ** 2) / 12.0
    assert A[1, 0] == pytest.approx(-T * kp / (inertia + T * (T * kp + kd)), rel=1e-6)


@pytest.fixture(scope="module")
def full_loop():
    """LinearizeFullLoop with the package defaults (~2 s)."""
    return LinearizeFullLoop()


@pytest.fixture(scope="module")
def full_loop_diagram():
    """The closed loop LinearizeFullLoop() builds (its default scenario), built again here."""
    return MakeStabilizationDiagram(Scenario(duration_s=1.0))


#: SAP's relative tolerance εᵣ (Drake's ``SapSolverParameters::rel_tolerance`` default, 1e-6, in
#: multibody/contact_solvers/sap/sap_solver.h; pydrake 1.51 does not expose it): SAP stops when
#: the momentum residual ‖∇ℓ‖ is below εᵣ max(‖p‖, ‖j_c‖), its warm start included.
SAP_REL_TOLERANCE = 1e-6


def test_full_loop_state_is_every_blocks_named_state(full_loop, full_loop_diagram):
    """The loop's state is the plant's q and v plus each block's named state, every entry labelled
    once (whatever the blocks hold: the count is read from the diagram, not pinned).
    """
    r, diagram = full_loop, full_loop_diagram
    expected = {}
    for system in diagram.GetSystems():
        if isinstance(system, MultibodyPlant):
            expected[system.get_name()] = system.num_positions() + system.num_velocities()
        elif hasattr(system, "state_names"):
            expected[system.get_name()] = len(system.state_names())
        else:  # sources, gains, SceneGraph ...: a stateful block without names would be missed
            assert system.CreateDefaultContext().num_total_states() == 0, system.get_name()
    assert r["state_dim"] == sum(expected.values())
    labels = r["labels"]
    assert len(labels) == len(set(labels)) == r["state_dim"]
    assert {name: size for name, size in expected.items() if size} == dict(
        collections.Counter(label.split("/")[0] for label in labels))


def test_full_loop_autodiff_matches_finite_differences_on_every_system(full_loop, full_loop_diagram):
    """Every system's rows (plant and F/T included) agree to 1e-4; the AutoDiff tick is the float one."""
    r = full_loop
    assert set(r["jacobian_source"].values()) == {"autodiff"}
    assert r["autodiff_workarounds"]  # the platform's PD gains were restored
    assert r["autodiff_value_err"] < 1e-8
    assert r["autodiff_vs_fd_rel_err"] < 1e-4  # measured 3.7e-6
    for system, err in r["autodiff_vs_fd_rel_err_by_system"].items():
        if system != "actuators":
            assert err < 1e-4, system  # measured: plant 1.7e-6, sensors 6.5e-6, blocks <= 9e-10
    # The SEA rows (4.5e-4 overall) differ only in the α̂ column: the sag table (read at q0 = −α̂)
    # is piecewise linear with a node at q0 = 0, the fixed point's α̂_x is 4.6e-7 rad from it, and
    # the central difference of the block columns (h_blocks 1e-6) straddles the node, reading the
    # mean of the two segments' slopes where AutoDiff reads the slope of the segment it is on.
    labels, x0 = r["labels"], np.asarray(r["x0"])
    A_ad, A_fd = np.asarray(r["A_autodiff"]), np.asarray(r["A_fd"])
    kink = labels.index("terrain_estimator/alpha_hat_filtered_x")
    sea = [i for i, name in enumerate(labels) if name.startswith("actuators/")]
    others = [j for j in range(len(labels)) if j != kink]
    assert np.linalg.norm((A_ad - A_fd)[np.ix_(sea, others)]) < 1e-6 * np.linalg.norm(
        A_fd[np.ix_(sea, others)])  # measured 9.7e-10
    h_blocks = r["fd_steps"]["h_blocks"]
    assert 0.0 < abs(x0[kink]) < h_blocks  # the difference does straddle the node
    # A central difference that stays on one segment (step a fifth of the distance) agrees.
    from coman_drake.analysis.full_loop import QuietStanding, _DiscreteMap

    diagram, context, _ = QuietStanding()
    step = _DiscreteMap(diagram, context).Step
    x_star = GetDiscreteState(context)
    assert abs(x_star[kink] - x0[kink]) < 1e-12
    e = np.zeros(x_star.size)
    e[kink] = abs(x0[kink]) / 5.0
    column = (step(x_star + e) - step(x_star - e)) / (2.0 * e[kink])
    assert np.linalg.norm(column[sea] - A_ad[sea, kink]) < 1e-6 * np.linalg.norm(
        A_ad[sea, kink])  # measured 5.8e-9
    # SAP's dead zone: the SEA motor velocities need a larger step than 1e-5 to move the solve.
    assert "actuators/motor_w_LKneeSag" in r["fd_steps"]["escalated_columns"]
    # What the differences miss, derived from SAP's tolerance and the largest step. A column is
    # unresolved when ±max_h still leaves the plant's velocities bit-identical on one side: SAP
    # accepted its warm start, the perturbation changing the momentum residual by less than
    # εᵣ ‖j_c‖. At rest the contact impulse j_c is the robot's weight over one tick, m g T, so the
    # contact forces such a column can move unseen are of order εᵣ m g, and its AutoDiff entries
    # in the rows through the solve are of order εᵣ m g / max_h or less (1.6e-2 per unit). The
    # largest are the F/T force rows (N per rad of the COM IK's warm start at the knees, 3.5e-3
    # measured); the F/T torques are those forces times sub-metre lever arms, and the plant's own
    # rows are smaller still (their moving is what resolves a column). The platform's PD impulses
    # (22 kg) only add to ‖j_c‖; the robot's mass alone gives the tighter bound.
    plant = full_loop_diagram.GetSubsystemByName("plant")
    robot_mass = plant.CalcTotalMass(plant.CreateDefaultContext(),
                                     [plant.GetModelInstanceByName("coman")])
    gravity = float(np.linalg.norm(plant.gravity_field().gravity_vector()))
    bound = SAP_REL_TOLERANCE * robot_mass * gravity / r["fd_steps"]["max_h"]
    assert r["autodiff_in_unresolved_fd_columns_max"] < bound, (
        r["autodiff_in_unresolved_fd_columns_max"], bound)


def _SlowComMode(modes):
    """The slowest real mode of a ``sagittal_modes`` / ``lateral_modes`` list."""
    real = [m for m in modes if m["frequency_hz"] == 0.0]
    assert real, modes
    return max(real, key=lambda m: m["s"][0])


# The slow COM modes against the design (eq. 3, I s² + B_d s + K_d = 0, standing gains), a hand
# calculation independent of the full loop's linearisation. Over-damped (B_d² ≫ 4 I K_d), the
# slow root is s ≈ −K_d/B_d (1 + I K_d/B_d² + …): −1.667 1/s about x (lateral), −2.2 about y
# (sagittal). The full loop is not the reduced pendulum, and what that leaves out moves the pole,
# each of these by a few to tens of percent:
#   - the inertia term I K_d/B_d²: +3 % (x), +12 % (y) with the lumped I = 2.7 kg·m² (faster);
#     less for the real robot, whose slow mode keeps the torso upright (ankles and hips
#     counter-rotate);
#   - the 2 Hz low-pass on the measured rates (the scenario's rate_filter_hz): the law's damping
#     grows by 1/(1 − |s|/ω_c), 15 % (x) and 21 % (y) at these poles (slower);
#   - where the plant's own damping acts: eq. 5 subtracts the identified B assuming it acts on the
#     link; acting across the spring (eq. 1) it would remove up to B from the rendered damping
#     (the reduced model with eq. 1's damper: −2.48 about x, +49 %);
#   - the compliant plant (SEA springs, servo, COM IK, sag compensation): its stiffness differs
#     from the identified K_s (sysid 2712/227 vs 2822/217), which scales the law's K and B alike
#     and cancels in K/B, but not in the gravity term, where the lumped 15.95 kg / 0.35 m model
#     stands for the robot.
# Band: s/(−K_d/B_d) in [0.8, 1.25] (±25 %, symmetric in log): a documented band around the
# design, not a bound on each leftover (the damper's placement alone could exceed it about x;
# that the full loop does not is part of what the test pins). Measured 1.07 (x) and 0.85 (y)
# with the 2 Hz filter (1.16 and 0.96 with the former 5 Hz); with K_d/B_d from 1.1 to 3.0 1/s and
# the filter at 2-10 Hz the ratio stayed in 0.86-1.20 (measured with 5 Hz gains elsewhere).
# Wrong gains in the controller fall outside: the two axes' gains swapped (0.71 sagittal, 2.8
# lateral), the walking set (0.56 sagittal), B_d × 1.5 (0.60, 0.71), K_d about y × 1.4 (1.44);
# an error under ~25 % does not (K_d about x × 0.75: 0.86), and K_d's action is checked more
# tightly by the scaling test below.
SLOW_COM_BAND = (0.8, 1.25)


def test_full_loop_fixed_point_and_spectrum(full_loop):
    """Quiet standing is a fixed point; four neutral modes at 1; all other modes inside the circle;
    the slow COM modes are the ankle pendulum at the designed −K_d/B_d.
    """
    r = full_loop
    assert r["operating_point"]["residual"] < 1e-7 and r["operating_point"]["steps"] <= 8
    assert len(r["neutral_modes"]) == 4
    assert all(abs(m["modulus"] - 1.0) < 1e-8 for m in r["neutral_modes"])
    assert {d for m in r["neutral_modes"] for d in m["directions"]} == {
        "waist:x", "waist:y", "waist:yaw", "waist:quaternion_norm"}
    assert abs(r["spectral_radius"] - 1.0) < 1e-8 and abs(r["spectral_radius_autodiff"] - 1.0) < 1e-8
    assert r["spectral_radius_excluding_neutral"] < 1.0  # measured 0.9999990 (friction creep)
    assert r["spectral_radius_excluding_neutral"] == r["dominant_modes"][0]["modulus"]
    gains = Scenario().controller.admittance
    for axis, k, joint in (("sagittal", 1, "AnkSag_q"), ("lateral", 0, "AnkLat_q")):
        mode = _SlowComMode(r[f"{axis}_modes"])
        assert mode["dofs"][0][0].endswith(joint), (axis, mode["dofs"])  # about the ankles
        designed = -gains.desired_stiffness[k] / gains.desired_damping[k]
        assert SLOW_COM_BAND[0] < mode["s"][0] / designed < SLOW_COM_BAND[1], (axis, mode["s"])
    json.dumps({k: r[k] for k in ("state_dim", "spectral_radius", "dominant_modes",
                                  "autodiff_vs_fd_rel_err", "autodiff_vs_fd_rel_err_by_system",
                                  "spectral_radius_excluding_neutral", "neutral_modes")})


def test_full_loop_slow_pole_scales_with_the_desired_stiffness(full_loop):
    """K_d × 4/3 on both axes moves each slow COM pole as eq. 3's slow root moves (derived ratio).

    The ratio s(c K_d)/s(K_d) of eq. 3's slow root is c = 4/3 for a massless plant and grows with
    the inertia: 1.350 (x) and 1.432 (y) with the lumped I = 2.7 kg·m². Most of what the full loop
    adds (the plant's stiffness, the damper's placement) scales both poles alike and cancels in
    the ratio; the gravity term does not, nor the rate filter's lag, which adds more damping to a
    faster pole (1/(1 − |s|/ω_c)) and pulls the ratio below c. Band: that bracket widened by 3 %
    either way (measured with the 2 Hz filter 1.309 (x) and 1.339 (y); with K_d × 0.75, 0.753 and
    0.729 against [0.743, 0.75] and [0.718, 0.75]; with 5 Hz: 1.349, 1.414, 0.736, 0.703). A K_d
    that did not reach the loop would leave the ratio at 1.
    """
    c, period = 4.0 / 3.0, 0.001
    scenario = Scenario(duration_s=1.0)
    gains = scenario.controller.admittance
    base_stiffness, damping = list(gains.desired_stiffness), list(gains.desired_damping)
    gains.desired_stiffness = [c * k for k in base_stiffness]
    scaled = LinearizeFullLoop(scenario, h=None)
    for axis, k in (("sagittal", 1), ("lateral", 0)):
        ratio = _SlowComMode(scaled[f"{axis}_modes"])["s"][0] / _SlowComMode(
            full_loop[f"{axis}_modes"])["s"][0]
        heavy = (DesiredPoles(I_KGM2, c * base_stiffness[k], damping[k], period)[0][0].real
                 / DesiredPoles(I_KGM2, base_stiffness[k], damping[k], period)[0][0].real)
        assert 0.97 * c < ratio < 1.03 * heavy, (axis, ratio, c, heavy)


@pytest.mark.parametrize("wn, zeta", [(5.0, 1.4), (6.0, 0.3)])
def test_fit_pole_pair_recovers_over_and_under_damped_pairs(wn, zeta):
    """FitPolePair finds ω_n and ζ of a noisy free response, over-damped or oscillating."""
    t = np.arange(0.0, 2.0, 0.002)
    s = np.roots([1.0, 2 * zeta * wn, wn * wn])
    y = 0.01 + np.real(0.02 * np.exp(s[0] * t) - 0.005 * np.exp(s[1] * t))
    y = y + 1e-5 * np.random.default_rng(0).standard_normal(t.size)
    fit = FitPolePair(t, y)
    assert fit["natural_frequency_radps"] == pytest.approx(wn, rel=0.01)
    assert fit["damping_ratio"] == pytest.approx(zeta, rel=0.01)


def test_release_damping_matches_the_linearisation():
    """Sagittal release (short run): the linearisation predicts the response and its damping ratio."""
    r = FitReleaseDamping(axis="y", settle_s=0.5, ramp_s=0.5, hold_s=0.2, free_s=1.5)
    assert r["linear_prediction_error"] < 0.02  # measured 0.26 % of the deflection
    assert abs(r["damping_ratio_rel_err"]["linearisation"]) < 0.2  # measured 0.4 %
    assert r["damping_ratio"]["release"] > 1.0  # the standing gains over-damp the return
    lead = r["dominant_modes"][0]
    assert lead["axis"] == "sagittal" and lead["share"] > 0.5 and lead["frequency_hz"] == 0.0
    # The pole pair fitted to the release and to the linearised prediction agree (measured
    # −0.660 / −0.650 1/s). It is a two-pole summary of a response that the 2 Hz rate filter
    # makes a mix of modes (the lead real mode at −1.88 1/s, share 0.71, and a 2 Hz pair at
    # ζ 0.39, share 0.24), so its slow pole is not any one mode's.
    assert r["slow_pole_per_s"]["linearisation_fit"] == pytest.approx(
        r["slow_pole_per_s"]["release"], rel=0.05)
    assert lead["s"][0] < r["slow_pole_per_s"]["release"] < 0.0
    assert math.isfinite(r["damping_ratio"]["reduced"])


def test_full_loop_gain_map_is_stable_at_the_standing_gains_and_grows_at_large_damping():
    """FullLoopGainMap (README, gains_y): about quiet standing the whole loop is stable at the
    paper's standing K_d^y = 110, B_d^y = 50 and at B_d^y = 150 (with the former 5 Hz rate filter
    it grew there), and has a growing ~8 Hz mode at B_d^y = 300 (the gains_y sweep's exp4 runs
    fall there, README).
    """
    from coman_drake.analysis.full_loop import FullLoopGainMap

    result = FullLoopGainMap([110.0], [50.0, 150.0, 300.0], "y")
    assert result["rho"][0, 0] < 1.0 and result["rho"][1, 0] < 1.0
    growing = result["rho"][2, 0]
    assert 1.0005 < growing < 1.02  # measured 1.0017
    assert 5.0 < result["top_frequency_hz"][2, 0] < 15.0  # measured 8.4 Hz


def test_the_linearised_loop_leaves_realistic_sensing_out():
    """DESIGN §7: a scenario with the coman sensing preset is linearised with ideal sensing (no
    faults block: its random source and time windows have no Jacobian).
    """
    import coman_drake
    from coman_drake.analysis.full_loop import QuietStanding

    scenario = coman_drake.Scenario(duration_s=0.5)
    scenario.sensing.preset = "coman"
    diagram, _, info = QuietStanding(scenario, settle_s=0.2)
    assert not diagram.HasSubsystemNamed("sensor_faults")
    assert info["residual"] < 1e-6
