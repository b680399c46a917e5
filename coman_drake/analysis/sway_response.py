"""The linearised closed loop's frequency response from the platform's tilt to the body sway:
the prediction set beside the COMTEST bench's measured one (DESIGN.md §6, §9).

The whole loop of Fig. 7 is linearised about quiet standing (``QuietStanding``) with the
platform's reference as an input (``PlatformMotionSource``'s ``reference_offset``: [roll,
pitch, roll rate, pitch rate], rad, rad/s) and two outputs, the body sway (``robot.sway``,
``sway_true_deg``) and the plate's actual angles (``true_platform_angles``). One tick is

    x⁺ = A x + B u,    y = C x + D u,

A, B, C, D by AutoDiff. For a tilt reference θ(t) = Re(θ̂ e^{jωt}) the input is
u = [θ, θ̇] along the axis, so per unit of θ̂ the input direction is b(ω) = B_θ + jω B_θ̇ and

    H(ω) = C (zI − A)⁻¹ b(ω) + D b(ω),    z = e^{jωT}.

The four neutral modes of a robot standing by friction (``NeutralDirections``: the feet's
creep along x, y, the yaw, the quaternion's norm; eigenvalues 1) are removed from the response
by their spectral terms (C v)(wᵀ b)/(z − λ); what they would have added is reported
(``neutral_share``), so a reader can see they do not reach the output.

The benchmark scores the response against its stimulus 40 ms earlier, and the simulated plate
follows the stimulus 40 ms late (``robot.platform.STIMULUS_DELAY_S``): the scorer's FRF is the
one from the plate's reference to the sway, ``H_sway``; ``H_plate`` (reference to the plate's
actual angle, ≈ 1: the plate's servo) shows how close that is to the FRF from the plate's
actual angle, ``H_sway / H_plate``.
"""

import numpy as np

from coman_drake._internal import comtest
from coman_drake.analysis.full_loop import NeutralDirections, QuietStanding, _NeutralMatch
from coman_drake.analysis.linearization import _DiscreteMap
from coman_drake.robot.sway import AddSwayAngle

#: The diagram input and outputs the linearisation reads (exported by its prebuild).
INPUT = "platform.reference_offset"
SWAY_OUTPUT = "sway.sway_true_deg"
PLATE_OUTPUT = "coman.true_platform_angles"
#: Index of each tilt axis in the reference (angle, then rate) and in the outputs.
AXES = {"roll": 0, "pitch": 1}


def _Prebuild(builder, parts):
    """Adds the sway angle and exports it and the platform's reference input."""
    coman = parts.coman
    sway = AddSwayAngle(builder, coman.plant, coman.robot, coman.sensor)
    builder.ExportOutput(sway.GetOutputPort("sway_true_deg"), SWAY_OUTPUT)
    builder.ExportInput(coman.platform_source.GetInputPort("reference_offset"), INPUT)


def SwayStateSpace(scenario=None, settle_s: float = 1.0) -> dict:
    """The loop's one-tick state space about quiet standing, tilt reference in, sway out.

    Args:
        scenario: the scenario (its platform held still; default: the package defaults). As in
            ``LinearizeFullLoop``, ideal sensing.
        settle_s: simulated time before the fixed-point refinement, s.

    Returns:
        dict with ``A`` (n × n), ``B`` (n × 4), ``C_sway`` (2 × n, deg per state unit),
        ``D_sway`` (2 × 4, deg per rad), ``C_plate`` / ``D_plate`` (rad per unit),
        ``period_s``, ``eigenvalues``, ``right`` eigenvectors (V), ``neutral`` (indices of the
        neutral eigenvalues), ``neutral_projector`` (P, n × n: the spectral projector onto the
        neutral modes along the others, :func:`_NeutralProjector`), ``operating_point`` (the
        ``QuietStanding`` info without the state).
    """
    diagram, context, info = QuietStanding(scenario, settle_s, prebuild=_Prebuild)
    x0 = info.pop("x")
    u0 = np.zeros(4)
    discrete_map = _DiscreteMap(diagram, context)
    A, B, _ = discrete_map.JacobianWithInput(x0, INPUT, u0)
    C_sway, D_sway, _ = discrete_map.OutputJacobianWithInput(SWAY_OUTPUT, x0, INPUT, u0)
    C_plate, D_plate, _ = discrete_map.OutputJacobianWithInput(PLATE_OUTPUT, x0, INPUT, u0)
    evals, V = np.linalg.eig(A)
    R, _ = NeutralDirections(diagram, context)
    neutral = [i for i, match in enumerate(_NeutralMatch(evals, V, R)) if match is not None]
    return {"A": A, "B": B, "C_sway": C_sway, "D_sway": D_sway, "C_plate": C_plate,
            "D_plate": D_plate, "period_s": float(diagram.GetSubsystemByName("plant").time_step()),
            "eigenvalues": evals, "right": V, "neutral": neutral,
            "neutral_projector": _NeutralProjector(A, evals, V, neutral),
            "operating_point": info}


