"""Tests of the terrain inclination estimator against the paper's eqs. (14)-(20)."""

import dataclasses
import math

import numpy as np
import pytest
from pydrake.autodiffutils import AutoDiffXd, ExtractGradient, ExtractValue, InitializeAutoDiff
from pydrake.common.eigen_geometry import Quaternion
from pydrake.math import RollPitchYaw, RotationMatrix
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from coman_drake.stabilizer.terrain_estimator import (
    TerrainEstimator,
    TerrainEstimator_,
    TerrainEstimatorParams,
)

WALK_PERIOD_S = 0.001  # the control period of the walking-block tests, s

PERIOD_S = 0.001
INPUTS = {"imu_rpy": 3, "foot_orientation_l": 4, "foot_orientation_r": 4, "cop_l": 2,
          "cop_r": 2, "force_z_l": 1, "force_z_r": 1}
OUTPUTS = {"terrain_inclination": 2, "equilibrium": 2, "terrain_inclination_raw": 2,
           "foot_inclination_l": 2, "foot_inclination_r": 2, "foot_valid": 2}
NUM_STATES = 8


# ---------------------------------------------------------------------------------------------
# Helpers: inputs, stepping, and the paper's equations written out independently.

def quat_x(angle):
    return [np.cos(angle / 2), np.sin(angle / 2), 0.0, 0.0]


def quat_y(angle):
    return [np.cos(angle / 2), 0.0, np.sin(angle / 2), 0.0]


def inputs(**overrides):
    """Both feet flat, loaded with 100 N, COP near the sole centre; IMU level."""
    u = {"imu_rpy": [0.0, 0.0, 0.0], "foot_orientation_l": [1.0, 0.0, 0.0, 0.0],
         "foot_orientation_r": [1.0, 0.0, 0.0, 0.0], "cop_l": [0.02, 0.0], "cop_r": [0.02, 0.0],
         "force_z_l": [100.0], "force_z_r": [100.0]}
    u.update(overrides)
    return {k: np.asarray(v, dtype=float).reshape(-1) for k, v in u.items()}


def make(params=None, period_s=PERIOD_S):
    system = TerrainEstimator(params or TerrainEstimatorParams(), period_s)
    return system, system.CreateDefaultContext()


def fix(system, context, u):
    for name in INPUTS:
        system.GetInputPort(name).FixValue(context, u[name])


def read(system, context):
    return {name: np.array(system.GetOutputPort(name).Eval(context)) for name in OUTPUTS}


def tick(system, context, u):
    """Applies inputs u, returns this tick's outputs, then stores the new state."""
    fix(system, context, u)
    out = read(system, context)
    new = system.EvalUniquePeriodicDiscreteUpdate(context).get_vector().CopyToVector()
    context.SetDiscreteState(new)
    return out


def foot_inclination_ref(rpy, quat):
    """Eqs. (14)-(16) with Drake's own rotations: R_IMU from RollPitchYaw with yaw set to 0."""
    R_imu = RollPitchYaw(rpy[0], rpy[1], 0.0).ToRotationMatrix().matrix()  # eq. (14)
    q = np.asarray(quat, dtype=float)
    R_foot = RotationMatrix(Quaternion(q / np.linalg.norm(q))).matrix()
    k = R_imu @ R_foot @ np.array([0.0, 0.0, 1.0])  # eq. (15)
    return np.array([np.arctan2(-k[1], k[2]), np.arctan2(k[0], k[2])])  # eq. (16)


def reference_tick(state, u, p, period_s=PERIOD_S):
    """The paper's eqs. (14)-(20) on one tick: (new state, outputs), read as in DESIGN.md §3."""
    alpha_t = [state[0:2].copy(), state[2:4].copy()]
    alpha_hat, filtered = state[4:6].copy(), state[6:8].copy()
    alpha_f, loaded, valid = [None, None], [False, False], [False, False]
    for i, side in enumerate("lr"):
        q = u[f"foot_orientation_{side}"]
        if np.all(np.isfinite(u["imu_rpy"][:2])) and np.all(np.isfinite(q)) and q @ q > 1e-12:
            alpha_f[i] = foot_inclination_ref(u["imu_rpy"], q)
        cop, f_z = u[f"cop_{side}"], u[f"force_z_{side}"][0]
        if np.all(np.isfinite(cop)) and np.isfinite(f_z):
            loaded[i] = f_z > p.force_z_min_N  # F of eq. (18)
            valid[i] = bool(loaded[i]
                            and p.cop_x_range_m[0] <= cop[0] <= p.cop_x_range_m[1]
                            and p.cop_y_range_m[0] <= cop[1] <= p.cop_y_range_m[1])
        if alpha_f[i] is not None and (valid[i] or not p.use_contact_logic):
            alpha_t[i] = alpha_f[i]  # eq. (17)
    if loaded[0] and loaded[1]:  # eq. (19)
        alpha_hat = 0.5 * (alpha_t[0] + alpha_t[1])
    elif loaded[0]:
        alpha_hat = alpha_t[0]
    elif loaded[1]:
        alpha_hat = alpha_t[1]
    a = 1.0 - np.exp(-2.0 * np.pi * np.asarray(p.cutoff_hz) * period_s)
    filtered = filtered + a * (alpha_hat - filtered)
    new_state = np.concatenate([alpha_t[0], alpha_t[1], alpha_hat, filtered])
    out = {"terrain_inclination": filtered,
           "equilibrium": -filtered if p.adapt_equilibrium else np.zeros(2),  # eq. (20)
           "terrain_inclination_raw": alpha_hat,
           "foot_inclination_l": alpha_t[0] if alpha_f[0] is None else alpha_f[0],
           "foot_inclination_r": alpha_t[1] if alpha_f[1] is None else alpha_f[1],
           "foot_valid": np.array(valid, dtype=float)}
    return new_state, out


def random_inputs(rng, nan_probability=0.0):
    """Random tilts, unnormalised quaternions, COPs inside and outside the band, light feet."""
    def quat():
        angles = rng.normal(0.0, 0.1, 3)
        q = RollPitchYaw(angles).ToQuaternion().wxyz()
        return q * rng.uniform(0.5, 2.0) * rng.choice([-1.0, 1.0])

    u = inputs(imu_rpy=[rng.normal(0, 0.1), rng.normal(0, 0.1), rng.uniform(-3, 3)],
               foot_orientation_l=quat(), foot_orientation_r=quat(),
               cop_l=[rng.uniform(-0.06, 0.13), rng.uniform(-0.06, 0.06)],
               cop_r=[rng.uniform(-0.06, 0.13), rng.uniform(-0.06, 0.06)],
               force_z_l=[rng.uniform(0.0, 60.0)], force_z_r=[rng.uniform(0.0, 60.0)])
    if rng.uniform() < nan_probability:
        name = rng.choice(list(INPUTS))
        u[name][rng.integers(INPUTS[name])] = rng.choice([np.nan, np.inf, -np.inf])
    return u


def assert_outputs_close(out, ref, atol=1e-12):
    for name in OUTPUTS:
        np.testing.assert_allclose(out[name], ref[name], rtol=0, atol=atol, err_msg=name)


# ---------------------------------------------------------------------------------------------
# Structure.

def test_ports_match_design_contract():
    """Input and output ports have the names, sizes and order of DESIGN.md §3."""
    system, _ = make()
    assert [(system.get_input_port(i).get_name(), system.get_input_port(i).size())
            for i in range(system.num_input_ports())] == list(INPUTS.items())
    assert [(system.get_output_port(i).get_name(), system.get_output_port(i).size())
            for i in range(system.num_output_ports())] == list(OUTPUTS.items())


@pytest.mark.parametrize("period_s", [0.001, 0.002])
def test_is_difference_equation_system(period_s):
    """The block is one periodic discrete update at period_s (a difference equation)."""
    system, context = make(period_s=period_s)
    assert system.IsDifferenceEquationSystem() == (True, period_s)
    assert context.num_discrete_state_groups() == 1
    assert context.get_discrete_state_vector().size() == NUM_STATES


