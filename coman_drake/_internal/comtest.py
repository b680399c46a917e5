"""The COMTEST benchmark (Eurobench, standing on a tilting support): stimuli and indicators.

Pure functions on numpy arrays (numpy and the standard library only), so the same code scores a
simulated, a hardware or a human trial. Every signal is sampled at ``SAMPLE_RATE_HZ`` (100 Hz)
and is an angle in degrees: the stimulus is the platform tilt, the response the body sway angle
(ankle-to-COM line from the gravity vertical, positive in the tilt's sense). The steps cited in
the comments (``# PRTS step 2``, ``# analysis step 6``) are those of ``comtest_facts.md``, which
restates the published indicator (VittorioFreiburg/COMTEST, ``ANALYSIS/OCTAVE/src``, commit
64875c8) and Peterka's method (J. Neurophysiol. 88:1097, 2002).

Segments are half-open sample index ranges ``(start, stop)`` (0-based) into a trial.
"""

import csv
import importlib.resources
import json
import math
from dataclasses import dataclass

import numpy as np

SAMPLE_RATE_HZ = 100
SAMPLE_PERIOD_S = 1.0 / SAMPLE_RATE_HZ

# --- PRTS stimulus (facts: "PRTS stimulus") -------------------------------------------------
PRTS_STATES = 80  # 3**4 - 1 states of the 4-stage mod-3 shift register
PRTS_SAMPLES_PER_STATE = 25  # 0.25 s per state at 100 Hz
PRTS_CYCLE_SAMPLES = PRTS_STATES * PRTS_SAMPLES_PER_STATE  # 2,000 samples, 20 s
PRTS_ROTATION_SAMPLE = 913  # the cycle starts at its sample 913 (1-based)
PRTS_LEAD_SAMPLES = 197  # zeros before the three cycles
PRTS_TRAIL_SAMPLES = 192  # zeros after them
PRTS_TRIAL_CYCLES = 3
PRTS_TRIAL_SAMPLES = PRTS_LEAD_SAMPLES + PRTS_TRIAL_CYCLES * PRTS_CYCLE_SAMPLES + PRTS_TRAIL_SAMPLES

# --- PRTS analysis (facts: "PRTS analysis") -------------------------------------------------
PRTS_PERIOD_SAMPLES = PRTS_CYCLE_SAMPLES - 3  # N = 1,997 (analysis step 2)
PRTS_WINDOW_OFFSET = 200  # window k starts at 1-based sample 200 + (k-1)·N
PRTS_WINDOW_SAMPLES = PRTS_PERIOD_SAMPLES + 3  # 2,000 samples per window
PLATFORM_DELAY_SAMPLES = 4  # the stimulus window is 4 samples (40 ms) earlier
PRTS_HARMONICS = 50  # harmonics n = 1..50 of the window (analysis step 3)
#: 1-based inclusive ranges over the 25 odd harmonics (analysis step 5).
PRTS_BINS = ((1, 1), (2, 2), (3, 4), (4, 5), (5, 7), (6, 9), (8, 11), (10, 13), (12, 16), (16, 20),
             (20, 25))
PRTS_DOF_FACTORS = (1, 1, 2, 2, 3, 4, 4, 4, 5, 5, 6)  # dof = 2·K·factor (analysis step 6)
PRTS_MIN_CYCLES = 3  # K ≥ 3: at least two cycles averaged, so coherence means something
PRTS_MIN_SAMPLES = PRTS_WINDOW_OFFSET + PRTS_MIN_CYCLES * PRTS_PERIOD_SAMPLES + 2  # 6,193

# --- Raised cosine and sinusoid (facts: "Raised cosine and sinusoid") ------------------------
PAUSE_SAMPLES = 100  # 1 s at 0 before either stimulus
RC_HOLD_SAMPLES = 1000  # 10 s held at the amplitude
RC_REST_SAMPLES = 1000  # 10 s at 0 after the fall
SIN_SAMPLES = 6000  # 60 s of sinusoid
SIN_FADE_SAMPLES = 100  # 1 s quadratic fade to 0

HUMAN_REFERENCE_LABEL = "eyes-closed tilt data set, amplitude not stated"
_REFERENCE_FILE = "comtest_reference.json"


