"""The DCM stabiliser's foot-level force control: foot damping (each ankle turned to bring its
measured COP to the desired one) and vertical foot-force difference control (the feet raised
and lowered to bring the difference of their normal forces to the desired one).

**Foot damping** (Caron et al., ICRA 2019, §IV-B: damping control of the foot's COP; Kajita et
al., IROS 2010): per foot and axis, the ankle's angular velocity is proportional to the COP's
error, rate-limited, and integrated into an offset of the ankle's joint reference with a leak
towards zero:

    θ̇ = clip(K · (COP_d − COP_m), ±θ̇_max) − θ/τ,     θ(k+1) = θ(k) + T θ̇.

Signs, from the model's joints (the foot is each ankle joint's child): a positive ``*AnkSag``
rotation (about y) turns the toes down, so it moves the COP forward (+x): the sagittal offset
follows +K·(error in x); a positive ``*AnkLat`` rotation (about x) raises the foot's +y edge, so
it moves the COP to −y: the lateral offset follows −K·(error in y).

**Vertical foot-force difference** (Kajita et al., IROS 2010, eq. 9; Caron et al. 2019 §IV-C):
with Δf = f_l − f_r the normal forces' difference, the feet's height difference Δz = z_l − z_r
follows

    Δż = K_z · (Δf_m − Δf_d) − Δz/τ_z,

and each foot's target moves by ±Δz/2 along the support's normal (the left up by Δz/2, the right
down by as much): a foot that carries less than it should (Δf_m < Δf_d for the left) is lowered
onto the ground, which loads it.
"""

import dataclasses
import math

import numpy as np
from pydrake.autodiffutils import AutoDiffXd
from pydrake.systems.framework import LeafSystem_
from pydrake.systems.scalar_conversion import TemplateSystem

from coman_drake._internal.config import Config, Field
from coman_drake._internal.systems import (
    CheckPeriod,
    DeclareTickCache,
    DeclareTickOutput,
    DeclareTickUpdate,
    ReadInput,
    ReadState,
    ScalarValue,
    TickVector,
)


@dataclasses.dataclass
class FootDampingParams(Config):
    """Foot damping's settings.

    Attributes:
        cop_gain_rad_per_m_s: K, the ankle's angular velocity per metre of COP error,
            rad/(m·s), [about the sagittal error (x), the lateral (y)].
        velocity_max_rad_s: θ̇_max, the largest ankle offset rate, rad/s.
        leak_time_constant_s: τ, the offsets' leak towards zero, s.
        force_min_N: a foot's COP is trusted above this normal force, N (below it, no damping).
    """

    cop_gain_rad_per_m_s: list[float] = Field([4.0, 4.0], "rad/(m·s)", "[0, 100]", size=2)
    velocity_max_rad_s: float = Field(0.5, "rad/s", "(0, 5]")
    leak_time_constant_s: float = Field(1.0, "s", "(0, 100]")
    force_min_N: float = Field(20.0, "N", "[0, 500]")


@dataclasses.dataclass
class ForceDifferenceParams(Config):
    """The vertical foot-force difference control's settings.

    Attributes:
        gain_m_per_N_s: K_z, the height difference's rate per newton of force error, m/(N·s).
        leak_time_constant_s: τ_z, Δz's leak towards zero, s.
        height_max_m: the largest |Δz|, m.
    """

    gain_m_per_N_s: float = Field(1e-4, "m/(N·s)", "[0, 0.01]")
    leak_time_constant_s: float = Field(1.0, "s", "(0, 100]")
    height_max_m: float = Field(0.02, "m", "(0, 0.1]")


def _Clip(value, limit):
    return min(max(value, -limit, key=ScalarValue), limit, key=ScalarValue)