def test_initial_state_is_flat_ground():
    """The default state is all zeros (flat ground assumed)."""
    _, context = make()
    np.testing.assert_array_equal(context.get_discrete_state_vector().CopyToVector(),
                                  np.zeros(NUM_STATES))


def test_default_params_are_the_papers():
    """Defaults are Section 2.2/3's values: COP band, 10 N, 5 Hz, logic and adaptation on."""
    p = TerrainEstimatorParams()
    assert p.cop_x_range_m == [-0.03, 0.10] and p.cop_y_range_m == [-0.04, 0.04]
    assert p.force_z_min_N == 10.0 and p.cutoff_hz == [5.0, 5.0]
    assert p.use_contact_logic is True and p.adapt_equilibrium is True


# ---------------------------------------------------------------------------------------------
# Eqs. (14)-(16): the foot inclination.

def test_hand_worked_pitch():
    """IMU pitch 0.1 rad and a sole pitched −0.05 rad in the waist give α_f = [0, 0.05]."""
    system, context = make()
    out = tick(system, context, inputs(imu_rpy=[0.0, 0.1, 0.0],
                                       foot_orientation_l=quat_y(-0.05),
                                       foot_orientation_r=quat_y(-0.05)))
    for name in ("foot_inclination_l", "foot_inclination_r", "terrain_inclination_raw"):
        np.testing.assert_allclose(out[name], [0.0, 0.05], atol=1e-15)
    a = 1.0 - np.exp(-2.0 * np.pi * 5.0 * PERIOD_S)
    np.testing.assert_allclose(out["terrain_inclination"], [0.0, 0.05 * a], atol=1e-15)
    np.testing.assert_allclose(out["equilibrium"], [0.0, -0.05 * a], atol=1e-15)


def test_hand_worked_roll():
    """IMU roll 0.1 rad and a sole rolled −0.03 rad in the waist give α_f = [0.07, 0]."""
    system, context = make()
    out = tick(system, context, inputs(imu_rpy=[0.1, 0.0, 0.0],
                                       foot_orientation_l=quat_x(-0.03)))
    np.testing.assert_allclose(out["foot_inclination_l"], [0.07, 0.0], atol=1e-15)
    np.testing.assert_allclose(out["foot_inclination_r"], [0.1, 0.0], atol=1e-15)


def test_yaw_is_dropped_and_quaternion_normalised():
    """IMU yaw does not change α_f (eq. 14); a scaled or negated quaternion gives the same α_f."""
    base = inputs(imu_rpy=[0.05, -0.08, 0.0], foot_orientation_l=quat_y(0.02))
    system, context = make()
    ref = tick(system, context, base)["foot_inclination_l"]
    for yaw, scale in [(1.3, 1.0), (-2.9, 3.0), (0.0, -0.4)]:
        u = dict(base, imu_rpy=np.array([0.05, -0.08, yaw]),
                 foot_orientation_l=scale * base["foot_orientation_l"])
        system, context = make()
        np.testing.assert_allclose(tick(system, context, u)["foot_inclination_l"], ref,
                                   atol=1e-15)


def test_matches_drake_rotations_on_random_tilts():
    """α_f equals eqs. (14)-(16) computed with Drake's RollPitchYaw and RotationMatrix."""
    rng = np.random.default_rng(1)
    system, context = make()
    for _ in range(20):
        u = random_inputs(rng)
        fix(system, context, u)
        out = read(system, context)
        for side in "lr":
            np.testing.assert_allclose(out[f"foot_inclination_{side}"],
                                       foot_inclination_ref(u["imu_rpy"],
                                                            u[f"foot_orientation_{side}"]),
                                       atol=1e-14)


# ---------------------------------------------------------------------------------------------
# Tick-by-tick agreement with the equations.

def test_random_sequence_matches_reference():
    """Over 200 random ticks every output and the state equal eqs. (14)-(20) simulated by hand."""
    rng = np.random.default_rng(2024)
    p = TerrainEstimatorParams(cutoff_hz=[2.0, 5.0])
    system, context = make(p)
    state = np.zeros(NUM_STATES)
    phases = set()
    for _ in range(200):
        u = random_inputs(rng, nan_probability=0.05)
        state, ref = reference_tick(state, u, p)
        out = tick(system, context, u)
        assert_outputs_close(out, ref)
        np.testing.assert_allclose(context.get_discrete_state_vector().CopyToVector(), state,
                                   rtol=0, atol=1e-12)
        phases.add((u["force_z_l"][0] > 10.0, u["force_z_r"][0] > 10.0,
                    tuple(out["foot_valid"])))
    assert len(phases) >= 6  # single/double/no support, valid and invalid feet all occurred


def test_simulator_steps_match_reference():
    """Stepping a Simulator tick by tick gives each tick's reference values at t = iT."""
    rng = np.random.default_rng(7)
    p = TerrainEstimatorParams()
    system, _ = make(p)
    simulator = Simulator(system)
    context = simulator.get_mutable_context()
    state = np.zeros(NUM_STATES)
    for i in range(50):
        u = random_inputs(rng)
        fix(system, context, u)
        if i == 0:
            simulator.Initialize()
        state, ref = reference_tick(state, u, p)
        assert context.get_time() == pytest.approx(i * PERIOD_S)
        assert_outputs_close(read(system, context), ref)
        simulator.AdvanceTo((i + 1) * PERIOD_S)
        np.testing.assert_allclose(context.get_discrete_state_vector().CopyToVector(), state,
                                   rtol=0, atol=1e-12)


# ---------------------------------------------------------------------------------------------
# Eqs. (17)-(18): when a foot is a valid probe.

PREVIOUS = np.array([0.011, -0.012, 0.021, -0.022, 0.03, -0.03, 0.004, -0.005])
TILTED = quat_y(0.05)  # α_f = [0, 0.05] with a level IMU


@pytest.mark.parametrize("cop, force, valid", [
    ([0.02, 0.0], 100.0, True),
    ([-0.03, -0.04], 100.0, True),  # the band's corners are inside (≤, eq. 18)
    ([0.10, 0.04], 100.0, True),
    ([-0.031, 0.0], 100.0, False),  # behind x− (heel edge)
    ([0.101, 0.0], 100.0, False),  # beyond x+ (toe edge)
    ([0.02, -0.041], 100.0, False),  # beyond y−
    ([0.02, 0.041], 100.0, False),  # beyond y+
    ([0.02, 0.0], 9.9, False),  # F below F_z^min
    ([0.02, 0.0], 10.0, False),  # F must exceed F_z^min strictly
])
def test_left_foot_probe_logic(cop, force, valid):
    """α_t^l takes α_f^l only when X∩Y∩F holds, else keeps its last value (eqs. 17-18)."""
    system, context = make()
    context.SetDiscreteState(PREVIOUS)
    out = tick(system, context, inputs(foot_orientation_l=TILTED, foot_orientation_r=TILTED,
                                       cop_l=cop, force_z_l=[force]))
    state = context.get_discrete_state_vector().CopyToVector()
    np.testing.assert_allclose(out["foot_inclination_l"], [0.0, 0.05], atol=1e-15)
    np.testing.assert_array_equal(out["foot_valid"], [float(valid), 1.0])
    expected_l = [0.0, 0.05] if valid else PREVIOUS[0:2]
    np.testing.assert_allclose(state[0:2], expected_l, atol=1e-15)
    np.testing.assert_allclose(state[2:4], [0.0, 0.05], atol=1e-15)


def test_right_foot_probe_logic_mirrors_left():
    """The right foot's X∩Y∩F test uses its own COP and force (eqs. 17-18)."""
    system, context = make()
    context.SetDiscreteState(PREVIOUS)
    out = tick(system, context, inputs(foot_orientation_l=TILTED, foot_orientation_r=TILTED,
                                       cop_r=[0.12, 0.0]))
    state = context.get_discrete_state_vector().CopyToVector()
    np.testing.assert_array_equal(out["foot_valid"], [1.0, 0.0])
    np.testing.assert_allclose(state[0:2], [0.0, 0.05], atol=1e-15)
    np.testing.assert_array_equal(state[2:4], PREVIOUS[2:4])


