"""Tilting-platform motion profiles and the source that drives the platform's PD actuators.

The platform (``urdf/tilting_platform.urdf``) has two revolute joints, ``platform_roll`` (about x)
then ``platform_pitch`` (about y), pivot on the plate's top surface. Each axis follows an
:class:`AxisMotion`; the plant's own PD-controlled actuators track it.
"""

import dataclasses
import typing

import numpy as np
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.systems.framework import LeafSystem_
from pydrake.systems.scalar_conversion import TemplateSystem

from coman_drake._internal.config import Config, Field
from coman_drake._internal.systems import CheckNumber

PROFILE_TYPES = ("constant", "sinusoid", "ramp", "piecewise_linear")


@dataclasses.dataclass
class AxisMotion(Config):
    """Motion of one platform axis, angles in degrees.

    Attributes:
        type: ``constant`` (offset_deg), ``sinusoid`` (offset_deg + amplitude_deg·sin(2π
            frequency_hz (t − start_s) + phase_deg) for t ≥ start_s, offset_deg before; optionally
            faded in over ramp_s), ``ramp`` (offset_deg until start_s, then linear to target_deg
            over ramp_s, then held) or ``piecewise_linear`` (through times_s / angles_deg, held
            outside).
        offset_deg: constant angle, sinusoid centre, ramp start (deg).
        amplitude_deg: sinusoid amplitude (deg).
        frequency_hz: sinusoid frequency (Hz).
        phase_deg: sinusoid phase (deg).
        start_s: time the motion starts (s).
        ramp_s: ramp duration, or sinusoid fade-in duration (s).
        target_deg: ramp end angle (deg).
        times_s: piecewise-linear knot times (s), strictly increasing.
        angles_deg: piecewise-linear knot angles (deg), one per time.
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
        """

        def _construct(self, params: PlatformParams = None, converter=None):
            LeafSystem_[T].__init__(self, converter)
            self._params = PlatformParams() if params is None else params
            self._params.validate("platform")
            self.DeclareVectorOutputPort("desired_state", 4, self._calc)

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other._params, converter=converter)

        def _calc(self, context, output):
            t = context.get_time()
            t = t.value() if hasattr(t, "value") else t
            output.SetFromVector(self._params.evaluate(float(t)))

    return Impl


#: Float instantiation: ``PlatformMotionSource(params)``.
PlatformMotionSource = PlatformMotionSource_[None]

def PlatformPose(roll_rad: float, pitch_rad: float) -> RigidTransform:
    """Pose in W of the plate's top frame P for the given joint angles (roll about x, then pitch
    about y; the pivot lies on the plate surface, DESIGN.md §4).
    """
    return RigidTransform(RotationMatrix.MakeXRotation(roll_rad)
                          @ RotationMatrix.MakeYRotation(pitch_rad))


__all__ = ["AxisMotion", "PlatformPose", "PROFILE_TYPES", "PlatformMotionSource", "PlatformMotionSource_",
           "PlatformParams"]
