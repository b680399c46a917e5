"""COMTEST stimuli and indicators (``coman_drake._internal.comtest``) against known answers.

The steps cited are those of ``comtest_facts.md``. The published sample trial is
``ANALYSIS/OCTAVE/test_data/input/PRTS_Sample_np_PF_110208_a1_1_c_z.csv`` of
VittorioFreiburg/COMTEST (commit 16f4914; a human, 1° p-p PRTS, 6,370 rows at 100 Hz, no header,
time from 0.01 s); ``data/comtest_prts_sample.csv`` holds its sway column truncated to 6 decimals
under a header, with time re-based to start at 0. Its published outputs are
``test_data/output/pi_prts_frf.yaml`` (commit 541da31: the 11 complex FRF values) and
``test_data/output/prts/pi_prts_sway.yaml`` (commit 3ce2c35: score 4.49261).
"""

import math
from pathlib import Path

import numpy as np
import pytest

from coman_drake._internal import comtest as ct

DATA = Path(__file__).resolve().parent / "data"
PUBLISHED_FRF = np.array([
    -0.228463 - 0.186659j, -0.639968 - 0.128702j, -0.137114 + 0.0326794j, -0.317624 - 0.32763j,
    -0.0708891 + 0.129711j, 0.0324538 + 0.505081j, -0.030153 + 0.252916j, 0.141727 + 0.00613862j,
    -0.0214691 - 0.0734285j, -0.137371 + 0.158373j, 0.038127 - 0.068603j])
PUBLISHED_SCORE = 4.49261


def _Delay(u, samples):
    """The signal u delayed by ``samples`` (zeros shifted in), same length."""
    return np.concatenate((np.zeros(samples), u[:u.size - samples]))


def _Plate(amplitude_pp_deg=1.0):
    """(command, platform motion): the motion is the command 4 samples late (analysis step 2)."""
    x = ct.PrtsStimulus(amplitude_pp_deg)
    return x, _Delay(x, ct.PLATFORM_DELAY_SAMPLES)


def _DirectGxx(x):
    """Gxx per odd harmonic by the explicit sum of analysis step 3 (no FFT), cycles 2..3 averaged."""
    length, n_per = 2000, 1997
    j = np.arange(length)
    harmonics = np.arange(1, 50, 2)
    kernel = np.cos(2 * np.pi * np.outer(harmonics, j) / length) - 1j * np.sin(
        2 * np.pi * np.outer(harmonics, j) / length)
    total = np.zeros(harmonics.size)
    for k in (2, 3):
        start = 200 + (k - 1) * n_per - 1 - 4
        total += np.abs((2.0 / length) * kernel @ x[start:start + length]) ** 2
    return total / 2


def _BinAverage(weights, values):
    return np.array([np.sum(weights[lo - 1:hi] * values[lo - 1:hi]) / np.sum(weights[lo - 1:hi])
                     for lo, hi in ct.PRTS_BINS])


# --- PRTS stimulus ------------------------------------------------------------------------------

def test_ternary_sequence_is_a_maximal_length_sequence():
    """80 states of −1/0/1 (27 each of ±1, 26 zeros) with no shorter period than 80."""
    seq = ct.TernarySequence()
    assert seq.shape == (80,)
    assert set(np.unique(seq)) == {-1, 0, 1}
    assert [(seq == v).sum() for v in (-1, 0, 1)] == [27, 26, 27]
    for period in (1, 2, 4, 5, 8, 10, 16, 20, 40):
        assert not np.array_equal(seq, np.roll(seq, period))