# ---------------------------------------------------------------------------------------------
# Eq. (19): support phases.

@pytest.mark.parametrize("f_l, f_r, phase", [
    (100.0, 100.0, "both"), (100.0, 5.0, "left"), (5.0, 100.0, "right"), (5.0, 5.0, "none"),
    (100.0, 10.0, "left"), (10.0, 10.0, "none"),
])
def test_support_phase_selects_estimate(f_l, f_r, phase):
    """α̂ is α_t^l, α_t^r, their mean, or held, by the support phase of eq. (19)."""
    system, context = make()
    context.SetDiscreteState(PREVIOUS)
    # COP at the toe edge: neither foot updates α_t, so α̂ is built from the held α_t.
    out = tick(system, context, inputs(cop_l=[0.12, 0.0], cop_r=[0.12, 0.0],
                                       force_z_l=[f_l], force_z_r=[f_r]))
    expected = {"both": 0.5 * (PREVIOUS[0:2] + PREVIOUS[2:4]), "left": PREVIOUS[0:2],
                "right": PREVIOUS[2:4], "none": PREVIOUS[4:6]}[phase]
    np.testing.assert_allclose(out["terrain_inclination_raw"], expected, rtol=0, atol=1e-15)


def test_single_support_uses_fresh_foot_estimate():
    """In left single support with a valid left foot, α̂ = α_f^l of this tick (eqs. 17, 19)."""
    system, context = make()
    context.SetDiscreteState(PREVIOUS)
    out = tick(system, context, inputs(foot_orientation_l=TILTED, force_z_r=[0.0]))
    np.testing.assert_allclose(out["terrain_inclination_raw"], [0.0, 0.05], atol=1e-15)


# ---------------------------------------------------------------------------------------------
# Filter and eq. (20).

def test_filter_step_response_matches_cutoff():
    """A step in α̂ gives 1 − (1 − a)^n after n ticks, ≈ 63 % at t = 1/(2π f_c), per axis."""
    cutoff = [2.0, 5.0]
    system, context = make(TerrainEstimatorParams(cutoff_hz=cutoff))
    u = inputs(imu_rpy=[0.1, -0.2, 0.0])  # level soles in a tilted waist
    step = foot_inclination_ref(u["imu_rpy"], [1.0, 0.0, 0.0, 0.0])  # α̂ from the first tick
    a = 1.0 - np.exp(-2.0 * np.pi * np.array(cutoff) * PERIOD_S)
    history = []
    for n in range(1, 201):
        out = tick(system, context, u)
        np.testing.assert_allclose(out["terrain_inclination"],
                                   step * (1.0 - (1.0 - a) ** n), rtol=1e-12)
        history.append(out["terrain_inclination"] / step)
    for axis, f_c in enumerate(cutoff):
        n_tau = int(round(1.0 / (2.0 * np.pi * f_c * PERIOD_S)))
        assert history[n_tau - 1][axis] == pytest.approx(1.0 - np.exp(-1.0), abs=0.01)


def test_equilibrium_is_minus_filtered_estimate():
    """The equilibrium is −terrain_inclination on every tick (eq. 20)."""
    rng = np.random.default_rng(3)
    system, context = make()
    for _ in range(30):
        out = tick(system, context, random_inputs(rng))
        np.testing.assert_array_equal(out["equilibrium"], -out["terrain_inclination"])


def test_adapt_equilibrium_off_gives_zero_equilibrium():
    """With adapt_equilibrium False the equilibrium is zero but the inclination is estimated."""
    system, context = make(TerrainEstimatorParams(adapt_equilibrium=False))
    for _ in range(10):
        out = tick(system, context, inputs(imu_rpy=[0.0, 0.1, 0.0]))
    np.testing.assert_array_equal(out["equilibrium"], [0.0, 0.0])
    assert out["terrain_inclination"][1] > 0.02
    np.testing.assert_allclose(out["terrain_inclination_raw"], [0.0, 0.1], atol=1e-15)


def test_without_contact_logic_foot_inclination_is_taken():
    """use_contact_logic False: α_t = α_f even with the COP at the edge (the naive baseline)."""
    system, context = make(TerrainEstimatorParams(use_contact_logic=False))
    context.SetDiscreteState(PREVIOUS)
    out = tick(system, context, inputs(foot_orientation_l=TILTED, foot_orientation_r=TILTED,
                                       cop_l=[0.13, 0.0], cop_r=[-0.05, 0.05]))
    state = context.get_discrete_state_vector().CopyToVector()
    np.testing.assert_allclose(state[0:4], [0.0, 0.05, 0.0, 0.05], atol=1e-15)
    np.testing.assert_allclose(out["terrain_inclination_raw"], [0.0, 0.05], atol=1e-15)
    np.testing.assert_array_equal(out["foot_valid"], [0.0, 0.0])  # still reports X∩Y∩F


def test_without_contact_logic_support_phase_still_uses_force():
    """use_contact_logic False still holds α̂ when no foot exceeds F_z^min (eq. 19)."""
    system, context = make(TerrainEstimatorParams(use_contact_logic=False))
    context.SetDiscreteState(PREVIOUS)
    out = tick(system, context, inputs(foot_orientation_l=TILTED, force_z_l=[3.0],
                                       force_z_r=[3.0]))
    state = context.get_discrete_state_vector().CopyToVector()
    np.testing.assert_allclose(state[0:2], [0.0, 0.05], atol=1e-15)  # α_t follows α_f
    np.testing.assert_array_equal(out["terrain_inclination_raw"], PREVIOUS[4:6])


# ---------------------------------------------------------------------------------------------
# Faults.

@pytest.mark.parametrize("name, index", [
    ("force_z_l", 0), ("cop_l", 0), ("cop_l", 1), ("imu_rpy", 0), ("imu_rpy", 1),
    ("foot_orientation_l", 0), ("foot_orientation_l", 3),
])
@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite_input_holds_left_estimate(name, index, bad):
    """A NaN/inf in the left foot's sensing or the IMU never reaches the outputs; α_t^l holds."""
    system, context = make()
    context.SetDiscreteState(PREVIOUS)
    u = inputs(foot_orientation_l=TILTED, foot_orientation_r=TILTED)
    u[name][index] = bad
    out = tick(system, context, u)
    state = context.get_discrete_state_vector().CopyToVector()
    for value in out.values():
        assert np.all(np.isfinite(value))
    assert np.all(np.isfinite(state))
    np.testing.assert_array_equal(state[0:2], PREVIOUS[0:2])
    np.testing.assert_array_equal(state[2:4], [0.0, 0.05] if name != "imu_rpy" else PREVIOUS[2:4])
    # foot_valid reports the contact test X∩Y∩F: an F/T or COP fault fails it, an orientation
    # fault does not (the contact is fine, only α_f is unavailable).
    assert out["foot_valid"][0] == (0.0 if name in ("force_z_l", "cop_l") else 1.0)


@pytest.mark.parametrize("fault", ["force_z_l", "force_z_r", "imu_rpy"])
def test_persistent_nan_holds_estimate(fault):
    """A sensor stuck at NaN while the slope changes keeps the outputs finite and α̂ held."""
    system, context = make()
    for _ in range(50):
        tick(system, context, inputs(imu_rpy=[0.0, 0.1, 0.0]))
    held = context.get_discrete_state_vector().CopyToVector()[4:6]
    u = inputs(imu_rpy=[0.0, 0.2, 0.0])  # the measured tilt changes ...
    if fault == "imu_rpy":
        u["imu_rpy"][0] = np.nan  # ... but the IMU is broken (both feet loaded)
    else:
        u[fault][0] = np.nan  # ... but this foot's F/T is broken and the other foot is unloaded
        u["force_z_r" if fault == "force_z_l" else "force_z_l"][0] = 0.0
    for _ in range(20):
        out = tick(system, context, u)
        assert all(np.all(np.isfinite(v)) for v in out.values())
        np.testing.assert_array_equal(out["terrain_inclination_raw"], held)


