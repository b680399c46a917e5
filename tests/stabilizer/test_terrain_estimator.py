"""Tests of the terrain inclination estimator against the paper's eqs. (14)-(20)."""

import dataclasses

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
    """The params dataclass has only the paper's fields, in order, each with a default."""
    fields = [f.name for f in dataclasses.fields(TerrainEstimatorParams)]
    assert fields == ["cop_x_range_m", "cop_y_range_m", "force_z_min_N", "cutoff_hz",
                      "use_contact_logic", "adapt_equilibrium"]
    assert all(f.default is not dataclasses.MISSING or f.default_factory is not dataclasses.MISSING
               for f in dataclasses.fields(TerrainEstimatorParams))