def test_prts_cycle_and_trial_shape():
    """Each state lasts 25 samples; cycle 2,000 samples from 0; trial 197 + 3·2,000 + 192 = 6,389."""
    cycle = ct.PrtsCycle()
    assert cycle.shape == (2000,) and cycle[0] == 0.0
    velocity = np.diff(np.concatenate((cycle, [cycle[0]])))  # periodic: the cycle returns to 0
    velocity = np.roll(velocity, 912) * 112.0  # undo the rotation to sample 913 and the 1/112 scale
    assert np.allclose(velocity, np.repeat(ct.TernarySequence(), 25), atol=1e-12)
    trial = ct.PrtsStimulus(1.0)
    assert trial.size == ct.PRTS_TRIAL_SAMPLES == 6389
    assert np.all(trial[:197] == 0.0) and np.all(trial[-192:] == 0.0)
    assert np.array_equal(trial[197:2197], trial[2197:4197])
    assert ct.PrtsSegments() == {"lead": (0, 197), "cycles": (197, 6197), "tail": (6197, 6389)}


@pytest.mark.parametrize("amplitude_pp_deg", [0.5, 1.0, 16.0])
def test_prts_extremes(amplitude_pp_deg):
    """Max +0.5·A, min −0.5045·A (the cycle's min is −113/112 of its max)."""
    trial = ct.PrtsStimulus(amplitude_pp_deg)
    assert trial.max() == pytest.approx(0.5 * amplitude_pp_deg, abs=1e-12)
    assert round(trial.min() / amplitude_pp_deg, 4) == -0.5045
    assert ct.PrtsCycle().min() == pytest.approx(-113 / 112, abs=1e-12)


def test_exclusive_sum_not_inclusive():
    """The facts' check: an inclusive running sum gives min −0.991, the exclusive one −1.009."""
    velocity = np.repeat(ct.TernarySequence(), 25)
    inclusive = np.roll(np.cumsum(velocity).astype(float), -912)
    inclusive = (inclusive - inclusive[0]) / (inclusive - inclusive[0]).max()
    assert round(inclusive.min(), 3) == -0.991
    assert round(ct.PrtsCycle().min(), 3) == -1.009


def test_prts_matches_published_platform_file():
    """Spot values of PLATFORM/TablePhyPos_CPPComtest/prtsShort_1.csv (COMTEST), to its 5 decimals."""
    published = {197: 0.0, 198: -0.00446, 210: -0.05804, 286: -0.06250, 361: -0.16518, 385: -0.05804,
                 436: -0.17411, 510: -0.50446, 535: -0.39286}
    trial = ct.PrtsStimulus(1.0)
    for index, value in published.items():
        assert round(trial[index], 5) == value, index


# --- PRTS analysis ------------------------------------------------------------------------------

def test_plate_motion_scores_gain_one_phase_zero():
    """A body that moves with the plate (the command 4 samples late): gain 1, phase 0, coherence 1."""
    x, plate = _Plate()
    score = ct.ScorePrts(x, plate)
    assert score.cycles == 3
    assert score.frequencies_hz == pytest.approx([0.05, 0.15, 0.30, 0.40, 0.55, 0.70, 0.90, 1.10, 1.35,
                                                  1.75, 2.20], abs=1e-12)
    assert np.allclose(score.gain, 1.0, atol=1e-12)
    assert np.allclose(score.phase_deg, 0.0, atol=1e-9)
    assert np.allclose(score.coherence, 1.0, atol=1e-12)
    assert np.allclose(score.gain_bound, 0.0, atol=1e-6)  # sqrt of (1 − coh) ~ 1e-16
    assert np.allclose(score.phase_bound_deg, 0.0, atol=1e-4)
    assert np.allclose(score.frf_real + 1j * score.frf_imag, score.frf)


def test_undelayed_command_leads_by_platform_delay():
    """Scoring the command itself as the response leads by 360°·f·0.04 s (+19° at 1.35 Hz)."""
    x, _ = _Plate()
    score = ct.ScorePrts(x, x)
    assert score.phase_deg[8] == pytest.approx(19.44, abs=0.7)  # bin averaging, see the delay test