def test_zero_quaternion_is_no_measurement():
    """An all-zero orientation quaternion holds α_t and outputs stay finite."""
    system, context = make()
    context.SetDiscreteState(PREVIOUS)
    out = tick(system, context, inputs(foot_orientation_r=[0.0, 0.0, 0.0, 0.0]))
    assert all(np.all(np.isfinite(v)) for v in out.values())
    np.testing.assert_array_equal(context.get_discrete_state_vector().CopyToVector()[2:4],
                                  PREVIOUS[2:4])
    np.testing.assert_array_equal(out["foot_inclination_r"], PREVIOUS[2:4])


# ---------------------------------------------------------------------------------------------
# Configuration errors.

@pytest.mark.parametrize("field, value", [
    ("cop_x_range_m", [0.10, -0.03]),
    ("cop_x_range_m", [0.05, 0.05]),
    ("cop_x_range_m", [0.1]),
    ("cop_y_range_m", [0.04, -0.04]),
    ("cop_y_range_m", [0.0, np.nan]),
    ("force_z_min_N", -1.0),
    ("force_z_min_N", np.nan),
    ("force_z_min_N", "ten"),
    ("cutoff_hz", [0.0, 5.0]),
    ("cutoff_hz", [5.0, -1.0]),
    ("cutoff_hz", [np.inf, 5.0]),
    ("cutoff_hz", [5.0, 5.0, 5.0]),
    ("use_contact_logic", 1),
    ("adapt_equilibrium", "yes"),
    ("edge_hold_max_s", 0.0),
    ("edge_hold_max_s", -0.1),
    ("edge_hold_max_s", np.nan),
    ("edge_hold_max_s", "long"),
])
def test_bad_params_raise_naming_field(field, value):
    """An out-of-range parameter raises ValueError naming the field and the accepted values."""
    with pytest.raises(ValueError, match=field) as info:
        TerrainEstimatorParams(**{field: value})
    assert "accepted" in str(info.value) or "must be" in str(info.value)


def test_params_mutated_after_validation_are_rechecked():
    """A params object made invalid after creation is rejected by the constructor."""
    p = TerrainEstimatorParams()
    p.cutoff_hz = [-1.0, 5.0]
    with pytest.raises(ValueError, match="cutoff_hz"):
        TerrainEstimator(p, PERIOD_S)


def test_system_keeps_its_own_params_copy():
    """Changing the caller's params after construction does not change the block."""
    p = TerrainEstimatorParams()
    system = TerrainEstimator(p, PERIOD_S)
    p.force_z_min_N = 500.0
    assert system.params().force_z_min_N == 10.0


@pytest.mark.parametrize("period_s", [0.0, -0.001, np.nan, "fast"])
def test_bad_period_raises(period_s):
    """A non-positive or non-numeric period raises ValueError naming period_s."""
    with pytest.raises(ValueError, match="period_s"):
        TerrainEstimator(TerrainEstimatorParams(), period_s)


def test_wrong_input_size_fails_at_connection():
    """Connecting a size-3 source to cop_l (size 2) raises at DiagramBuilder.Connect."""
    builder = DiagramBuilder()
    estimator = builder.AddSystem(TerrainEstimator(TerrainEstimatorParams(), PERIOD_S))
    source = builder.AddSystem(ConstantVectorSource(np.zeros(3)))
    with pytest.raises(RuntimeError, match="cop_l"):
        builder.Connect(source.get_output_port(), estimator.GetInputPort("cop_l"))


# ---------------------------------------------------------------------------------------------
# Scalar types and gradients.

def test_autodiff_gives_identical_values():
    """ToScalarType[AutoDiffXd], ToAutoDiffXd and TerrainEstimator_[AutoDiffXd] match float."""
    rng = np.random.default_rng(11)
    p = TerrainEstimatorParams(cutoff_hz=[2.0, 5.0])
    system, context = make(p)
    converted = [system.ToScalarType[AutoDiffXd](), system.ToAutoDiffXd(),
                 TerrainEstimator_[AutoDiffXd](p, PERIOD_S)]
    contexts = [s.CreateDefaultContext() for s in converted]
    for _ in range(40):
        fix(system, context, random_inputs(rng, nan_probability=0.1))
        expected = read(system, context)
        for ad_system, ad_context in zip(converted, contexts):
            ad_system.FixInputPortsFrom(system, context, ad_context)
            for name in OUTPUTS:
                value = ExtractValue(ad_system.GetOutputPort(name).Eval(ad_context)).ravel()
                np.testing.assert_array_equal(value, expected[name], err_msg=name)
            new = ad_system.EvalUniquePeriodicDiscreteUpdate(ad_context).get_vector()
            ad_context.SetDiscreteState(new.CopyToVector())
        context.SetDiscreteState(
            system.EvalUniquePeriodicDiscreteUpdate(context).get_vector().CopyToVector())
    assert converted[0].params() == p and converted[0].period_s() == PERIOD_S


def _update_float(system, context, z):
    """Discrete update as a function of z = [state (8), inputs (17)], float."""
    context.SetDiscreteState(z[:NUM_STATES])
    start = NUM_STATES
    for name, size in INPUTS.items():
        system.GetInputPort(name).FixValue(context, z[start:start + size])
        start += size
    return system.EvalUniquePeriodicDiscreteUpdate(context).get_vector().CopyToVector()


def _update_jacobian(system, z):
    """d(new state)/dz by AutoDiffXd of EvalUniquePeriodicDiscreteUpdate."""
    ad_system = system.ToAutoDiffXd()
    ad_context = ad_system.CreateDefaultContext()
    z_ad = InitializeAutoDiff(z).ravel()
    ad_context.SetDiscreteState(z_ad[:NUM_STATES])
    start = NUM_STATES
    for name, size in INPUTS.items():
        ad_system.GetInputPort(name).FixValue(ad_context, z_ad[start:start + size])
        start += size
    new = ad_system.EvalUniquePeriodicDiscreteUpdate(ad_context).get_vector().CopyToVector()
    return ExtractValue(new).ravel(), ExtractGradient(new)


@pytest.mark.parametrize("case", ["double_support", "left_support", "right_edge", "no_logic"])
def test_update_jacobian_matches_finite_differences(case):
    """The AutoDiff Jacobian of the update w.r.t. state and inputs equals central differences."""
    rng = np.random.default_rng(5)
    p = TerrainEstimatorParams(use_contact_logic=(case != "no_logic"), cutoff_hz=[2.0, 5.0])
    system, context = make(p)
    u = inputs(imu_rpy=[0.07, -0.12, 0.4],
               foot_orientation_l=1.3 * RollPitchYaw(0.03, 0.05, 0.2).ToQuaternion().wxyz(),
               foot_orientation_r=0.8 * RollPitchYaw(-0.04, 0.1, -0.1).ToQuaternion().wxyz(),
               cop_l=[0.03, 0.01], cop_r=[0.12 if case == "right_edge" else 0.05, -0.01],
               force_z_l=[80.0], force_z_r=[2.0 if case == "left_support" else 70.0])
    z = np.concatenate([rng.normal(0.0, 0.05, NUM_STATES)] + [u[name] for name in INPUTS])
    value, jacobian = _update_jacobian(system, z)
    np.testing.assert_array_equal(value, _update_float(system, context, z))
    h = 1e-6
    numeric = np.zeros_like(jacobian)
    for j in range(z.size):
        dz = np.zeros_like(z)
        dz[j] = h
        numeric[:, j] = (_update_float(system, context, z + dz)
                         - _update_float(system, context, z - dz)) / (2 * h)
    np.testing.assert_allclose(jacobian, numeric, rtol=1e-6, atol=1e-8)
    assert np.abs(jacobian[:, NUM_STATES:]).max() > 0.1  # the inputs do drive the state


