"""Tilting-platform motion profiles and the source that drives the platform's PD actuators.

The platform (``urdf/tilting_platform.urdf``) has two revolute joints, ``platform_roll`` (about x)
then ``platform_pitch`` (about y), pivot on the plate's top surface. Each axis follows an
:class:`AxisMotion`; the plant's own PD-controlled actuators track it.
"""

import dataclasses
import functools
import math
import typing

import numpy as np
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.systems.framework import LeafSystem_
from pydrake.systems.scalar_conversion import TemplateSystem

from coman_drake._internal import comtest
from coman_drake._internal.config import Config, Field
from coman_drake._internal.systems import CheckNumber

#: The COMTEST stimuli (``coman_drake._internal.comtest``), played as platform profiles.
STIMULUS_TYPES = ("prts", "raised_cosine", "comtest_sinusoid")
PROFILE_TYPES = ("constant", "sinusoid", "ramp", "piecewise_linear") + STIMULUS_TYPES
#: The plate follows a COMTEST stimulus this much after the stimulus's own clock, s: the
#: hardware's platform moves 40 ms after its command (comtest_facts.md, analysis step 2), so the
#: published scorer, which aligns each response window with the stimulus 4 samples earlier,
#: applies to a simulated trial unchanged.
STIMULUS_DELAY_S = comtest.PLATFORM_DELAY_SAMPLES / comtest.SAMPLE_RATE_HZ


@functools.lru_cache(maxsize=64)
def StimulusSamples(kind: str, amplitude_pp_deg: float, speed_rad_s: float) -> tuple:
    """The samples (deg, at ``comtest.SAMPLE_RATE_HZ``) of a COMTEST stimulus, as a tuple of
    floats (cached: a profile is evaluated every tick, the samples computed once).
    """
    if kind == "prts":
        samples = comtest.PrtsStimulus(amplitude_pp_deg)
    elif kind == "raised_cosine":
        samples = comtest.RaisedCosineStimulus(amplitude_pp_deg, speed_rad_s)
    elif kind == "comtest_sinusoid":
        samples = comtest.SinusoidStimulus(amplitude_pp_deg, speed_rad_s)
    else:
        raise ValueError(f"StimulusSamples: kind = {kind!r}: accepted {list(STIMULUS_TYPES)}")
    return tuple(float(v) for v in samples)


def StimulusExtent(kind: str, amplitude_pp_deg: float, speed_rad_s: float) -> tuple:
    """(lowest, highest) angle of a COMTEST stimulus, deg."""
    samples = StimulusSamples(kind, amplitude_pp_deg, speed_rad_s)
    return min(samples), max(samples)