def _CheckPositive(name, value):
    number = isinstance(value, (int, float, np.floating, np.integer)) and not isinstance(value, bool)
    if not (number and math.isfinite(value) and value > 0):
        raise ValueError(f"{name} must be a finite number > 0, got {value!r}")
    return float(value)


def TrialTime(num_samples):
    """Time vector of a trial, s: ``k / SAMPLE_RATE_HZ`` for k = 0 … num_samples − 1."""
    return np.arange(int(num_samples)) * SAMPLE_PERIOD_S


def TernarySequence():
    """One cycle of the PRTS velocity sequence: 80 states with values −1, 0, 1.

    A 4-stage shift register over the integers mod 3, r = [r1, r2, r3, r4] (r1 newest), starts at
    [0, 0, 0, 1]; each step emits x = (−r3 + r4) mod 3 and shifts it in as r1; 2 is read as −1.
    """
    r = [0, 0, 0, 1]  # PRTS step 1: initial register
    out = np.empty(PRTS_STATES, dtype=int)
    for i in range(PRTS_STATES):
        x = (-r[2] + r[3]) % 3  # PRTS step 1: x = (−r3 + r4) mod 3
        r = [x] + r[:3]  # shifted in as the new r1
        out[i] = x
    out[out == 2] = -1  # PRTS step 1: the value 2 is read as −1
    return out


def PrtsCycle():
    """One PRTS tilt cycle, normalised: 2,000 samples, first 0, max +1, min −113/112 ≈ −1.009."""
    velocity = np.repeat(TernarySequence(), PRTS_SAMPLES_PER_STATE)  # PRTS step 2: 25 samples per state
    angle = np.concatenate(([0], np.cumsum(velocity)[:-1])).astype(float)  # PRTS step 2: exclusive sum
    angle = np.roll(angle, -(PRTS_ROTATION_SAMPLE - 1))  # PRTS step 3: start at 1-based sample 913
    angle -= angle[0]  # PRTS step 3: shifted to start at 0
    return angle / angle.max()  # PRTS step 3: scaled so that the maximum is +1


def PrtsStimulus(amplitude_pp_deg):
    """The PRTS trial, deg: 197 zeros, three cycles, 192 zeros (6,389 samples, 63.88 s).

    Args:
        amplitude_pp_deg: nominal peak-to-peak amplitude, deg; the normalised cycle is multiplied
            by half of it, so the trial spans +0.5·A … −0.5045·A (the cycle is not symmetric).
    """
    half = 0.5 * _CheckPositive("amplitude_pp_deg", amplitude_pp_deg)  # PRTS step 3
    cycles = np.tile(PrtsCycle(), PRTS_TRIAL_CYCLES) * half  # PRTS step 4: three cycles
    return np.concatenate((np.zeros(PRTS_LEAD_SAMPLES), cycles, np.zeros(PRTS_TRAIL_SAMPLES)))


def PrtsSegments():
    """Segments of the PRTS trial: ``lead`` (zeros), ``cycles`` (the three cycles), ``tail`` (zeros)."""
    end = PRTS_LEAD_SAMPLES + PRTS_TRIAL_CYCLES * PRTS_CYCLE_SAMPLES
    return {"lead": (0, PRTS_LEAD_SAMPLES), "cycles": (PRTS_LEAD_SAMPLES, end),
            "tail": (end, PRTS_TRIAL_SAMPLES)}


def _RiseSamples(speed_rad_s):
    """Samples of the rise: θ_k = −π/2 + k·speed/100 for every k with θ_k ≤ π/2 (1e-9 slack)."""
    step = _CheckPositive("speed_rad_s", speed_rad_s) * SAMPLE_PERIOD_S
    count = int(math.floor(math.pi / step + 1e-9)) + 1
    if count > 10**6:
        raise ValueError(f"speed_rad_s = {speed_rad_s!r} makes a rise of over 10**6 samples")
    return count, step


def RaisedCosineSegments(speed_rad_s):
    """Segments of the raised-cosine trial: ``pause``, ``rise``, ``hold``, ``fall``, ``rest``.

    The rise has ``floor(π / (speed/100)) + 1`` samples (it lasts about π/speed s); the hold and
    the rest 1,000 samples each; the pause 100.
    """
    n, _ = _RiseSamples(speed_rad_s)
    bounds = np.cumsum([0, PAUSE_SAMPLES, n, RC_HOLD_SAMPLES, n, RC_REST_SAMPLES])
    names = ("pause", "rise", "hold", "fall", "rest")
    return {name: (int(bounds[i]), int(bounds[i + 1])) for i, name in enumerate(names)}