def test_pure_delay_phase():
    """A further delay of d samples: each harmonic is rotated by −2πnd/L exactly (a circular shift of
    the periodic PRTS), so the bin FRF is the Gxx-weighted mean of those phasors; for d = 2 its phase
    is within 0.5° of −360·f·d/100 (the phasors of a bin span at most 0.5 Hz·0.02 s·360° = 3.6°).
    """
    x, plate = _Plate()
    d = 2
    score = ct.ScorePrts(x, _Delay(plate, d))
    f_harm = np.arange(1, 50, 2) * 0.05
    expected = _BinAverage(_DirectGxx(x), np.exp(-2j * np.pi * f_harm * d / 100))
    assert np.allclose(score.frf, expected, atol=1e-9)
    assert np.allclose(score.phase_deg, -360 * score.frequencies_hz * d / 100, atol=0.5)
    assert not np.allclose(score.phase_deg, 0.0, atol=0.5)


def test_long_delay_phase_is_unwrapped():
    """A 0.3 s delay lags 231° at 2.2 Hz: the phase is unwrapped from the first bin on, not folded to
    +129°; within 7° of −360·f·0.3 (the phasors of the last bin span 0.5 Hz·0.3 s·360° = 54°).
    """
    x, plate = _Plate()
    score = ct.ScorePrts(x, _Delay(plate, 30))
    assert score.phase_deg[-1] < -180.0
    assert np.allclose(score.phase_deg, -360 * score.frequencies_hz * 0.3, atol=7.0)
    assert np.allclose(np.exp(1j * np.radians(score.phase_deg)), score.frf / score.gain, atol=1e-12)


def test_random_response_has_low_coherence():
    """An independent random response: median bin coherence < 0.3 (~1/(2·harmonics·cycles) expected)."""
    x, _ = _Plate()
    response = np.random.default_rng(0).standard_normal(x.size)
    score = ct.ScorePrts(x, response)
    assert np.median(score.coherence) < 0.3
    assert np.all((score.coherence >= 0) & (score.coherence <= 1))
    undefined = score.gain_bound > score.gain
    assert undefined.any() and np.array_equal(np.isnan(score.phase_bound_deg), undefined)
    ok = ~undefined
    assert np.allclose(np.sin(np.radians(score.phase_bound_deg[ok])), (score.gain_bound / score.gain)[ok])


def test_gain_bound_first_bin_by_hand():
    """Bin 1: dof = 2·K = 6, F(2, 4) = 6.944 (table), half-width sqrt(2(1 − coh)·F/4·Gyy/Gxx)."""
    x, _ = _Plate()
    response = np.random.default_rng(1).standard_normal(x.size)
    _, gxx, gyy, gxy, cycles = ct.PrtsSpectra(x, response)
    coh = abs(gxy[0]) ** 2 / (gxx[0] * gyy[0])
    expected = math.sqrt(2 * (1 - coh) * 6.944272 / 4 * gyy[0] / gxx[0])
    assert cycles == 3
    assert ct.ScorePrts(x, response).gain_bound[0] == pytest.approx(expected, rel=1e-6)