def _NeutralProjector(A, evals, V, neutral):
    """The spectral projector P = V_n (W_nᵀ V_n)⁻¹ W_nᵀ onto the neutral modes' invariant subspace
    along the others' (P A = A P), from the neutral right eigenvectors V_n and the left ones W_n
    (eigenvectors of Aᵀ at the same eigenvalues). Unlike V⁻¹ it exists when A is defective
    elsewhere (the loop's pure delays are Jordan blocks at 0).
    """
    n = A.shape[0]
    if not neutral:
        return np.zeros((n, n))
    left_evals, left = np.linalg.eig(A.T)
    chosen = []
    for i in neutral:  # the left eigenvalue nearest each neutral one, each taken once
        order = np.argsort(np.abs(left_evals - evals[i]))
        chosen.append(next(j for j in order if j not in chosen))
    Vn, Wn = V[:, neutral], left[:, chosen]
    return Vn @ np.linalg.solve(Wn.T @ Vn, Wn.T)


def FrequencyResponse(model: dict, axis: str, frequencies_hz) -> dict:
    """The loop's response to a tilt reference about ``axis`` at ``frequencies_hz``.

    Args:
        model: :func:`SwayStateSpace`'s result.
        axis: ``"pitch"`` (about y, the benchmark's) or ``"roll"`` (about x).
        frequencies_hz: the frequencies, Hz (> 0).

    Returns:
        dict with ``frequencies_hz``; ``sway`` and ``plate`` (complex, per frequency: the sway
        about ``axis`` and the plate's actual angle, deg per deg of the reference, neutral modes
        removed); ``neutral_share`` (the largest |neutral modes' term| / |sway| over the
        frequencies: what the removed modes would have added).
    """
    if axis not in AXES:
        raise ValueError(f"axis = {axis!r}: accepted {sorted(AXES)}")
    f = np.asarray(frequencies_hz, dtype=float).reshape(-1)
    if f.size == 0 or not np.all(np.isfinite(f)) or np.any(f <= 0):
        raise ValueError(f"frequencies_hz = {frequencies_hz!r}: accepted finite values > 0 Hz")
    k = AXES[axis]
    A, B, T = model["A"], model["B"], model["period_s"]
    n = A.shape[0]
    C = np.vstack([model["C_sway"][k], np.degrees(model["C_plate"][k])])  # deg per state unit
    D = np.vstack([model["D_sway"][k], np.degrees(model["D_plate"][k])])  # deg per rad of u
    P = model["neutral_projector"]
    sway, plate, share = [], [], 0.0
    for fi in f:
        w = 2.0 * np.pi * fi
        b = B[:, k] + 1j * w * B[:, 2 + k]  # per rad of the reference (its rate jω along)
        z = np.exp(1j * w * T)
        x = np.linalg.solve(z * np.eye(n) - A, b)
        H = C @ x + D[:, k] + 1j * w * D[:, 2 + k]
        H_neutral = C @ (P @ x)  # the neutral modes' part: P commutes with (zI − A)⁻¹
        H = (H - H_neutral) * (np.pi / 180.0)  # deg per deg of the reference
        share = max(share, abs(H_neutral[0]) * np.pi / 180.0 / max(abs(H[0]), 1e-300))
        sway.append(H[0])
        plate.append(H[1])
    return {"frequencies_hz": f.tolist(), "sway": np.array(sway), "plate": np.array(plate),
            "neutral_share": float(share)}


def PredictPrtsBins(model: dict, axis: str) -> dict:
    """The benchmark's FRF of a noiseless linear loop, bin by bin: ``FrequencyResponse`` at the
    PRTS's 25 analysed harmonics (0.05 … 2.45 Hz), averaged into the 11 bins weighted by the
    stimulus's own power at each harmonic — what ``comtest.ScorePrts`` computes on the
    response of a linear system (Gxy = |X|² H, so H_bin = Σ|X|² H / Σ|X|²).

    Returns:
        dict with ``frequencies_hz`` (11), ``frf`` (complex, 11), ``gain``, ``phase_deg``
        (unwrapped from the first bin on, as the scorer), ``coherence`` (11: what the scorer's
        bin coherence is for this noiseless linear loop, below 1 only where H varies across a
        bin), ``plate_frf`` (the plate's own tracking, 11, complex) and ``neutral_share``.
    """
    stimulus = comtest.PrtsStimulus(1.0)
    # The scorer's own per-harmonic stimulus power (Gxx reads the stimulus windows only).
    freqs, gxx, _, _, _ = comtest.PrtsSpectra(stimulus, stimulus)
    response = FrequencyResponse(model, axis, freqs)
    frf, plate, centres, coherence = [], [], [], []
    for lo, hi in comtest.PRTS_BINS:
        centres.append(float(np.mean(freqs[lo - 1:hi])))  # the scorer's bin frequency
        weights = gxx[lo - 1:hi]
        h = response["sway"][lo - 1:hi]
        frf.append(np.sum(weights * h) / np.sum(weights))
        # A noiseless linear loop's bin coherence: |Σ Gxx H|² / (Σ Gxx · Σ Gxx |H|²), below 1
        # where H changes across the bin's harmonics (a resonance).
        coherence.append(float(np.abs(np.sum(weights * h)) ** 2
                               / (np.sum(weights) * np.sum(weights * np.abs(h) ** 2))))
        plate.append(np.sum(weights * response["plate"][lo - 1:hi]) / np.sum(weights))
    frf = np.array(frf)
    return {"frequencies_hz": centres, "frf": frf, "coherence": coherence,
            "gain": np.abs(frf).tolist(), "phase_deg": np.degrees(np.unwrap(np.angle(frf))).tolist(),
            "plate_frf": np.array(plate), "neutral_share": response["neutral_share"]}


__all__ = ["AXES", "FrequencyResponse", "INPUT", "PLATE_OUTPUT", "PredictPrtsBins", "SWAY_OUTPUT",
           "SwayStateSpace"]