def RaisedCosineStimulus(amplitude_pp_deg, speed_rad_s):
    """The raised-cosine trial (a smoothed step up and back), deg.

    1 s at 0; a rise A/2·(1 + sin θ), θ = −π/2 + speed·t from −π/2 up to π/2 (sampled at 100 Hz,
    the last sample at θ ≤ π/2); 10 s at A; the mirrored fall; 10 s at 0. See
    ``RaisedCosineSegments`` for the sample ranges.

    Args:
        amplitude_pp_deg: the step's full height A, deg (the tilt goes 0 → A → 0, so A is also
            the trial's peak-to-peak amplitude).
        speed_rad_s: rate of θ, rad/s; the rise lasts about π/speed s.
    """
    a = _CheckPositive("amplitude_pp_deg", amplitude_pp_deg)
    n, step = _RiseSamples(speed_rad_s)
    rise = 0.5 * a * (1.0 + np.sin(-0.5 * np.pi + step * np.arange(n)))
    fall = 0.5 * a * (1.0 + np.sin(0.5 * np.pi - step * np.arange(n)))
    return np.concatenate((np.zeros(PAUSE_SAMPLES), rise, np.full(RC_HOLD_SAMPLES, a), fall,
                           np.zeros(RC_REST_SAMPLES)))


def SinusoidSegments():
    """Segments of the sinusoid trial: ``pause`` (1 s), ``sinusoid`` (60 s), ``fade`` (1 s)."""
    start, stop = PAUSE_SAMPLES, PAUSE_SAMPLES + SIN_SAMPLES
    return {"pause": (0, start), "sinusoid": (start, stop), "fade": (stop, stop + SIN_FADE_SAMPLES)}


def SinusoidStimulus(amplitude_pp_deg, speed_rad_s):
    """The sinusoid trial, deg: 1 s at 0, 60 s of A·sin(speed·t), a 1 s quadratic fade (6,200 samples).

    The sinusoid's t runs from 0 at its first sample; the fade is s·(1 − k/100)², k = 1 … 100,
    with s the last sinusoid sample, so the trial ends at exactly 0.

    Args:
        amplitude_pp_deg: peak-to-peak amplitude, deg; A = amplitude_pp_deg / 2.
        speed_rad_s: angular frequency, rad/s (speed/(2π) Hz).
    """
    a = 0.5 * _CheckPositive("amplitude_pp_deg", amplitude_pp_deg)
    speed = _CheckPositive("speed_rad_s", speed_rad_s)
    wave = a * np.sin(speed * TrialTime(SIN_SAMPLES))
    fade = wave[-1] * (1.0 - np.arange(1, SIN_FADE_SAMPLES + 1) / SIN_FADE_SAMPLES) ** 2
    return np.concatenate((np.zeros(PAUSE_SAMPLES), wave, fade))


def _CheckPair(stimulus_deg, response_deg, min_samples, what):
    """The two signals as float arrays, or a ValueError naming the argument and the requirement."""
    out = []
    for name, value in (("stimulus_deg", stimulus_deg), ("response_deg", response_deg)):
        arr = np.asarray(value, dtype=float)
        if arr.ndim != 1:
            raise ValueError(f"{name} must be 1-D (a 100 Hz sample sequence), got shape {arr.shape}")
        if not np.all(np.isfinite(arr)):
            raise ValueError(f"{name} must be finite; sample {int(np.flatnonzero(~np.isfinite(arr))[0])} is not")
        if arr.size < min_samples:
            raise ValueError(f"{name} must have at least {min_samples} samples for {what}, got {arr.size}")
        out.append(arr)
    if out[0].size != out[1].size:
        raise ValueError(f"stimulus_deg and response_deg must have equal lengths, got {out[0].size} "
                         f"and {out[1].size}")
    return out


