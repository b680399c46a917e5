"""Tests of coman_drake.analysis.

The reduced loop of Fig. 2 linearised; Fig. 5; DESIGN.md §6; the whole closed loop linearised at
quiet standing and a release fitted beside it (issue 5).
"""

import json
import math

import numpy as np
import pytest
from pydrake.autodiffutils import AutoDiffXd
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
from coman_drake.plotting import PlotStabilityMaps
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


# Measured at 1 ms (damper across the spring, eq. 1, the default): standing x 0.99728, y 0.99724
# (consistent and measured alike: with the spring torque measured, q̂ = q); walking x 1.00564
# (a ~350 Hz pair, see below), y 0.99850.
@pytest.mark.parametrize("discretization", ["consistent", "measured"])
def test_standing_gains_are_stable_at_1ms(discretization):
    """Standing gains (Section 3): spectral radius < 1 on both axes, for the consistent and measured forms."""
    result = ReducedEigenvalues(*STANDING_GAINS, discretization=discretization, period_s=0.001)
    assert result["x"]["spectral_radius"] == pytest.approx(0.99728, abs=1e-4)
    assert result["y"]["spectral_radius"] == pytest.approx(0.99724, abs=1e-4)
    assert result["spectral_radius"] < 1.0


@pytest.mark.parametrize("discretization", ["consistent", "measured"])
def test_walking_gains_stable_about_y_not_x_with_the_damper_across_the_spring(discretization):
    """Walking gains, eq. 1's damper: y is stable; x (B_d = 400) has a growing ~350 Hz pair."""
    # The reference's steps reach the link through B every tick; with the law's q̇ gain
    # (B_d − B)/(K_s T) that loop grows once B (B_d − B) / (2 I K_s) passes about 1 (1.09 here).
    result = ReducedEigenvalues(*WALKING_GAINS, discretization=discretization, period_s=0.001)
    assert result["y"]["spectral_radius"] == pytest.approx(0.99850, abs=1e-4)
    lead = result["x"]["eigenvalues"][0]
    assert abs(lead) == pytest.approx(1.00564, abs=1e-4)
    assert abs(np.angle(lead)) / (2 * np.pi * 0.001) == pytest.approx(355.0, abs=10.0)


@pytest.mark.parametrize("discretization", ["consistent", "measured"])
@pytest.mark.parametrize("gains", [STANDING_GAINS, WALKING_GAINS], ids=["standing", "walking"])
def test_paper_gains_stable_with_the_damper_on_the_link(discretization, gains):
    """With the damper on the link (the model eq. 5 inverts) both gain sets are stable on both axes."""
    result = ReducedEigenvalues(*gains, discretization=discretization, period_s=0.001,
                                pendulum_params=ON_LINK)
    assert result["x"]["spectral_radius"] < 0.999
    assert result["y"]["spectral_radius"] < 0.999


def test_paper_form_has_a_growing_mode():
    """The literal eqs. 10-11: radius 1.0054 about y at 12.4 Hz (DESIGN §3: ≈ 1.005), 1.0047 about x."""
    result = ReducedEigenvalues(*STANDING_GAINS, discretization="paper", period_s=0.001)
    lead_y, lead_x = result["y"]["eigenvalues"][0], result["x"]["eigenvalues"][0]
    assert abs(lead_y) == pytest.approx(1.00542, abs=1e-4)
    assert abs(np.angle(lead_y)) / (2 * np.pi * 0.001) == pytest.approx(12.4, abs=0.3)
    assert abs(lead_x) == pytest.approx(1.00467, abs=1e-4)
    # Its continuous growth rate, ln ρ / T ≈ 5.4 1/s about y, does not vanish with the period.
    growth = [np.log(ReducedEigenvalues(discretization="paper", period_s=T)["y"]["spectral_radius"]) / T
              for T in (0.0005, 0.001, 0.002)]
    assert min(growth) > 5.0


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


# Measured (1 ms, 5 Hz filter, consistent form): damper on the link, y: wrong 1.00132 / held 0.99697,
# x: 1.00024 / 0.99805. Damper across the spring (default): tilt modes y 1.00177 / 0.99675, x 1.00108 /
# 0.99702, spectral radii y 1.354 / 1.372, x 3.70 / 3.82 (the tick-alternating kick mode).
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
    # Both spectral radii are set by a fast mode with negative real part (ticks alternate).
    for key in ("wrong_action", "held_estimate"):
        lead = result[f"{key}_eigenvalues"][0]
        assert abs(lead) > 1.3 and lead.real < 0