def test_params_are_plain_yaml_friendly_dataclass():
    """The params dataclass has only the contract's fields, in order, each with a default."""
    fields = [f.name for f in dataclasses.fields(TerrainEstimatorParams)]
    assert fields == ["cop_x_range_m", "cop_y_range_m", "force_z_min_N", "cutoff_hz",
                      "use_contact_logic", "adapt_equilibrium", "fresh_feet_only",
                      "edge_hold_max_s", "per_axis_bands", "double_support_roll_probe",
                      "double_support_edge_pitch", "filter_type"]


# --- the walking additions (README "Walking in place"); every expected value is recomputed
# here from the stated equations, not read from the blocks.
# ---------------------------------------------------------------------------------------------
# The estimator's fresh feet.

def _Estimator(fresh, edge_hold_max_s=math.inf):
    params = TerrainEstimatorParams(cutoff_hz=[1000.0, 1000.0], fresh_feet_only=fresh,
                                    edge_hold_max_s=edge_hold_max_s)
    block = TerrainEstimator(params, WALK_PERIOD_S)
    return block, block.CreateDefaultContext()


def _Foot(pitch_rad):
    """Quaternion [w, x, y, z] of a sole pitched by ``pitch_rad`` in the (level) waist frame."""
    return [math.cos(pitch_rad / 2), 0.0, math.sin(pitch_rad / 2), 0.0]


def _Estimate(block, context, pitch_l, pitch_r, f_l, f_r, cop_l=(0.0, 0.0), cop_r=(0.0, 0.0)):
    for name, value in (("imu_rpy", [0.0, 0.0, 0.0]), ("foot_orientation_l", _Foot(pitch_l)),
                        ("foot_orientation_r", _Foot(pitch_r)), ("cop_l", cop_l),
                        ("cop_r", cop_r), ("force_z_l", [f_l]), ("force_z_r", [f_r])):
        block.GetInputPort(name).FixValue(context, np.asarray(value, dtype=float))
    raw = block.GetOutputPort("terrain_inclination_raw").Eval(context)[1]
    context.SetDiscreteState(block.EvalUniquePeriodicDiscreteUpdate(context).get_vector()
                             .CopyToVector())
    return raw


@pytest.mark.parametrize("fresh", [False, True])
def test_a_landing_foot_counts_once_refreshed(fresh):
    block, context = _Estimator(fresh)
    old, new = 0.05, 0.10
    _Estimate(block, context, old, old, 80.0, 80.0)  # both feet valid on the old slope
    for _ in range(3):  # the right foot lifts: the left alone, on the new slope
        assert _Estimate(block, context, new, 0.0, 150.0, 0.0) == pytest.approx(new)
    # Heel strike of the right foot: loaded, COP at the heel (outside X), α_t still the old one.
    raw = _Estimate(block, context, new, 0.0, 130.0, 20.0, cop_r=(-0.06, 0.0))
    if fresh:
        assert raw == pytest.approx(new)  # eq. 19 keeps to the refreshed left foot
    else:
        assert raw == pytest.approx(0.5 * (new + old))  # the paper's average, stale α_t^r
    # Once the right foot is flat (valid), it counts again in both variants.
    assert _Estimate(block, context, new, new, 80.0, 80.0) == pytest.approx(new)


@pytest.mark.parametrize("fresh", [False, True])
def test_a_foot_held_on_its_edge_probes_again_after_edge_hold_max_s(fresh):
    """The paper's eq. 17 holds α_t while the COP is outside the band, however long (default);
    with ``edge_hold_max_s`` a foot loaded outside the band for longer than that is a probe
    again (α_t = α_f) until it passes eq. 18 or unloads, and its timer restarts each time.
    """
    old, new, hold_s = 0.05, 0.10, 0.010  # 10 ticks of 1 ms
    edge = (0.0, -0.05)  # the COP on the sole's inner lateral edge (Y is ±0.04 m)
    for limit in (math.inf, hold_s):
        block, context = _Estimator(fresh, limit)
        _Estimate(block, context, old, old, 80.0, 80.0)  # both valid on the old slope
        raws = [_Estimate(block, context, new, new, 80.0, 80.0, cop_l=edge, cop_r=edge)
                for _ in range(30)]
        if math.isinf(limit):
            assert raws == [pytest.approx(old)] * 30  # held for the whole 30 ms
            assert "edge_time_l" not in block.state_names()
            continue
        # Held for the first 10 ticks (the timer reaches 10 ms on the 10th), then probing.
        assert raws[:10] == [pytest.approx(old)] * 10
        assert raws[10:] == [pytest.approx(new)] * 20
        names = block.state_names()
        timers = context.get_discrete_state_vector().CopyToVector()[
            [names.index("edge_time_l"), names.index("edge_time_r")]]
        np.testing.assert_allclose(timers, 0.030, atol=1e-12)
        # Back inside the band: valid, the timer restarts; unloaded: the timer restarts too.
        _Estimate(block, context, new, new, 80.0, 0.0, cop_l=(0.0, 0.0), cop_r=edge)
        timers = context.get_discrete_state_vector().CopyToVector()[
            [names.index("edge_time_l"), names.index("edge_time_r")]]
        np.testing.assert_allclose(timers, 0.0, atol=1e-12)
        # A new slope under the edge-loaded foot is held again for 10 ticks.
        raws = [_Estimate(block, context, 0.2, 0.2, 80.0, 0.0, cop_l=edge) for _ in range(12)]
        assert raws[:10] == [pytest.approx(new)] * 10 and raws[11] == pytest.approx(0.2)


def test_edge_hold_estimator_converts_to_autodiff_with_identical_values():
    block, context = _Estimator(True, 0.005)
    ad = block.ToAutoDiffXd()
    ad_context = ad.CreateDefaultContext()
    for k in range(8):
        cop = (0.0, -0.05) if k > 1 else (0.0, 0.0)
        for sys, ctx in ((block, context), (ad, ad_context)):
            for name, value in (("imu_rpy", [0.0, 0.0, 0.0]), ("foot_orientation_l", _Foot(0.1 * k)),
                                ("foot_orientation_r", _Foot(0.1 * k)), ("cop_l", cop),
                                ("cop_r", cop), ("force_z_l", [80.0]), ("force_z_r", [80.0])):
                sys.GetInputPort(name).FixValue(ctx, np.asarray(value, dtype=float))
        z = block.EvalUniquePeriodicDiscreteUpdate(context).get_vector().CopyToVector()
        z_ad = [v.value() for v in ad.EvalUniquePeriodicDiscreteUpdate(ad_context).get_vector()
                .CopyToVector()]
        np.testing.assert_array_equal(z, z_ad)
        context.SetDiscreteState(z)
        ad_context.SetDiscreteState(np.array([AutoDiffXd(v) for v in z]))


# ---------------------------------------------------------------------------------------------
# Per-axis bands (per_axis_bands, ours): eq. 17 refreshes each axis of α_t on its own band.

def _Tilted(roll_rad, pitch_rad):
    """Quaternion [w, x, y, z] of a sole rolled then pitched, R_y(pitch)·R_x(roll)."""
    q = RollPitchYaw(roll_rad, pitch_rad, 0.0).ToQuaternion()
    return [q.w(), q.x(), q.y(), q.z()]


def _Alpha(tilt):
    """Eq. 16 of a sole tilted by (roll, pitch) on a level IMU (the reference above)."""
    return foot_inclination_ref([0.0, 0.0, 0.0], _Tilted(*tilt))


def _Probe(block, context, u):
    """One tick with the inputs ``u`` (by port name); returns the raw α̂ (eq. 19)."""
    for name, value in u.items():
        if block.HasInputPort(name):  # the paper's estimator has no sole-position ports
            block.GetInputPort(name).FixValue(context, np.asarray(value, dtype=float))
    raw = np.array(block.GetOutputPort("terrain_inclination_raw").Eval(context))
    context.SetDiscreteState(block.EvalUniquePeriodicDiscreteUpdate(context).get_vector()
                             .CopyToVector())
    return raw