def F2Quantile(probability, dfd):
    """The ``probability`` point of the F distribution with 2 and ``dfd`` degrees of freedom.

    With 2 numerator degrees of freedom the CDF is closed form, P(F ≤ x) = 1 − (1 + 2x/m)^(−m/2),
    so x = (m/2)·((1 − p)^(−2/m) − 1) (m = dfd; e.g. 4.103 for p = 0.95, m = 10).
    """
    m = np.asarray(dfd, dtype=float)
    return 0.5 * m * ((1.0 - probability) ** (-2.0 / m) - 1.0)


@dataclass(frozen=True, eq=False)
class PrtsScore:
    """The frequency response of a PRTS trial, per bin (analysis steps 5–6).

    Attributes:
        frequencies_hz: the 11 bin frequencies (mean of each bin's harmonics), Hz.
        frf: complex FRF H = Gxy/Gxx (sway over tilt, deg/deg).
        frf_real: Re H. frf_imag: Im H. gain: |H|.
        phase_deg: ∠H, deg, unwrapped from the first bin on.
        coherence: |Gxy|²/(Gxx·Gyy), 0 … 1.
        gain_bound: 95 % confidence half-width of the gain (same units as the gain).
        phase_bound_deg: asin(gain_bound/gain), deg; NaN where gain_bound > gain.
        cycles: K = floor(length/N); cycles 2 … K are averaged.
    """

    frequencies_hz: np.ndarray
    frf: np.ndarray
    frf_real: np.ndarray
    frf_imag: np.ndarray
    gain: np.ndarray
    phase_deg: np.ndarray
    coherence: np.ndarray
    gain_bound: np.ndarray
    phase_bound_deg: np.ndarray
    cycles: int


def PrtsSpectra(stimulus_deg, response_deg):
    """Cycle-averaged spectra at the 25 odd harmonics (analysis steps 1–4).

    Args:
        stimulus_deg: platform tilt, deg, 100 Hz, aligned with the published stimulus file (its
            sample 1 is the file's first sample).
        response_deg: body sway, deg, same sampling and length.

    Returns:
        (frequencies_hz (25,), gxx (25,), gyy (25,), gxy (25, complex), cycles K).

    Raises:
        ValueError: arrays not 1-D, of unequal lengths, non-finite or shorter than 6,193 samples.
    """
    x, y = _CheckPair(stimulus_deg, response_deg, PRTS_MIN_SAMPLES, "PRTS scoring (3 cycles)")
    n_per, length = PRTS_PERIOD_SAMPLES, PRTS_WINDOW_SAMPLES
    cycles = x.size // n_per  # analysis step 2: K = floor(length / N)
    while PRTS_WINDOW_OFFSET + cycles * n_per + 2 > x.size:  # only for lengths in [K·N, K·N + 202)
        cycles -= 1  # the last window would run past the data: K counts whole windows
    harmonics = np.arange(1, PRTS_HARMONICS + 1, 2)  # analysis step 4: n = 1, 3, …, 49
    gxx = np.zeros(harmonics.size)
    gyy = np.zeros(harmonics.size)
    gxy = np.zeros(harmonics.size, dtype=complex)
    for k in range(2, cycles + 1):  # analysis step 2: the first cycle is discarded
        start = PRTS_WINDOW_OFFSET + (k - 1) * n_per - 1  # 1-based 200 + (k−1)·N, 0-based here
        yw = y[start:start + length]  # analysis step 2: 2,000 samples
        xw = x[start - PLATFORM_DELAY_SAMPLES:start - PLATFORM_DELAY_SAMPLES + length]  # 4 samples earlier
        big_x = (2.0 / length) * np.fft.fft(xw)[harmonics]  # analysis step 3: (2/L)·Σ x(j)·e^(−i2πnj/L)
        big_y = (2.0 / length) * np.fft.fft(yw)[harmonics]
        gxy += np.conj(big_x) * big_y  # analysis step 4: cross spectrum
        gxx += np.abs(big_x) ** 2
        gyy += np.abs(big_y) ** 2
    averaged = cycles - 1
    frequencies_hz = harmonics * SAMPLE_RATE_HZ / length  # 0.05 … 2.45 Hz
    return frequencies_hz, gxx / averaged, gyy / averaged, gxy / averaged, cycles