@TemplateSystem.define("FootDamping_", T_list=[float, AutoDiffXd])
def FootDamping_(T):
    """Foot damping, templated on the scalar type T (float, AutoDiffXd)."""

    class Impl(LeafSystem_[T]):
        """Each ankle turned towards its desired COP (module docstring).

        Input ports: ``cop_desired_l``, ``cop_desired_r`` (2 each, m, sole frame),
        ``cop_l``, ``cop_r`` (2 each, m: the measured COPs), ``force_z_l``, ``force_z_r``
        (1 each, N).

        Output port: ``ankle_offsets`` (4, rad: [LAnkLat, LAnkSag, RAnkLat, RAnkSag], the
        offsets of the current tick, to add to those joints' references).

        Discrete state: the four offsets θ, rad, one periodic update every ``period_s``.
        """

        def _construct(self, params, period_s, converter=None):
            LeafSystem_[T].__init__(self, converter)
            params.validate("FootDamping")
            self._params, self._period_s = params, CheckPeriod(period_s)
            self._in = {name: self.DeclareVectorInputPort(name, n) for name, n in (
                ("cop_desired_l", 2), ("cop_desired_r", 2), ("cop_l", 2), ("cop_r", 2),
                ("force_z_l", 1), ("force_z_r", 1))}
            self._state = self.DeclareDiscreteState(4)
            self._tick = DeclareTickCache(self, "tick", 4, self._CalcTick, T)
            DeclareTickOutput(self, "ankle_offsets", self._tick, 0, 4)
            DeclareTickUpdate(self, self._period_s, self._tick, self._state, 0, 4)

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other._params, other._period_s, converter=converter)

        def state_names(self) -> tuple:
            """Names of the discrete state entries (rad)."""
            return ("LAnkLat_offset", "LAnkSag_offset", "RAnkLat_offset", "RAnkSag_offset")

        def _CalcTick(self, context):
            p = self._params
            theta = ReadState(context, self._state)
            kx, ky = p.cop_gain_rad_per_m_s
            new = []
            for k, side in enumerate("lr"):
                read = lambda name: ReadInput(self._in[f"{name}_{side}"], context)  # noqa: E731
                loaded = ScalarValue(read("force_z")[0]) > p.force_min_N
                error = read("cop_desired") - read("cop") if loaded else np.zeros(2)
                if not all(math.isfinite(ScalarValue(v)) for v in error):
                    error = np.zeros(2)  # a lost reading: the foot is not driven, only leaks
                # lateral: −K·e_y (a +AnkLat turn moves the COP to −y); sagittal: +K·e_x
                for i, drive in ((2 * k, -ky * error[1]), (2 * k + 1, kx * error[0])):
                    rate = _Clip(drive, p.velocity_max_rad_s) - theta[i] / p.leak_time_constant_s
                    new.append(theta[i] + self._period_s * rate)
            return TickVector(new, T)

    return Impl


FootDamping = FootDamping_[None]


@TemplateSystem.define("ForceDifferenceControl_", T_list=[float, AutoDiffXd])
def ForceDifferenceControl_(T):
    """The vertical foot-force difference control, templated on the scalar type T."""

    class Impl(LeafSystem_[T]):
        """The feet's height difference from their normal forces' (module docstring).

        Input ports: ``force_z_desired`` (2, N: [left, right]), ``force_z_l``, ``force_z_r``
        (1 each, N: measured).

        Output port: ``foot_height_offsets`` (2, m: [left, right] = [+Δz/2, −Δz/2], along the
        support's normal, the current tick's).

        Discrete state: Δz, m, one periodic update every ``period_s``.
        """

        def _construct(self, params, period_s, converter=None):
            LeafSystem_[T].__init__(self, converter)
            params.validate("ForceDifferenceControl")
            self._params, self._period_s = params, CheckPeriod(period_s)
            self._desired = self.DeclareVectorInputPort("force_z_desired", 2)
            self._left = self.DeclareVectorInputPort("force_z_l", 1)
            self._right = self.DeclareVectorInputPort("force_z_r", 1)
            self._state = self.DeclareDiscreteState(1)
            self._tick = DeclareTickCache(self, "tick", 3, self._CalcTick, T)
            DeclareTickOutput(self, "foot_height_offsets", self._tick, 1, 2)
            DeclareTickUpdate(self, self._period_s, self._tick, self._state, 0, 1)

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other._params, other._period_s, converter=converter)

        def state_names(self) -> tuple:
            """Names of the discrete state entries (m)."""
            return ("height_difference",)

        def _CalcTick(self, context):
            p = self._params
            dz = ReadState(context, self._state)[0]
            desired = ReadInput(self._desired, context)
            measured = ReadInput(self._left, context)[0] - ReadInput(self._right, context)[0]
            drive = p.gain_m_per_N_s * (measured - (desired[0] - desired[1]))
            if not math.isfinite(ScalarValue(drive)):
                drive = 0.0 * dz  # a lost reading: no drive, only the leak
            rate = drive - dz / p.leak_time_constant_s  # Δż = K_z (Δf_m − Δf_d) − Δz/τ_z
            new = _Clip(dz + self._period_s * rate, p.height_max_m)
            return TickVector([new, 0.5 * new, -0.5 * new], T)

    return Impl


ForceDifferenceControl = ForceDifferenceControl_[None]


__all__ = ["FootDamping", "FootDampingParams", "FootDamping_", "ForceDifferenceControl",
           "ForceDifferenceControl_", "ForceDifferenceParams"]