def _Step(block, context, feet, forces, cops):
    """One tick on a level IMU; returns the raw α̂ (eq. 19), [about x, about y]."""
    return _Probe(block, context, {
        "imu_rpy": [0.0, 0.0, 0.0], "foot_orientation_l": _Tilted(*feet[0]),
        "foot_orientation_r": _Tilted(*feet[1]), "cop_l": cops[0], "cop_r": cops[1],
        "force_z_l": [forces[0]], "force_z_r": [forces[1]]})


@pytest.mark.parametrize("fresh", [False, True])
def test_per_axis_bands_refresh_the_axis_whose_band_holds(fresh):
    """A sole on a lateral edge (y outside Y, x inside X) refreshes its pitch and holds its roll;
    on its heel (x outside X, y inside Y) it refreshes its roll and holds its pitch; the paper's
    eq. 18 (per_axis_bands False) holds both; on a corner both are held either way.
    """
    old, new = (0.02, 0.05), (0.06, 0.11)  # (roll, pitch) of the plate, rad
    centre, lateral, heel, corner = (0.02, 0.0), (0.02, -0.05), (-0.05, 0.0), (-0.05, 0.05)
    for per_axis in (False, True):
        params = TerrainEstimatorParams(cutoff_hz=[1000.0, 1000.0], fresh_feet_only=fresh,
                                        per_axis_bands=per_axis)
        a_old, a_new = _Alpha(old), _Alpha(new)
        for cop, expected in ((lateral, (a_old[0], a_new[1])), (heel, (a_new[0], a_old[1])),
                              (corner, a_old)):
            block = TerrainEstimator(params, WALK_PERIOD_S)
            context = block.CreateDefaultContext()
            _Step(block, context, (old, old), (80.0, 80.0), (centre, centre))
            for _ in range(3):  # both soles on the new slope, their COPs at ``cop``
                raw = _Step(block, context, (new, new), (80.0, 80.0), (cop, cop))
            np.testing.assert_allclose(raw, expected if per_axis else a_old, atol=1e-12)


def test_per_axis_bands_combine_each_axis_over_its_own_fresh_feet():
    """Eq. 19 per axis with fresh_feet_only: a foot that landed on its lateral edge counts in the
    pitch as soon as X∩F holds, and in the roll only once Y∩F has held since it landed.
    """
    params = TerrainEstimatorParams(cutoff_hz=[1000.0, 1000.0], fresh_feet_only=True,
                                    per_axis_bands=True)
    block = TerrainEstimator(params, WALK_PERIOD_S)
    context = block.CreateDefaultContext()
    old, new = (0.02, 0.05), (0.06, 0.11)
    _Step(block, context, (old, old), (80.0, 80.0), ((0.0, 0.0), (0.0, 0.0)))
    for _ in range(3):  # the right foot lifts; the left, flat, on the new slope
        _Step(block, context, (new, old), (150.0, 0.0), ((0.0, 0.0), (0.0, 0.0)))
    # The right foot lands on the new slope on its lateral edge: fresh in pitch only.
    raw = _Step(block, context, (new, (0.08, 0.2)), (100.0, 50.0), ((0.0, 0.0), (0.0, 0.05)))
    a_new, a_land = _Alpha(new), _Alpha((0.08, 0.2))
    np.testing.assert_allclose(raw, [a_new[0], 0.5 * (a_new[1] + a_land[1])], atol=1e-12)
    names = block.state_names()
    assert names[-4:] == ("fresh_l_x", "fresh_l_y", "fresh_r_x", "fresh_r_y")
    flags = context.get_discrete_state_vector().CopyToVector()[len(names) - 4:]
    np.testing.assert_array_equal(flags, [1.0, 1.0, 0.0, 1.0])
    # Flat: it counts in both.
    raw = _Step(block, context, (new, new), (80.0, 80.0), ((0.0, 0.0), (0.0, 0.0)))
    np.testing.assert_allclose(raw, a_new, atol=1e-12)
    # foot_valid stays the paper's X∩Y∩F per foot.
    _Step(block, context, (new, new), (80.0, 80.0), ((0.0, 0.05), (0.0, 0.0)))
    block.GetInputPort("cop_l").FixValue(context, np.array([0.0, 0.05]))
    np.testing.assert_array_equal(block.GetOutputPort("foot_valid").Eval(context), [0.0, 1.0])


def test_per_axis_bands_refuse_a_bounded_hold_and_a_non_bool():
    with pytest.raises(ValueError, match="per_axis_bands = true with edge_hold_max_s"):
        TerrainEstimatorParams(per_axis_bands=True, edge_hold_max_s=0.1)
    with pytest.raises(ValueError, match="per_axis_bands"):
        TerrainEstimatorParams(per_axis_bands=1)


def _AssertAutoDiffMatches(params, inputs):
    """The float estimator and its AutoDiffXd conversion give the same state, tick by tick,
    over ``inputs`` (a sequence of {port name: value}); returns the last state (float).
    """
    block = TerrainEstimator(params, WALK_PERIOD_S)
    context = block.CreateDefaultContext()
    ad = block.ToAutoDiffXd()
    ad_context = ad.CreateDefaultContext()
    for u in inputs:
        for sys, ctx in ((block, context), (ad, ad_context)):
            for name, value in u.items():
                if sys.HasInputPort(name):  # the paper's estimator has no sole-position ports
                    sys.GetInputPort(name).FixValue(ctx, np.asarray(value, dtype=float))
        z = block.EvalUniquePeriodicDiscreteUpdate(context).get_vector().CopyToVector()
        z_ad = [v.value() for v in ad.EvalUniquePeriodicDiscreteUpdate(ad_context).get_vector()
                .CopyToVector()]
        np.testing.assert_allclose(z, z_ad, rtol=0, atol=1e-15)
        context.SetDiscreteState(z)
        ad_context.SetDiscreteState(np.array([AutoDiffXd(v) for v in z]))
    return z


def test_per_axis_estimator_converts_to_autodiff_with_identical_values():
    inputs = []
    for k in range(8):
        cops = [(0.0, -0.05) if k % 3 else (0.0, 0.0), (-0.05, 0.0) if k > 4 else (0.0, 0.0)]
        inputs.append({"imu_rpy": [0.01, -0.02, 0.0],
                       "foot_orientation_l": _Tilted(0.02 * k, 0.1 * k),
                       "foot_orientation_r": _Tilted(-0.01 * k, 0.05 * k),
                       "cop_l": cops[0], "cop_r": cops[1], "force_z_l": [80.0],
                       "force_z_r": [80.0 if k != 3 else 0.0]})
    _AssertAutoDiffMatches(TerrainEstimatorParams(fresh_feet_only=True, per_axis_bands=True),
                           inputs)


# ---------------------------------------------------------------------------------------------
# The double-support roll probe (double_support_roll_probe, ours): a held foot's roll from the
# line through both COPs, which lie in the plate.