def ScorePrts(stimulus_deg, response_deg):
    """The PRTS frequency response function, coherence and confidence bounds (analysis steps 1–6).

    The stimulus window is taken 4 samples before the response window (the hardware platform moves
    40 ms after its command): a simulated platform that follows its command at once must play the
    stimulus 4 samples late, or the phase leads by 360°·f·0.04 s.

    Args:
        stimulus_deg: platform tilt command, deg, 100 Hz (``PrtsStimulus``), 1-D.
        response_deg: body sway, deg, 100 Hz, 1-D, same length (at least 6,193 samples).

    Returns:
        A ``PrtsScore``. A response without power (e.g. all zeros) has gain 0 and NaN coherence.

    Raises:
        ValueError: arrays not 1-D, of unequal lengths, non-finite or shorter than 6,193 samples,
            or a stimulus without power at the PRTS harmonics.
    """
    harmonic_hz, gxx, gyy, gxy, cycles = PrtsSpectra(stimulus_deg, response_deg)
    idx = [np.arange(lo - 1, hi) for lo, hi in PRTS_BINS]  # analysis step 5: 1-based inclusive
    frequencies_hz = np.array([harmonic_hz[i].mean() for i in idx])
    bxx = np.array([gxx[i].mean() for i in idx])  # analysis step 5: average over each bin
    byy = np.array([gyy[i].mean() for i in idx])
    bxy = np.array([gxy[i].mean() for i in idx])
    if not np.all(bxx > 0):
        raise ValueError("stimulus_deg has no power at the PRTS harmonics (is it the PRTS trial?)")
    with np.errstate(divide="ignore", invalid="ignore"):
        frf = bxy / bxx  # analysis step 6: H = Gxy / Gxx
        coherence = np.minimum(np.abs(bxy) ** 2 / (bxx * byy), 1.0)  # analysis step 6 (≤ 1 but for rounding)
        dof = 2.0 * cycles * np.array(PRTS_DOF_FACTORS)  # analysis step 6: dof counts K cycles
        f95 = F2Quantile(0.95, dof - 2.0)
        gain_bound = np.sqrt(2.0 * (1.0 - coherence) * f95 / (dof - 2.0) * byy / bxx)  # step 6
        gain = np.abs(frf)
        ratio = gain_bound / gain
        phase_bound_deg = np.where(ratio <= 1.0, np.degrees(np.arcsin(np.minimum(ratio, 1.0))), np.nan)
    phase_deg = np.degrees(np.unwrap(np.angle(frf)))  # analysis step 6: unwrapped from bin 1 on
    return PrtsScore(frequencies_hz=frequencies_hz, frf=frf, frf_real=frf.real.copy(),
                     frf_imag=frf.imag.copy(), gain=gain, phase_deg=phase_deg, coherence=coherence,
                     gain_bound=gain_bound, phase_bound_deg=phase_bound_deg, cycles=int(cycles))


@dataclass(frozen=True, eq=False)
class HumanReference:
    """The human reference of ``pi_prts_sway`` (analysis step 7).

    Attributes:
        frequencies_hz: the 11 bin frequencies, Hz.
        mean_frf: the human mean FRF, complex (11,).
        bin_weights: w, the 11 bin weights.
        inverse_covariance: Σ⁻¹ of [Re H, Im H], (22, 22).
        source: provenance text of the JSON file.
        label: how to caption the reference wherever it is drawn.
    """

    frequencies_hz: np.ndarray
    mean_frf: np.ndarray
    bin_weights: np.ndarray
    inverse_covariance: np.ndarray
    source: str
    label: str = HUMAN_REFERENCE_LABEL


def LoadHumanReference():
    """The shipped human reference (``comtest_reference.json`` beside this module), validated.

    Raises:
        ValueError: a field is missing, of the wrong shape, non-finite, or Σ⁻¹ is not symmetric.
    """
    text = importlib.resources.files(__package__).joinpath(_REFERENCE_FILE).read_text(encoding="utf-8")
    data = json.loads(text)
    shapes = {"frequencies_hz": (11,), "mean_frf_real": (11,), "mean_frf_imag": (11,),
              "bin_weights": (11,), "inverse_covariance": (22, 22)}
    arrays = {}
    for key, shape in shapes.items():
        if key not in data:
            raise ValueError(f"{_REFERENCE_FILE}: missing field {key!r}")
        arr = np.asarray(data[key], dtype=float)
        if arr.shape != shape or not np.all(np.isfinite(arr)):
            raise ValueError(f"{_REFERENCE_FILE}: {key!r} must be finite with shape {shape}, got {arr.shape}")
        arrays[key] = arr
    inv = arrays["inverse_covariance"]
    if not np.allclose(inv, inv.T, rtol=0.0, atol=1e-9):
        raise ValueError(f"{_REFERENCE_FILE}: 'inverse_covariance' must be symmetric")
    return HumanReference(frequencies_hz=arrays["frequencies_hz"],
                          mean_frf=arrays["mean_frf_real"] + 1j * arrays["mean_frf_imag"],
                          bin_weights=arrays["bin_weights"], inverse_covariance=inv,
                          source=str(data.get("source", "")))