def test_first_order_lag():
    """A first-order lag y' = (u − y)/τ, τ = 0.2 s, discretised exactly for the piecewise-linear plate.

    Per harmonic Gxy/Gxx matches 1/(1 + i·2πfτ) to 2e-3: the sampled response of a continuous system
    to a linearly interpolated input differs from H(f) by about |H|·(2πf·h)²/12 (the interpolation
    kernel; 6e-4 at 2.45 Hz). The bins are Gxx-weighted means over harmonics up to 0.25 Hz apart, so
    against H at the bin frequency the gain is within 4 % and the phase within 3°, and the coherence
    is that of a varying H in a bin, |Σ Gxx·H|² / (Σ Gxx · Σ Gxx·|H|²) (0.99, not 1).
    """
    x, plate = _Plate()
    tau, h = 0.2, 0.01
    a = math.exp(-h / tau)
    b1 = 1 - tau * (1 - a) / h
    b0 = (1 - a) - b1
    y = np.zeros_like(plate)
    for k in range(y.size - 1):
        y[k + 1] = a * y[k] + b0 * plate[k] + b1 * plate[k + 1]
    f_harm, gxx, _, gxy, _ = ct.PrtsSpectra(x, y)
    h_harm = 1 / (1 + 2j * np.pi * f_harm * tau)
    assert np.max(np.abs(gxy / gxx - h_harm)) < 2e-3
    score = ct.ScorePrts(x, y)
    assert np.max(np.abs(score.frf - _BinAverage(_DirectGxx(x), h_harm))) < 2e-3
    h_bin = 1 / (1 + 2j * np.pi * score.frequencies_hz * tau)
    assert np.allclose(score.gain, np.abs(h_bin), rtol=0.04)
    assert np.allclose(score.phase_deg, np.degrees(np.angle(h_bin)), atol=3.0)
    gxx_direct = _DirectGxx(x)
    coh = np.abs(_BinAverage(gxx_direct, h_harm)) ** 2 / _BinAverage(gxx_direct, np.abs(h_harm) ** 2)
    assert np.allclose(score.coherence, coh, atol=2e-3)
    assert np.all(score.coherence > 0.98) and score.coherence.min() < 0.995


def test_cycle_count_counts_whole_windows():
    """K = floor(length/N), less one where the last window would run past the data."""
    x, plate = _Plate()
    long_x = np.concatenate((x[:197], np.tile(x[197:2197], 4), np.zeros(200)))
    long_plate = _Delay(long_x, 4)
    assert ct.ScorePrts(long_x[:8000], long_plate[:8000]).cycles == 3  # window 4 needs 8,190 samples
    score = ct.ScorePrts(long_x[:8190], long_plate[:8190])
    assert score.cycles == 4 and np.allclose(score.gain, 1.0, atol=1e-12)
    assert ct.ScorePrts(x[:6193], plate[:6193]).cycles == 3


@pytest.mark.parametrize("stimulus, response, words", [
    (np.zeros(6192), np.zeros(6192), ["stimulus_deg", "6193"]),
    (np.zeros(6389), np.zeros(6388), ["equal lengths"]),
    (np.zeros(6389), np.full(6389, np.nan), ["response_deg", "finite"]),
    (np.zeros((6389, 2)), np.zeros(6389), ["stimulus_deg", "1-D"]),
    (np.zeros(6389), np.ones(6389), ["stimulus_deg", "no power"]),
])
def test_score_prts_bad_input(stimulus, response, words):
    """Too short, unequal, non-finite or not 1-D: a ValueError naming the argument and the need."""
    with pytest.raises(ValueError) as err:
        ct.ScorePrts(stimulus, response)
    for word in words:
        assert word in str(err.value)


def test_published_sample_trial():
    """The published human trial reproduces the published FRF (to its 6 digits) and score 4.49261."""
    time_s, sway_deg = ct.ReadTrialCsv(DATA / "comtest_prts_sample.csv")
    assert sway_deg.size == 6370 and time_s[-1] == pytest.approx(63.69)
    score = ct.ScorePrts(ct.PrtsStimulus(1.0)[:sway_deg.size], sway_deg)
    assert score.cycles == 3
    assert np.max(np.abs(score.frf - PUBLISHED_FRF)) < 1e-5  # input truncated to 1e-6 deg
    assert round(ct.HumanLikeness(score), 5) == PUBLISHED_SCORE
    assert np.all(np.abs(np.diff(score.phase_deg)) <= 180.0) and score.phase_deg.min() < -540.0


# --- F quantile and human likeness --------------------------------------------------------------