def _PlateScene(plate_roll_rad, plate_pitch_rad, imu_rpy, edge_tilt_rad=(0.08, 0.06),
                cops=((0.02, -0.05), (-0.005, -0.05)), stagger_m=0.0):
    """Inputs of both feet standing on a plate R_P = R_y(pitch)·R_x(roll) under a waist tilted by
    ``imu_rpy`` (yaw-free): each sole turned about its own x axis by ``edge_tilt_rad`` so it rests
    on the edge through its COP ``cops`` (sole frame, m), the right foot ``stagger_m`` ahead. By
    default the COPs are 2.5 cm apart along x, so the held pitch enters the probe's roll.
    Returns (inputs by port name, the plate's α of eq. 16 [about x, about y]).
    """
    R_P = RollPitchYaw(0.0, plate_pitch_rad, 0.0).ToRotationMatrix().multiply(
        RollPitchYaw(plate_roll_rad, 0.0, 0.0).ToRotationMatrix())
    R_WaW = RollPitchYaw(*imu_rpy).ToRotationMatrix()  # waist in the (yaw-free) world
    p_WWa = np.array([0.01, 0.0, 0.45])
    u = {"imu_rpy": list(imu_rpy), "force_z_l": [60.0], "force_z_r": [90.0]}
    for side, y_m, x_m, tilt, cop in (("l", 0.0726, 0.0, edge_tilt_rad[0], cops[0]),
                                      ("r", -0.0726, stagger_m, edge_tilt_rad[1], cops[1])):
        R_S = R_P.multiply(RollPitchYaw(tilt, 0.0, 0.0).ToRotationMatrix())
        # The COP (a point of the sole plane) touches the plate at a point of the plate.
        on_plate = R_P.multiply(np.array([x_m + cop[0], y_m + cop[1], 0.0]))
        origin = on_plate - R_S.multiply(np.array([cop[0], cop[1], 0.0]))
        q = R_WaW.inverse().multiply(R_S).ToQuaternion()
        u[f"foot_orientation_{side}"] = [q.w(), q.x(), q.y(), q.z()]
        u[f"sole_position_{side}"] = list(R_WaW.inverse().multiply(origin - p_WWa))
        u[f"cop_{side}"] = list(cop)
    n = R_P.matrix()[:, 2]
    return u, np.array([math.atan2(-n[1], n[2]), math.atan2(n[0], n[2])])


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
        params = TerrainEstimatorParams(cutoff_hz=[1000.0, 1000.0], fresh_feet_only=fresh,
                                        double_support_roll_probe=probe)
        block = TerrainEstimator(params, WALK_PERIOD_S)
        context = block.CreateDefaultContext()
        flat, alpha_old = _PlateScene(0.05, pitch, imu_rpy, edge_tilt_rad=(0.0, 0.0),
                                      cops=((0.0, 0.0), (0.0, 0.0)))
        np.testing.assert_allclose(_Probe(block, context, flat), alpha_old, atol=1e-12)
        edges, alpha_new = _PlateScene(0.21, pitch, imu_rpy)
        raw = _Probe(block, context, edges)
        np.testing.assert_allclose(block.GetOutputPort("foot_valid").Eval(context), [0.0, 0.0])
        np.testing.assert_allclose(alpha_new[1], alpha_old[1], atol=1e-15)  # R_y·R_x: same α_y
        np.testing.assert_allclose(raw, alpha_new if probe else alpha_old, atol=1e-12)
        state = context.get_discrete_state_vector().CopyToVector()
        # Each held foot's α_t about x took the line's roll; about y it held.
        np.testing.assert_allclose(state[[0, 2]], [raw[0]] * 2 if probe else
                                   [alpha_old[0]] * 2, atol=1e-12)


@pytest.mark.parametrize("fresh", [False, True])
def test_double_support_roll_probe_with_per_axis_bands_uses_this_ticks_pitch(fresh):
    """With per-axis bands, soles on their lateral edges refresh the pitch (X∩F) and the probe
    then gives the roll at that pitch: the plate, both axes, though it rolled and pitched; with
    per-axis bands alone the roll holds.
    """
    imu = (0.03, -0.04, 0.0)
    for probe in (False, True):
        params = TerrainEstimatorParams(cutoff_hz=[1000.0, 1000.0], fresh_feet_only=fresh,
                                        per_axis_bands=True, double_support_roll_probe=probe)
        block = TerrainEstimator(params, WALK_PERIOD_S)
        context = block.CreateDefaultContext()
        flat, alpha_old = _PlateScene(0.05, 0.09, imu, edge_tilt_rad=(0.0, 0.0),
                                      cops=((0.0, 0.0), (0.0, 0.0)))
        _Probe(block, context, flat)
        # COPs 1.5 cm apart along the soles: on this plate their line's slant is ~0.14 < 0.2.
        edges, alpha_new = _PlateScene(0.21, 0.16, imu, cops=((0.01, -0.05), (-0.005, -0.05)))
        raw = _Probe(block, context, edges)
        np.testing.assert_allclose(raw, alpha_new if probe else [alpha_old[0], alpha_new[1]],
                                   atol=1e-12)


def test_double_support_roll_probe_leaves_a_valid_foot_and_single_support_alone():
    """A foot that passes eq. 18 keeps its own α_f; in single support, with the COPs nearer than
    _LINE_MIN_DY_M across the feet, with their line slanted along x, or with a sole position
    that is not finite, the probe does not act and eq. 17 holds.
    """
    params = TerrainEstimatorParams(cutoff_hz=[1000.0, 1000.0], double_support_roll_probe=True)
    block = TerrainEstimator(params, WALK_PERIOD_S)
    context = block.CreateDefaultContext()
    flat, alpha_old = _PlateScene(0.05, 0.09, (0.0, 0.0, 0.0), edge_tilt_rad=(0.0, 0.0),
                                  cops=((0.0, 0.0), (0.0, 0.0)))
    _Probe(block, context, flat)
    # The left sole flat and centred on the rolled plate, the right on its edge.
    mixed, alpha_new = _PlateScene(0.2, 0.09, (0.0, 0.0, 0.0), edge_tilt_rad=(0.0, 0.1),
                                   cops=((0.0, 0.0), (0.0, -0.05)))
    raw = _Probe(block, context, mixed)
    np.testing.assert_allclose(block.GetOutputPort("foot_valid").Eval(context), [1.0, 0.0])
    np.testing.assert_allclose(raw, alpha_new, atol=1e-12)  # both: the plate's
    # Single support on an edge: held (the right foot unloaded).
    edges, _ = _PlateScene(0.3, 0.09, (0.0, 0.0, 0.0))
    edges["force_z_r"] = [0.0]
    np.testing.assert_allclose(_Probe(block, context, edges), alpha_new, atol=1e-12)
    # The COPs only 4.5 cm apart across the feet (both on their inner edges): held.
    inner, _ = _PlateScene(0.3, 0.09, (0.0, 0.0, 0.0), edge_tilt_rad=(0.08, -0.08),
                           cops=((0.0, -0.05), (0.0, 0.05)), stagger_m=0.0)
    np.testing.assert_allclose(_Probe(block, context, inner), alpha_new, atol=1e-12)
    # A heel-to-toe COP line (|Δx|/Δy ≈ 1.3 > _LINE_MAX_SLANT): the held pitch would enter the
    # roll with the line's slant, so the probe does not act.
    slant, _ = _PlateScene(0.3, 0.09, (0.0, 0.0, 0.0), cops=((-0.06, -0.05), (0.13, -0.05)))
    np.testing.assert_allclose(_Probe(block, context, slant), alpha_new, atol=1e-12)
    # A sole position that is not finite (an encoder lost): held, and the outputs stay finite.
    lost, _ = _PlateScene(0.3, 0.09, (0.0, 0.0, 0.0))
    lost["sole_position_r"] = [math.nan, 0.0, 0.0]
    np.testing.assert_allclose(_Probe(block, context, lost), alpha_new, atol=1e-12)
    assert np.all(np.isfinite(block.GetOutputPort("equilibrium").Eval(context)))


def test_double_support_roll_probe_ports_and_validation():
    """The sole-position ports exist only with the probe; the probe refuses a bounded hold and
    a non-bool.
    """
    paper = TerrainEstimator(TerrainEstimatorParams(), WALK_PERIOD_S)
    assert not paper.HasInputPort("sole_position_l")
    probe = TerrainEstimator(TerrainEstimatorParams(double_support_roll_probe=True), WALK_PERIOD_S)
    for side in "lr":
        assert probe.GetInputPort(f"sole_position_{side}").size() == 3
    with pytest.raises(ValueError, match="double_support_roll_probe = true with edge_hold"):
        TerrainEstimatorParams(double_support_roll_probe=True, edge_hold_max_s=0.2)
    with pytest.raises(ValueError, match="double_support_roll_probe"):
        TerrainEstimatorParams(double_support_roll_probe="yes")