@pytest.mark.parametrize("pendulum, rel", [(ON_LINK, 0.05), (None, 0.05)], ids=["on_link", "across"])
def test_unfiltered_wrong_action_grows_at_the_predicted_rate(pendulum, rel):
    """Without the estimator's filter the y tilt grows as the lever of the docstring predicts."""
    result = WrongActionSpectralRadius("y", "consistent", period_s=0.0005, filter_hz=0.0,
                                       pendulum_params=pendulum)
    assert result["wrong_action_growth_rate_1_per_s"] == pytest.approx(
        result["predicted_growth_rate_1_per_s"], rel=rel)


# --- the whole closed loop (issue 5) ---------------------------------------------------------------

def _one_joint_pd_plant(kp=2e5, kd=2e3):
    """A discrete SAP plant: one 20 kg box on a revolute joint held by a PD-controlled actuator."""
    from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
    from pydrake.multibody.tree import PdControllerGains, RevoluteJoint, SpatialInertia
    from pydrake.systems.framework import DiagramBuilder
    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlant(MultibodyPlantConfig(time_step=0.001,
                                                      discrete_contact_approximation="sap",
                                                      use_sampled_output_ports=False), builder)
    body = plant.AddRigidBody("box", SpatialInertia.SolidBoxWithMass(20.0, 1.0, 1.0, 0.1))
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
    # Implicit PD: ∂v'/∂q = −T kp / (I + T (T kp + kd)) ≈ −51.5 1/s (0 without the gains).
    assert A[1, 0] == pytest.approx(-51.502, abs=0.01)


@pytest.fixture(scope="module")
def full_loop():
    """LinearizeFullLoop with the package defaults (~2 s)."""
    return LinearizeFullLoop()


def test_full_loop_autodiff_matches_finite_differences_on_every_system(full_loop):
    """Every system's rows (plant and F/T included) agree to 1e-4; the AutoDiff tick is the float one."""
    r = full_loop
    assert r["state_dim"] == 103
    assert set(r["jacobian_source"].values()) == {"autodiff"}
    assert r["autodiff_workarounds"]  # the platform's PD gains were restored
    assert r["autodiff_value_err"] < 1e-8
    assert r["autodiff_vs_fd_rel_err"] < 1e-4  # measured 2.5e-6
    for system, err in r["autodiff_vs_fd_rel_err_by_system"].items():
        assert err < 1e-4, system  # measured: plant 7e-7, sensors 2.5e-6, blocks <= 7e-9
    # SAP's dead zone: the SEA motor velocities need a larger step than 1e-5 to move the solve.
    assert "actuators/motor_w_LKneeSag" in r["fd_steps"]["escalated_columns"]
    # What the differences miss: the COM IK warm-start columns (3.5e-3 at the knees), whose
    # ±1e-2 moves one side of the solve only, within SAP's tolerance.
    assert r["autodiff_in_unresolved_fd_columns_max"] < 5e-3


def test_full_loop_fixed_point_and_spectrum(full_loop):
    """Quiet standing is a fixed point; four neutral modes at 1; all other modes inside the circle."""
    r = full_loop
    assert r["operating_point"]["residual"] < 1e-7 and r["operating_point"]["steps"] <= 8
    assert len(r["neutral_modes"]) == 4
    assert all(abs(m["modulus"] - 1.0) < 1e-8 for m in r["neutral_modes"])
    assert {d for m in r["neutral_modes"] for d in m["directions"]} == {
        "waist:x", "waist:y", "waist:yaw", "waist:quaternion_norm"}
    assert abs(r["spectral_radius"] - 1.0) < 1e-8 and abs(r["spectral_radius_autodiff"] - 1.0) < 1e-8
    assert r["spectral_radius_excluding_neutral"] < 1.0  # measured 0.9999990 (friction creep)
    assert r["spectral_radius_excluding_neutral"] == r["dominant_modes"][0]["modulus"]
    # The slow COM modes: sagittal s = −2.11 1/s, lateral −1.91 1/s (real poles).
    sagittal, lateral = r["sagittal_modes"][0], r["lateral_modes"][0]
    assert sagittal["s"][0] == pytest.approx(-2.11, abs=0.1) and sagittal["frequency_hz"] == 0.0
    assert lateral["s"][0] == pytest.approx(-1.91, abs=0.1) and lateral["frequency_hz"] == 0.0
    assert r["timing_s"]["linearisation"] < 5.0  # fixed point + AutoDiff + FD; measured ~0.8 s
    json.dumps({k: r[k] for k in ("state_dim", "spectral_radius", "dominant_modes",
                                  "autodiff_vs_fd_rel_err", "autodiff_vs_fd_rel_err_by_system",
                                  "spectral_radius_excluding_neutral", "neutral_modes")})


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
    assert lead["s"][0] == pytest.approx(r["slow_pole_per_s"]["release"], rel=0.2)
    assert math.isfinite(r["damping_ratio"]["reduced"])