def test_f_quantile_closed_form():
    """95 % points of F(2, m): table values, and a Monte-Carlo CDF of (χ²₂/2)/(χ²ₘ/m)."""
    assert ct.F2Quantile(0.95, 10) == pytest.approx(4.103, abs=5e-4)
    assert ct.F2Quantile(0.95, 4) == pytest.approx(6.944, abs=5e-4)
    assert ct.F2Quantile(0.95, 12) == pytest.approx(3.885, abs=5e-4)
    rng = np.random.default_rng(2)
    for m in (4, 10, 34):
        samples = (rng.chisquare(2, 400_000) / 2) / (rng.chisquare(m, 400_000) / m)
        assert np.mean(samples <= ct.F2Quantile(0.95, m)) == pytest.approx(0.95, abs=2e-3)


def test_human_reference_loads():
    """The shipped reference: 11 bins, weights, a symmetric positive definite 22×22 Σ⁻¹."""
    ref = ct.LoadHumanReference()
    assert ref.mean_frf.shape == (11,) and ref.bin_weights.shape == (11,)
    assert ref.inverse_covariance.shape == (22, 22)
    assert np.allclose(ref.frequencies_hz, ct.ScorePrts(*_Plate()).frequencies_hz)
    assert np.linalg.eigvalsh(ref.inverse_covariance).min() > 0
    assert ref.label == "eyes-closed tilt data set, amplitude not stated"
    assert ref.mean_frf[0] == pytest.approx(2.88966411490562 + 1.2630849733159j)


def test_human_likeness_known_values():
    """The mean scores 0; perturbations give sqrt(dᵀ·S·Σ⁻¹·S·d) by hand from the JSON numbers."""
    ref = ct.LoadHumanReference()
    assert ct.HumanLikeness(ref.mean_frf) == pytest.approx(0.0, abs=1e-12)
    one = ref.mean_frf.copy()
    one[0] += 0.1  # Re H bin 1: w = 1, Σ⁻¹[0, 0] = 1.65555146433233
    assert ct.HumanLikeness(one, ref) == pytest.approx(0.1 * math.sqrt(1.65555146433233), rel=1e-12)
    two = ref.mean_frf.copy()
    two[0] += 0.1
    two[1] += 0.1  # Re H bins 1 and 2: w = 1, 0.331373521580086; Σ⁻¹[0, 1] = −0.074385952867493
    w1 = 0.331373521580086
    by_hand = 0.01 * (1.65555146433233 + 2 * w1 * -0.074385952867493 + w1 ** 2 * 0.637737900166818)
    assert ct.HumanLikeness(two, ref) == pytest.approx(math.sqrt(by_hand), rel=1e-12)
    with pytest.raises(ValueError, match="11 finite complex"):
        ct.HumanLikeness(np.zeros(10))


# --- raised cosine ------------------------------------------------------------------------------

SPEED_RC = math.pi / 2  # a 2 s rise


def test_raised_cosine_stimulus():
    """1 s at 0, a 201-sample rise 0 → A, 10 s at A, the mirrored fall, 10 s at 0."""
    stim = ct.RaisedCosineStimulus(3.0, SPEED_RC)
    seg = ct.RaisedCosineSegments(SPEED_RC)
    assert seg == {"pause": (0, 100), "rise": (100, 301), "hold": (301, 1301), "fall": (1301, 1502),
                   "rest": (1502, 2502)}
    assert stim.size == 2502 and stim.max() == pytest.approx(3.0)
    assert np.all(stim[:101] == 0.0) and np.all(stim[1502:] == 0.0)
    assert np.all(np.diff(stim[100:301]) > 0) and stim[300] == pytest.approx(3.0)
    assert np.all(stim[301:1301] == 3.0)
    assert np.allclose(stim[1301:1502], stim[100:301][::-1])