def HumanLikeness(frf, reference=None):
    """The human-likeness score ``pi_prts_sway`` of an FRF (analysis step 7); smaller is more human.

    score = sqrt(dᵀ·S·Σ⁻¹·S·d), d = [Re H, Im H] − the human mean, S = diag(w, w).
    Caveat: the published indicator compares every response with the 1° peak-to-peak stimulus and
    its reference's amplitude is not stated (``HUMAN_REFERENCE_LABEL``); the caller should compute
    it for 1° p-p trials only and report null otherwise.

    Args:
        frf: the 11 complex bin FRF values (``PrtsScore.frf``, or the ``PrtsScore`` itself), sway
            over tilt.
        reference: a ``HumanReference``; ``LoadHumanReference()`` if None.
    """
    ref = LoadHumanReference() if reference is None else reference
    h = np.asarray(getattr(frf, "frf", frf), dtype=complex)
    if h.shape != (11,) or not np.all(np.isfinite(h)):
        raise ValueError(f"frf must be 11 finite complex numbers (one per PRTS bin), got shape {h.shape}")
    d = np.concatenate((h.real - ref.mean_frf.real, h.imag - ref.mean_frf.imag))  # analysis step 7
    sd = np.concatenate((ref.bin_weights, ref.bin_weights)) * d  # analysis step 7: S·d
    return float(math.sqrt(max(float(sd @ ref.inverse_covariance @ sd), 0.0)))  # analysis step 7


def _FirstCrossing(time_s, z, level):
    """First time z reaches ``level`` (linear interpolation between samples), s; NaN if never."""
    above = np.flatnonzero(z >= level)
    if above.size == 0:
        return math.nan
    i = int(above[0])
    if i == 0:
        return float(time_s[0])
    frac = (level - z[i - 1]) / (z[i] - z[i - 1])
    return float(time_s[i - 1] + frac * (time_s[i] - time_s[i - 1]))


_RC_FIELDS = ("settling_time_s", "peak_time_s", "maximum_deg", "minimum_after_peak_deg", "overshoot_pct",
              "rise_time_s", "delay_time_s")


@dataclass(frozen=True)
class RaisedCosineResult:
    """Transient indicators of a raised-cosine trial, over the rise and the hold.

    Times are s from the rise's first sample; values are deg of the sign-normalised response.

    Attributes:
        sign: +1, or −1 when the response was flipped so that its final value is positive.
        final_value_deg: mean of the normalised response over the hold's last second, deg.
        settling_time_s: time of the first sample after the last one outside ±band around the final
            value (0 if none is outside; NaN if the hold's last sample still is).
        peak_time_s: time of the (first) maximum. maximum_deg: that maximum.
        minimum_after_peak_deg: minimum from the peak to the end of the hold.
        overshoot_pct: 100·max(0, maximum − final)/final.
        rise_time_s: first crossing of 90 % of the final value (interpolated).
        delay_time_s: first crossing of 50 % of the final value (interpolated).
        note: empty, or why the indicators are NaN.
    """

    sign: float
    final_value_deg: float
    settling_time_s: float
    peak_time_s: float
    maximum_deg: float
    minimum_after_peak_deg: float
    overshoot_pct: float
    rise_time_s: float
    delay_time_s: float
    note: str = ""