def test_double_support_roll_probe_converts_to_autodiff_with_identical_values():
    """Flat ticks and ticks on both lateral edges (where the probe acts: the paper's estimator
    ends elsewhere) give the same values in float and AutoDiffXd.
    """
    inputs = [_PlateScene(0.03 * k, 0.02 * k, (0.02, -0.01, 0.0))[0] if k % 3 else
              _PlateScene(0.03 * k, 0.02 * k, (0.02, -0.01, 0.0), edge_tilt_rad=(0.0, 0.0),
                          cops=((0.0, 0.0), (0.0, 0.0)))[0] for k in range(6)]
    z = _AssertAutoDiffMatches(TerrainEstimatorParams(fresh_feet_only=True,
                                                      double_support_roll_probe=True), inputs)
    z_paper = _AssertAutoDiffMatches(TerrainEstimatorParams(fresh_feet_only=True), inputs)
    assert abs(z[4] - z_paper[4]) > 1e-3  # α̂ about x
    _AssertAutoDiffMatches(TerrainEstimatorParams(fresh_feet_only=True, per_axis_bands=True,
                                                  double_support_roll_probe=True), inputs)


# ---------------------------------------------------------------------------------------------
# The double-support edge pitch (double_support_edge_pitch, ours): where the roll probe acts, a
# held foot on a lateral edge (its COP within X) refreshes its pitch from its own α_f.

@pytest.mark.parametrize("fresh", [False, True])
def test_double_support_edge_pitch_refreshes_the_pitch_from_soles_on_a_lateral_edge(fresh):
    """The plate rolls and pitches further while both soles rest on a lateral edge: with the
    option α̂ about y is the plate's new pitch exactly (a sole turned about its own x axis keeps
    the plate's pitch), without it the pitch holds; the roll is the probe's either way (read at
    the held pitch); with the COPs at the heel (outside X) the pitch holds with the option too.
    """
    imu = (0.03, -0.04, 0.0)
    flat, alpha_old = _PlateScene(0.05, 0.09, imu, edge_tilt_rad=(0.0, 0.0),
                                  cops=((0.0, 0.0), (0.0, 0.0)))
    results = {}
    for edge_pitch in (False, True):
        # COPs 1.5 cm / 0.5 cm apart along the soles: the line's slant stays below 0.2.
        for cops in (((0.01, -0.05), (-0.005, -0.05)), ((-0.05, -0.05), (-0.045, -0.05))):
            params = TerrainEstimatorParams(cutoff_hz=[1000.0, 1000.0], fresh_feet_only=fresh,
                                            double_support_roll_probe=True,
                                            double_support_edge_pitch=edge_pitch)
            block = TerrainEstimator(params, WALK_PERIOD_S)
            context = block.CreateDefaultContext()
            _Probe(block, context, flat)
            edges, alpha_new = _PlateScene(0.21, 0.16, imu, cops=cops)
            raw = _Probe(block, context, edges)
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
    """It needs the roll probe and refuses per-axis bands and a non-bool; its AutoDiffXd
    conversion gives the same values, and on edge ticks it differs from the probe alone.
    """
    with pytest.raises(ValueError, match="double_support_edge_pitch = true needs"):
        TerrainEstimatorParams(double_support_edge_pitch=True)
    with pytest.raises(ValueError, match="double_support_edge_pitch = true needs"):
        TerrainEstimatorParams(double_support_roll_probe=True, per_axis_bands=True,
                               double_support_edge_pitch=True)
    with pytest.raises(ValueError, match="double_support_edge_pitch"):
        TerrainEstimatorParams(double_support_roll_probe=True, double_support_edge_pitch=1)
    inputs = [_PlateScene(0.03 * k, 0.02 * k, (0.02, -0.01, 0.0))[0] if k % 3 else
              _PlateScene(0.03 * k, 0.02 * k, (0.02, -0.01, 0.0), edge_tilt_rad=(0.0, 0.0),
                          cops=((0.0, 0.0), (0.0, 0.0)))[0] for k in range(6)]
    z = _AssertAutoDiffMatches(TerrainEstimatorParams(
        fresh_feet_only=True, double_support_roll_probe=True, double_support_edge_pitch=True),
        inputs)
    z_probe = _AssertAutoDiffMatches(TerrainEstimatorParams(
        fresh_feet_only=True, double_support_roll_probe=True), inputs)
    assert abs(z[5] - z_probe[5]) > 1e-3  # α̂ about y


# ---------------------------------------------------------------------------------------------
# The tracking filter (filter_type "tracking", ours): a second-order filter on α̂ with the
# first-order filter's −3 dB bandwidth and no lag on a ramp.

def _FilterResponse(params, alpha_hat_of_t, duration_s):
    """α̂^filter about y over time for a raw α̂ about y given by ``alpha_hat_of_t`` (both feet
    flat and centred on a plate pitched by it, level IMU); returns (t, filtered, raw).
    """
    block = TerrainEstimator(params, WALK_PERIOD_S)
    context = block.CreateDefaultContext()
    ts, out, raw = [], [], []
    for k in range(int(round(duration_s / WALK_PERIOD_S))):
        t = k * WALK_PERIOD_S
        pitch = alpha_hat_of_t(t)
        r = _Step(block, context, ((0.0, pitch), (0.0, pitch)), (80.0, 80.0),
                  ((0.0, 0.0), (0.0, 0.0)))
        ts.append(t)
        raw.append(r[1])
        out.append(context.get_discrete_state_vector().CopyToVector()[_FILTERED_Y])
    return np.array(ts), np.array(out), np.array(raw)


_FILTERED_Y = 7  # α̂^filter about y in the state (state_names()[7])


def test_tracking_filter_follows_a_ramp_without_lag_and_overshoots_a_step_by_13_percent():
    """A ramp of 0.3 rad/s: the first-order filter settles 1/(2π f_c) behind (its lag), the
    tracking filter on the ramp itself; a step of 0.05 rad: the first-order filter does not
    overshoot, the tracking filter peaks 13.5 % above (critically damped, with the zero of
    its proportional path) and settles; a sinusoid at the cut-off passes both at 1/√2 of its
    amplitude.
    """
    f_c = 5.0
    first = TerrainEstimatorParams(cutoff_hz=[f_c, f_c])
    tracking = TerrainEstimatorParams(cutoff_hz=[f_c, f_c], filter_type="tracking")
    assert TerrainEstimator(tracking, WALK_PERIOD_S).state_names()[_FILTERED_Y] == \
        "alpha_hat_filtered_y"
    assert TerrainEstimator(tracking, WALK_PERIOD_S).state_names()[-2:] == (
        "alpha_hat_rate_x", "alpha_hat_rate_y")
    rate = 0.3
    for params, lag_s in ((first, 1.0 / (2.0 * math.pi * f_c)), (tracking, 0.0)):
        t, y, raw = _FilterResponse(params, lambda t: rate * t, 1.5)
        np.testing.assert_allclose(raw, rate * t, atol=1e-9)  # eq. 19: the plate itself
        assert (raw[-1] - y[-1]) / rate == pytest.approx(lag_s, abs=2e-3)
    step = 0.05
    _, y1, _ = _FilterResponse(first, lambda t: step, 1.0)
    _, y2, _ = _FilterResponse(tracking, lambda t: step, 1.0)
    assert y1.max() <= step + 1e-12
    assert y2.max() / step - 1.0 == pytest.approx(0.135, abs=0.01)
    assert y2[-1] == pytest.approx(step, rel=1e-3)
    for params in (first, tracking):  # the same −3 dB point
        t, y, _ = _FilterResponse(params, lambda t: 0.05 * math.sin(2 * math.pi * f_c * t), 2.0)
        late = t > 1.0
        assert np.max(np.abs(y[late])) / 0.05 == pytest.approx(1 / math.sqrt(2), abs=0.02)


def test_tracking_filter_validation_and_autodiff():
    with pytest.raises(ValueError, match="filter_type = 'second'"):
        TerrainEstimatorParams(filter_type="second")
    inputs = [_PlateScene(0.03 * k, 0.02 * k, (0.02, -0.01, 0.0))[0] for k in range(6)]
    z = _AssertAutoDiffMatches(TerrainEstimatorParams(
        fresh_feet_only=True, double_support_roll_probe=True, double_support_edge_pitch=True,
        filter_type="tracking"), inputs)
    assert len(z) == 8 + 2 + 2 and z[-2] != 0.0  # the rates last (about x: the probe's roll)