def test_raised_cosine_of_the_stimulus_itself():
    """Response = stimulus: delay 1 s (θ = 0), rise (π/2 + asin 0.8)/speed, settling at sin θ = 0.96."""
    stim = ct.RaisedCosineStimulus(2.0, SPEED_RC)
    res = ct.RaisedCosineIndicators(stim, stim, SPEED_RC)
    assert res.sign == 1.0 and res.note == ""
    assert res.final_value_deg == pytest.approx(2.0)
    assert res.delay_time_s == pytest.approx(1.0, abs=1e-3)
    assert res.rise_time_s == pytest.approx((math.pi / 2 + math.asin(0.8)) / SPEED_RC, abs=1e-3)
    settle = (math.pi / 2 + math.asin(0.96)) / SPEED_RC
    assert settle <= res.settling_time_s <= settle + 0.01
    assert res.peak_time_s == pytest.approx(2.0) and res.maximum_deg == pytest.approx(2.0)
    assert res.overshoot_pct == pytest.approx(0.0, abs=1e-9)
    assert res.minimum_after_peak_deg == pytest.approx(2.0)


def test_raised_cosine_overshoot_and_sign():
    """A 20 % Gaussian bump at t = 3 s: overshoot 20 %, peak at 3 s, settled after 3.46 s.

    The flipped response gives the same indicators with sign −1.
    """
    stim = ct.RaisedCosineStimulus(2.0, SPEED_RC)
    t = ct.TrialTime(stim.size) - 1.0  # from the rise's start
    response = stim + 0.4 * np.exp(-((t - 3.0) / 0.3) ** 2)
    res = ct.RaisedCosineIndicators(stim, response, SPEED_RC)
    assert res.overshoot_pct == pytest.approx(20.0, abs=1e-6)
    assert res.peak_time_s == pytest.approx(3.0) and res.maximum_deg == pytest.approx(2.4)
    assert res.settling_time_s == pytest.approx(3.46)  # 0.4·exp(−(0.45/0.3)²) > 2 % of 2 > at 0.46
    assert res.minimum_after_peak_deg == pytest.approx(2.0)
    flipped = ct.RaisedCosineIndicators(stim, -response, SPEED_RC)
    assert flipped.sign == -1.0
    assert flipped.overshoot_pct == pytest.approx(res.overshoot_pct)
    assert flipped.rise_time_s == pytest.approx(res.rise_time_s)


def test_raised_cosine_final_value_is_last_second_of_hold():
    """The final value is the mean over the hold's last second only (samples 1,201 … 1,300 here)."""
    stim = ct.RaisedCosineStimulus(2.0, SPEED_RC)
    response = stim.copy()
    response[1201:1301] = 2.2
    res = ct.RaisedCosineIndicators(stim, response, SPEED_RC)
    assert res.final_value_deg == pytest.approx(2.2)
    assert math.isnan(ct.RaisedCosineIndicators(stim, response + (np.arange(stim.size) == 1300),
                                                SPEED_RC).settling_time_s)  # still outside at the end


def test_raised_cosine_motionless_response():
    """A body that does not move: final value ~0, indicators NaN with a note (no division by 0)."""
    stim = ct.RaisedCosineStimulus(2.0, SPEED_RC)
    res = ct.RaisedCosineIndicators(stim, np.full(stim.size, 1e-6), SPEED_RC)
    assert math.isnan(res.overshoot_pct) and math.isnan(res.rise_time_s) and math.isnan(res.settling_time_s)
    assert "~0" in res.note


# --- sinusoid -----------------------------------------------------------------------------------

SPEED_SIN = 2 * math.pi * 0.25  # 15 cycles in 60 s: on a spectral bin


def test_sinusoid_stimulus():
    """1 s at 0, 60 s of (A/2)·sin, a quadratic fade to exactly 0: 6,200 samples."""
    stim = ct.SinusoidStimulus(2.0, SPEED_SIN)
    assert stim.size == 6200 and np.all(stim[:100] == 0.0) and stim[-1] == 0.0
    assert np.max(np.abs(stim)) == pytest.approx(1.0)
    assert stim[6100] == pytest.approx(stim[6099] * 0.99 ** 2)
    assert ct.SinusoidSegments()["sinusoid"] == (100, 6100)