@dataclasses.dataclass
class AxisMotion(Config):
    """Motion of one platform axis, angles in degrees.

    Attributes:
        type: ``constant`` (offset_deg), ``sinusoid`` (offset_deg + amplitude_deg·sin(2π
            frequency_hz (t − start_s) + phase_deg) for t ≥ start_s, offset_deg before; optionally
            faded in over ramp_s), ``ramp`` (offset_deg until start_s, then linear to target_deg
            over ramp_s, then held), ``piecewise_linear`` (through times_s / angles_deg, held
            outside), or a COMTEST stimulus (comtest_facts.md): ``prts`` (the pseudorandom
            ternary trial, 63.88 s), ``raised_cosine`` (a smoothed step up and back, speed
            ``speed_rad_s``) or ``comtest_sinusoid`` (1 s at rest, 60 s of a sinusoid of
            angular frequency ``speed_rad_s``, a 1 s fade). A stimulus is offset_deg plus its
            samples at 100 Hz, linearly interpolated (the rate is the segment's slope); its
            sample 0 is at ``start_s`` and the plate follows it ``STIMULUS_DELAY_S`` (40 ms)
            later, as the benchmark's platform does.
        offset_deg: constant angle, sinusoid centre, ramp start (deg).
        amplitude_deg: sinusoid amplitude (deg).
        frequency_hz: sinusoid frequency (Hz).
        phase_deg: sinusoid phase (deg).
        start_s: time the motion starts (s).
        ramp_s: ramp duration, or sinusoid fade-in duration (s).
        target_deg: ramp end angle (deg).
        times_s: piecewise-linear knot times (s), strictly increasing.
        angles_deg: piecewise-linear knot angles (deg), one per time.
        amplitude_pp_deg: a COMTEST stimulus's peak-to-peak amplitude (deg): the PRTS spans
            +0.5…−0.5045 of it, the raised cosine rises by all of it, the sinusoid's amplitude
            is half of it.
        speed_rad_s: the raised cosine's rise rate (it rises in π/speed s) or the COMTEST
            sinusoid's angular frequency (rad/s).
    """

    VALIDATE_ON_INIT = False  # a scenario section: checked with its path
    PREFIX = "AxisMotion"

    type: str = Field("constant", choices=PROFILE_TYPES)
    offset_deg: float = Field(0.0, "deg", "[-30, 30]")
    amplitude_deg: float = Field(0.0, "deg", "[0, 30]")
    frequency_hz: float = Field(0.0, "Hz", "[0, 5]")
    phase_deg: float = Field(0.0, "deg", "[-360, 360]")
    start_s: float = Field(0.0, "s", "[0, inf)")
    ramp_s: float = Field(0.0, "s", "[0, inf)")
    target_deg: float = Field(0.0, "deg", "[-30, 30]")
    times_s: typing.List[float] = Field([], "s", "[0, inf)")
    angles_deg: typing.List[float] = Field([], "deg", "[-30, 30]")
    amplitude_pp_deg: float = Field(1.0, "deg", "(0, 30]")
    speed_rad_s: float = Field(math.pi, "rad/s", "(0, 50]")

    def _CheckConsistency(self, prefix: str):
        """The sinusoid within ±30°; the knots of a piecewise-linear profile paired, increasing."""
        if self.type == "sinusoid" and abs(self.offset_deg) + self.amplitude_deg > 30.0:
            raise ValueError(f"{prefix}: |offset_deg| + amplitude_deg = "
                             f"{abs(self.offset_deg) + self.amplitude_deg}: accepted range [0, 30]")
        if self.type == "piecewise_linear":
            if len(self.times_s) < 1 or len(self.times_s) != len(self.angles_deg):
                raise ValueError(f"{prefix}.times_s / angles_deg: need equal, non-zero lengths, "
                                 f"got {len(self.times_s)} and {len(self.angles_deg)}")
            if np.any(np.diff(self.times_s) <= 0):
                raise ValueError(f"{prefix}.times_s = {self.times_s}: must be strictly increasing")
        if self.type in STIMULUS_TYPES:
            lo, hi = StimulusExtent(self.type, self.amplitude_pp_deg, self.speed_rad_s)
            lo, hi = self.offset_deg + lo, self.offset_deg + hi
            if lo < -30.0 or hi > 30.0:
                raise ValueError(f"{prefix}: offset_deg + the {self.type} stimulus spans "
                                 f"{lo:.3g}…{hi:.3g} deg: accepted range [-30, 30]")

    def _EvaluateStimulus(self, t: float):
        """(angle_rad, rate_radps) of a COMTEST stimulus at ``t``: offset + the samples, linear
        between them, the plate ``STIMULUS_DELAY_S`` behind sample 0 at ``start_s``; constant
        time per call (the sample index is computed, not searched).
        """
        samples = StimulusSamples(self.type, self.amplitude_pp_deg, self.speed_rad_s)
        d2r = math.pi / 180.0
        position = (t - self.start_s - STIMULUS_DELAY_S) * comtest.SAMPLE_RATE_HZ
        if position <= 0.0:
            return (self.offset_deg + samples[0]) * d2r, 0.0
        k = int(position)
        if k >= len(samples) - 1:
            return (self.offset_deg + samples[-1]) * d2r, 0.0
        slope = samples[k + 1] - samples[k]  # deg per sample
        angle = self.offset_deg + samples[k] + slope * (position - k)
        return angle * d2r, slope * comtest.SAMPLE_RATE_HZ * d2r

    def evaluate(self, t: float):
        """Returns (angle_rad, rate_radps) at time ``t`` (s)."""
        d2r = np.pi / 180.0
        if self.type == "constant":
            return self.offset_deg * d2r, 0.0
        if self.type == "sinusoid":
            if t < self.start_s:
                return self.offset_deg * d2r, 0.0
            tau = t - self.start_s
            w = 2.0 * np.pi * self.frequency_hz
            ph = self.phase_deg * d2r
            fade, dfade = 1.0, 0.0
            if self.ramp_s > 0.0 and tau < self.ramp_s:
                fade, dfade = tau / self.ramp_s, 1.0 / self.ramp_s
            s, c = np.sin(w * tau + ph), np.cos(w * tau + ph)
            angle = self.offset_deg + self.amplitude_deg * fade * s
            rate = self.amplitude_deg * (dfade * s + fade * w * c)
            return angle * d2r, rate * d2r
        if self.type in STIMULUS_TYPES:
            return self._EvaluateStimulus(t)
        if self.type == "ramp":
            if t <= self.start_s:
                return self.offset_deg * d2r, 0.0
            if self.ramp_s <= 0.0 or t >= self.start_s + self.ramp_s:
                return self.target_deg * d2r, 0.0
            slope = (self.target_deg - self.offset_deg) / self.ramp_s
            return (self.offset_deg + slope * (t - self.start_s)) * d2r, slope * d2r
        times, angles = self.times_s, self.angles_deg
        if t <= times[0]:
            return angles[0] * d2r, 0.0
        if t >= times[-1]:
            return angles[-1] * d2r, 0.0
        k = int(np.searchsorted(times, t, side="right")) - 1
        slope = (angles[k + 1] - angles[k]) / (times[k + 1] - times[k])
        return (angles[k] + slope * (t - times[k])) * d2r, slope * d2r