def RaisedCosineIndicators(stimulus_deg, response_deg, speed_rad_s, *, band_fraction=0.02,
                           min_final_fraction=1e-3):
    """Settling, peak, overshoot, rise and delay of the response to ``RaisedCosineStimulus``.

    The window is the rise and the hold (``RaisedCosineSegments(speed_rad_s)``); its first
    sample is t = 0. When |final value| ≤ min_final_fraction·A (A the stimulus's mean over the
    same last second), e.g. a body that stays upright in space, every indicator but the final
    value is NaN and ``note`` says why (the normalisation would divide by ~0).

    Args:
        stimulus_deg: the trial's tilt, deg (1-D, at least up to the hold's end).
        response_deg: the sway, deg, same length.
        speed_rad_s: the stimulus speed the trial was built with, rad/s.
        band_fraction: half-width of the settling band, fraction of the final value (2 %).
        min_final_fraction: smallest |final value| scored, fraction of the stimulus amplitude.
    """
    seg = RaisedCosineSegments(speed_rad_s)
    start, stop = seg["rise"][0], seg["hold"][1]
    x, y = _CheckPair(stimulus_deg, response_deg, stop, "raised-cosine indicators")
    last = slice(stop - SAMPLE_RATE_HZ, stop)  # the hold's last second
    z, t = y[start:stop], TrialTime(stop - start)
    final, amplitude = float(np.mean(y[last])), abs(float(np.mean(x[last])))
    if abs(final) <= min_final_fraction * amplitude:
        nan = dict.fromkeys(_RC_FIELDS, math.nan)
        return RaisedCosineResult(sign=1.0, final_value_deg=final, **nan,
                                  note=f"final value {final:.3g} deg is ~0 (≤ {min_final_fraction:g} of the "
                                       f"stimulus amplitude {amplitude:.3g} deg): indicators undefined")
    sign = 1.0 if final > 0 else -1.0
    z, final = sign * z, sign * final  # sign-normalised: the final value is positive
    outside = np.flatnonzero(np.abs(z - final) > band_fraction * final)
    if outside.size == 0:
        settling = 0.0
    elif outside[-1] == t.size - 1:  # still outside the band at the end of the hold: never settled
        settling = math.nan
    else:
        settling = float(t[outside[-1] + 1])
    peak = int(np.argmax(z))
    maximum = float(z[peak])
    return RaisedCosineResult(
        sign=sign, final_value_deg=final, settling_time_s=settling, peak_time_s=float(t[peak]),
        maximum_deg=maximum, minimum_after_peak_deg=float(np.min(z[peak:])),
        overshoot_pct=100.0 * max(0.0, maximum - final) / final,
        rise_time_s=_FirstCrossing(t, z, 0.9 * final), delay_time_s=_FirstCrossing(t, z, 0.5 * final))


@dataclass(frozen=True)
class SinusoidResult:
    """Indicators of a sinusoid trial, over its 60 s sinusoid segment.

    Attributes:
        pp_gain: sway range / tilt range (max − min of each).
        frequency_hz: frequency of the stimulus spectrum's peak bin (DC excluded), Hz.
        gain: |Y/U| at that bin. phase_deg: ∠(Y/U) there, deg in (−180, 180].
        power_ratio: Σ|Y|²/Σ|U|² over all frequencies (= Σy²/Σu², DC included).
    """

    pp_gain: float
    frequency_hz: float
    gain: float
    phase_deg: float
    power_ratio: float


def SinusoidIndicators(stimulus_deg, response_deg):
    """Gains, phase and power ratio of the response to ``SinusoidStimulus``.

    Computed over the 60 s sinusoid segment only (samples 100 … 6099, ``SinusoidSegments``), with
    no detrending or window; the spectral bins are 1/60 Hz apart, so a speed with a whole number
    of cycles in 60 s (speed = 2π·k/60) puts the stimulus exactly on a bin.

    Args:
        stimulus_deg: the trial's tilt, deg (1-D, at least 6,100 samples).
        response_deg: the sway, deg, same length.
    """
    start, stop = SinusoidSegments()["sinusoid"]
    x, y = _CheckPair(stimulus_deg, response_deg, stop, "sinusoid indicators")
    u, v = x[start:stop], y[start:stop]
    if np.ptp(u) == 0.0:
        raise ValueError("stimulus_deg must vary over the sinusoid segment (samples 100 … 6099)")
    big_u, big_v = np.fft.rfft(u), np.fft.rfft(v)
    k = 1 + int(np.argmax(np.abs(big_u[1:])))  # the stimulus spectrum's peak (DC excluded)
    ratio = big_v[k] / big_u[k]
    power_ratio = float(np.sum(np.abs(np.fft.fft(v)) ** 2) / np.sum(np.abs(np.fft.fft(u)) ** 2))
    return SinusoidResult(pp_gain=float(np.ptp(v) / np.ptp(u)), frequency_hz=k * SAMPLE_RATE_HZ / u.size,
                          gain=float(abs(ratio)), phase_deg=float(np.degrees(np.angle(ratio))),
                          power_ratio=power_ratio)