def test_sinusoid_half_gain_and_delay():
    """Response = 0.5·stimulus delayed 5 samples: gains 0.5, phase −360·0.25·0.05 = −4.5°.

    The power ratio of the undelayed half is 0.25. The delayed window misses 5 of 6,000 samples,
    hence the 2e-3 tolerances.
    """
    stim = ct.SinusoidStimulus(2.0, SPEED_SIN)
    res = ct.SinusoidIndicators(stim, 0.5 * _Delay(stim, 5))
    assert res.frequency_hz == pytest.approx(0.25)
    assert res.gain == pytest.approx(0.5, rel=2e-3) and res.pp_gain == pytest.approx(0.5, rel=2e-3)
    assert res.phase_deg == pytest.approx(-4.5, abs=0.2)
    assert ct.SinusoidIndicators(stim, 0.5 * stim).power_ratio == pytest.approx(0.25, rel=1e-12)
    assert res.power_ratio == pytest.approx(0.25, rel=2e-3)


# --- CSV reader ---------------------------------------------------------------------------------

def _WriteCsv(path, rows, header="time_s,sway_deg"):
    lines = ([header] if header else []) + [",".join(str(v) for v in row) for row in rows]
    path.write_text("\n".join(lines) + "\n")
    return path


def test_read_trial_csv_round_trip(tmp_path):
    """A good file reads back exactly (time from 0 at 0.01 s, sway in deg)."""
    sway = ct.PrtsStimulus(1.0)
    path = _WriteCsv(tmp_path / "trial.csv", [(f"{k / 100:.2f}", repr(float(v))) for k, v in enumerate(sway)])
    time_s, sway_deg = ct.ReadTrialCsv(path)
    assert np.array_equal(sway_deg, sway)
    assert np.allclose(time_s, ct.TrialTime(sway.size), atol=1e-12)


@pytest.mark.parametrize("case, words", [
    ("short", ["6192 data rows", "6193"]),
    ("gap", ["gap between lines 101 and 102", "0.99 → 1.01"]),
    ("rate", ["not sampled at 100 Hz", "0.02"]),
    ("text", ["line 11", "not two numbers"]),
    ("nan", ["non-finite"]),
    ("header", ["no header"]),
    ("columns", ["two columns"]),
    ("start", ["start at 0"]),
])
def test_read_trial_csv_errors(tmp_path, case, words):
    """Each bad file raises a ValueError naming the file and the problem."""
    rows = [[f"{k / 100:.2f}", "0.1"] for k in range(6193)]
    header = "time_s,sway_deg"
    if case == "short":
        rows = rows[:6192]
    elif case == "gap":
        del rows[100]
    elif case == "rate":
        rows = [[f"{k / 50:.2f}", "0.1"] for k in range(6193)]
    elif case == "text":
        rows[9][1] = "abc"
    elif case == "nan":
        rows[5][1] = "nan"
    elif case == "header":
        header = None
    elif case == "columns":
        rows[3].append("1")
    elif case == "start":
        rows = [[f"{0.01 + k / 100:.2f}", "0.1"] for k in range(6193)]
    path = _WriteCsv(tmp_path / f"{case}.csv", rows, header)
    with pytest.raises(ValueError) as err:
        ct.ReadTrialCsv(path)
    message = str(err.value)
    assert str(path) in message
    for word in words:
        assert word in message


def test_read_trial_csv_min_rows_parameter(tmp_path):
    """The minimum row count is a parameter (a 62 s sinusoid trial needs fewer than PRTS)."""
    path = _WriteCsv(tmp_path / "short.csv", [[f"{k / 100:.2f}", "0.0"] for k in range(100)])
    time_s, _ = ct.ReadTrialCsv(path, min_rows=100)
    assert time_s.size == 100