@dataclasses.dataclass
class PlatformParams(Config):
    """The tilting platform: motion per axis and the gains of its PD-controlled actuators.

    Attributes:
        roll: motion of ``platform_roll`` (about x).
        pitch: motion of ``platform_pitch`` (about y).
        kp_Nm_per_rad: position gain of both platform actuators (N·m/rad).
        kd_Nms_per_rad: velocity gain of both platform actuators (N·m·s/rad).
    """

    VALIDATE_ON_INIT = False  # a scenario section: checked with its path
    PREFIX = "platform"

    roll: AxisMotion = Field(factory=AxisMotion)
    pitch: AxisMotion = Field(factory=AxisMotion)
    kp_Nm_per_rad: float = Field(2.0e5, "N·m/rad", "(0, inf)")
    kd_Nms_per_rad: float = Field(2.0e3, "N·m·s/rad", "[0, inf)")

    def evaluate(self, t: float) -> np.ndarray:
        """Returns the desired platform state [roll, pitch, roll_rate, pitch_rate] (rad, rad/s)."""
        r, rd = self.roll.evaluate(t)
        p, pd = self.pitch.evaluate(t)
        return np.array([r, p, rd, pd])

    def peak_rates_deg_s(self, duration_s: float, step_s: float = 0.001) -> list:
        """The largest commanded angular rate of each axis over [0, duration_s], deg/s.

        Sampled every ``step_s`` (s) from the profiles' exact rates (:meth:`AxisMotion.evaluate`),
        so a sinusoid faded in over ``ramp_s`` counts the fade's own derivative too.

        Returns:
            [about x (roll), about y (pitch)], deg/s, each >= 0.

        Raises:
            ValueError: ``duration_s`` not a finite number >= 0, or ``step_s`` not > 0.
        """
        CheckNumber("peak_rates_deg_s", "duration_s", duration_s, 0.0)
        CheckNumber("peak_rates_deg_s", "step_s", step_s, 0.0, lo_open=True)
        times = np.append(np.arange(0.0, duration_s, step_s), duration_s)
        rates = np.array([self.evaluate(t)[2:] for t in times])
        return [float(v) for v in np.degrees(np.max(np.abs(rates), axis=0))]


@TemplateSystem.define("PlatformMotionSource_")
def PlatformMotionSource_(T):
    """Scalar-templated PlatformMotionSource."""

    class Impl(LeafSystem_[T]):
        """Outputs ``desired_state`` (4: [roll, pitch, roll_rate, pitch_rate], rad, rad/s) of the
        platform as a function of time, for the plant's desired-state input.

        Input port ``reference_offset`` (4, the same units; optional: zero when not connected)
        is added to it: the platform's reference as an input, for the linearisation's
        frequency response from the tilt to the body sway (``analysis.sway_response``).
        """

        def _construct(self, params: PlatformParams = None, converter=None):
            LeafSystem_[T].__init__(self, converter)
            self._params = PlatformParams() if params is None else params
            self._params.validate("platform")
            self._offset = self.DeclareVectorInputPort("reference_offset", 4)
            # Declared dependencies (time and the offset): Drake need not inspect the
            # calculation symbolically to know its feedthrough.
            self.DeclareVectorOutputPort(
                "desired_state", 4, self._calc, prerequisites_of_calc={
                    self.time_ticket(), self.input_port_ticket(self._offset.get_index())})

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other._params, converter=converter)

        def _calc(self, context, output):
            t = context.get_time()
            if T is float:
                # The same values as below, without the array arithmetic: each axis's profile
                # evaluated, the offset (when connected) added entry by entry.
                params = self._params
                r, rd = params.roll.evaluate(t)
                p, pd = params.pitch.evaluate(t)
                state = [r, p, rd, pd]
                if self._offset.HasValue(context):
                    state = [a + b for a, b in zip(state, self._offset.Eval(context).tolist())]
                output.SetFromVector(state)
                return
            t = t.value() if hasattr(t, "value") else t
            state = self._params.evaluate(float(t))
            if self._offset.HasValue(context):
                state = state + self._offset.Eval(context)
            output.SetFromVector(state)

    return Impl


#: Float instantiation: ``PlatformMotionSource(params)``.
PlatformMotionSource = PlatformMotionSource_[None]

def PlatformPose(roll_rad: float, pitch_rad: float) -> RigidTransform:
    """Pose in W of the plate's top frame P for the given joint angles (roll about x, then pitch
    about y; the pivot lies on the plate surface, DESIGN.md §4).
    """
    return RigidTransform(RotationMatrix.MakeXRotation(roll_rad)
                          @ RotationMatrix.MakeYRotation(pitch_rad))


__all__ = ["AxisMotion", "PlatformPose", "PROFILE_TYPES", "STIMULUS_DELAY_S", "STIMULUS_TYPES",
           "StimulusExtent", "StimulusSamples", "PlatformMotionSource", "PlatformMotionSource_",
           "PlatformParams"]