def _ParseRows(path, rows):
    """(time, sway) from the CSV's rows (the first is the header), or a ValueError naming the file."""
    if not rows:
        raise ValueError(f"{path}: empty file (expected a header row and two columns: time s, sway deg)")
    header = rows[0]
    if len(header) != 2:
        raise ValueError(f"{path}: line 1 must be a header of two columns (time s, sway deg), got {header!r}")
    try:
        [float(f) for f in header]
    except ValueError:
        pass
    else:
        raise ValueError(f"{path}: no header row (line 1 is numeric: {header!r})")
    values = np.empty((len(rows) - 1, 2))
    for i, row in enumerate(rows[1:]):
        if len(row) != 2:
            raise ValueError(f"{path}: line {i + 2} must have two columns, got {len(row)}: {row!r}")
        try:
            values[i] = [float(f) for f in row]
        except ValueError:
            raise ValueError(f"{path}: line {i + 2} is not two numbers: {row!r}") from None
    bad = np.flatnonzero(~np.all(np.isfinite(values), axis=1))
    if bad.size:
        raise ValueError(f"{path}: line {int(bad[0]) + 2} has a non-finite value: {rows[bad[0] + 1]!r}")
    return values[:, 0], values[:, 1]


def _CheckSampling(path, time_s, tolerance_s):
    """A ValueError naming the file unless time starts at 0 and every step is 0.01 s (± tolerance)."""
    if abs(time_s[0]) > tolerance_s:
        raise ValueError(f"{path}: time must start at 0 s (± {tolerance_s:g} s), starts at {time_s[0]!r} s")
    steps = np.diff(time_s)
    bad = np.flatnonzero(np.abs(steps - SAMPLE_PERIOD_S) > tolerance_s)
    if bad.size == 0:
        return
    median = float(np.median(steps))
    if abs(median - SAMPLE_PERIOD_S) > tolerance_s:
        raise ValueError(f"{path}: not sampled at {SAMPLE_RATE_HZ} Hz: the median time step is {median:.6g} s, "
                         f"not {SAMPLE_PERIOD_S} s (± {tolerance_s:g} s)")
    i = int(bad[0])
    kind = "gap" if steps[i] > SAMPLE_PERIOD_S else "irregular step"
    raise ValueError(f"{path}: {kind} between lines {i + 2} and {i + 3}: time {time_s[i]:.6g} → "
                     f"{time_s[i + 1]:.6g} s (every step must be {SAMPLE_PERIOD_S} s ± {tolerance_s:g} s)")


def ReadTrialCsv(path, min_rows=PRTS_MIN_SAMPLES, *, tolerance_s=1e-6):
    """Read a recorded trial: a CSV with a header row and two columns, time (s) and sway (deg).

    Rows are at 100 Hz from t = 0: the first time within ``tolerance_s`` of 0 and every step
    0.01 s within ``tolerance_s``. Blank lines are ignored; fields may carry spaces.

    Args:
        path: the CSV file.
        min_rows: fewest data rows accepted (6,193 by default, what ``ScorePrts`` needs).
        tolerance_s: tolerance on the start time and on each time step, s.

    Returns:
        (time_s, sway_deg) as float arrays.

    Raises:
        ValueError: naming the file and the problem (no header, not two numeric columns,
            non-finite values, too few rows, time not from 0, not 100 Hz, a gap).
    """
    with open(path, newline="", encoding="utf-8") as f:
        rows = [[field.strip() for field in row] for row in csv.reader(f) if any(s.strip() for s in row)]
    time_s, sway_deg = _ParseRows(path, rows)
    if time_s.size:
        _CheckSampling(path, time_s, tolerance_s)
    if time_s.size < min_rows:
        raise ValueError(f"{path}: {time_s.size} data rows, fewer than the {min_rows} required "
                         f"({min_rows / SAMPLE_RATE_HZ:.2f} s at {SAMPLE_RATE_HZ} Hz)")
    return time_s, sway_deg
