"""Realistic sensing and fault injection between the robot's raw sensors and what the controller
derives from them (DESIGN.md §7).

The raw measurements of COMAN are the waist IMU (roll, pitch, yaw and angular rate), the link-side
joint encoders (angles and velocities of the 12 leg joints) and one 6-axis F/T sensor per foot.
Everything the Fig. 7 blocks read — foot orientations, COP, normal forces, wrenches in Σ_B, the
kinematic COM — is computed from those (:class:`~coman_drake.robot.sensors.ComanSensors`). So the
faults act on the raw vector, and the sensors derive the controller's inputs from the corrupted
one: an F/T dropout reaches the COP, the normal force and the wrench of that foot; encoder noise
reaches the foot orientations and the COM; an IMU bias reaches α_f (eq. 14) and Σ_B.

The raw vector (:data:`RAW_CHANNELS`, 42 entries; SI units and radians)::

    imu_rpy (3, rad)    imu_rate (3, rad/s, waist frame)
    encoders (24: q (12, rad) then v (12, rad/s), actuator order)
    ft_l (6), ft_r (6): [fx, fy, fz (N), τx, τy, τz (N·m)] in the sensor frame, the wrench the
                        ground exerts on the robot through the foot (fz > 0 when loaded)

Per channel, in this order (each optional; several faults of one kind on a channel add up —
delays too: a delay fault on a channel the preset already delays adds to the preset's latency)::

    y = truth + bias + drift + noise + spike      (drift: a random walk, its state)
    y = clip(y, −saturation, +saturation)         (the sensor's range)
    y = quantization · round(y / quantization)    (the converter's resolution)
    y = y delayed by the sum of the active ``delay`` ticks (transport delay: a ring buffer)
    y = the last output while ``stuck``; NaN while ``dropout``

A fault acts over ``[start_s, start_s + duration_s)`` (``duration_s = 0``: to the end of the run).
The white noise comes from Drake's :class:`~pydrake.systems.primitives.RandomSource` (Gaussian,
sampled once per control tick) through the ``unit_noise`` input, seeded by ``sensing.seed``
(:func:`SeedSensingNoise`): a seed reproduces a run bit for bit. ``sensing.preset: ideal`` and no
faults leave this block out of the diagram altogether (bit-identical to a diagram without it);
the linearisation always uses ideal sensing.

The ``coman`` preset (:data:`PRESETS`) models the robot's sensors from their datasheets, every
number cited beside it.
"""

import dataclasses
import math
import typing

import numpy as np
from pydrake.common import RandomGenerator
from pydrake.systems.framework import BasicVector, LeafSystem

from coman_drake._internal.config import Config, Field
from coman_drake._internal.systems import CheckNumber, CheckPeriod

#: (channel, size) of the raw measurement vector, in its order.
RAW_CHANNELS = (("imu_rpy", 3), ("imu_rate", 3), ("encoders", 24), ("ft_l", 6), ("ft_r", 6))
RAW_SIZE = sum(n for _, n in RAW_CHANNELS)
#: channel → slice of the raw vector.
RAW_SLICES = {}
_start = 0
for _name, _n in RAW_CHANNELS:
    RAW_SLICES[_name] = slice(_start, _start + _n)
    _start += _n
del _start, _name, _n

FAULT_KINDS = ("noise", "bias", "drift", "quantization", "delay", "dropout", "stuck", "spike",
               "saturation")
#: Kinds whose ``value`` is not used.
_VALUELESS_KINDS = ("dropout", "stuck")
#: Kinds whose ``value`` must be > 0 on every axis it is given for.
_POSITIVE_KINDS = ("quantization", "saturation")
#: The longest delay accepted (ticks).
MAX_DELAY_TICKS = 100
PRESET_NAMES = ("ideal", "coman")


@dataclasses.dataclass
class SensorFault(Config):
    """One fault (or one sensor imperfection) on one raw channel.

    Attributes:
        channel: one of ``imu_rpy``, ``imu_rate``, ``encoders``, ``ft_l``, ``ft_r``.
        kind: ``noise`` (white, σ), ``bias`` (constant offset), ``drift`` (random walk, σ per
            √s), ``quantization`` (step), ``delay`` (ticks, an integer), ``dropout`` (NaN),
            ``stuck`` (the last output held), ``spike`` (an offset, over a short window),
            ``saturation`` (clip at ±value, the sensor's range).
        value: a scalar (every axis of the channel) or one number per axis, in the channel's
            units (rad, rad/s, N·m, N; ``drift`` in those units per √s); ignored by ``dropout``
            and ``stuck``. For ``saturation`` and ``quantization`` an axis given 0 is left
            alone (e.g. saturate only F_z).
        start_s: when it starts (s, ≥ 0).
        duration_s: how long it lasts (s, ≥ 0; 0: to the end of the run).
    """

    VALIDATE_ON_INIT = False  # a scenario section: checked with its path
    PREFIX = "SensorFault"

    channel: str = Field("ft_l", choices=tuple(RAW_SLICES))
    kind: str = Field("noise", choices=FAULT_KINDS)
    value: typing.List[float] = Field([0.0])  # its range depends on the kind (below)
    start_s: float = Field(0.0, "s", "[0, inf)")
    duration_s: float = Field(0.0, "s", "[0, inf)")

    def _CheckConsistency(self, prefix: str):
        """The value's count (1, or one per axis of the channel) and range, by kind."""
        if self.kind in _VALUELESS_KINDS:
            return
        n = RAW_SLICES[self.channel].stop - RAW_SLICES[self.channel].start
        values = list(self.value) if isinstance(self.value, (list, tuple, np.ndarray)) \
            else [self.value]
        if len(values) not in (1, n):
            raise ValueError(f"{prefix}.value = {self.value!r}: need 1 or {n} numbers for "
                             f"channel {self.channel!r}")
        if self.kind == "delay":
            if len(values) != 1:
                raise ValueError(f"{prefix}.value = {self.value!r}: a delay is one number of "
                                 "ticks")
            d = CheckNumber(prefix, "value", values[0], 0, MAX_DELAY_TICKS, unit="ticks")
            if d != int(d):
                raise ValueError(f"{prefix}.value = {self.value!r}: a delay is a whole number of "
                                 "ticks")
            return
        lo = 0.0 if self.kind in _POSITIVE_KINDS + ("noise", "drift") else -np.inf
        for i, v in enumerate(values):
            CheckNumber(prefix, f"value[{i}]" if len(values) > 1 else "value", v, lo)

    def axis_values(self) -> np.ndarray:
        """``value`` as one number per axis of the channel."""
        n = RAW_SLICES[self.channel].stop - RAW_SLICES[self.channel].start
        values = np.atleast_1d(np.asarray(self.value, dtype=float))
        return np.full(n, values[0]) if values.size == 1 else values.copy()

    def active(self, t: float) -> bool:
        """Whether the fault acts at time ``t`` (s)."""
        return t >= self.start_s and (self.duration_s == 0.0
                                      or t < self.start_s + self.duration_s)


def _imperfection(channel, kind, value):
    return SensorFault(channel=channel, kind=kind, value=list(np.atleast_1d(value).tolist()),
                       start_s=0.0, duration_s=0.0)


_DEG = math.pi / 180.0
#: The ``coman`` preset's figures, each with its source. [D]: derived here; [A]: an assumption
#: where no COMAN figure was found (docs: sensing).
COMAN_SENSING = {
    # Waist IMU: IIT's COMAN driver (ADVRHumanoids/rtt_coman src/imu_sensor.cpp) drives a
    # MicroStrain 3DM-GX3-25 (coman_facts.md §4's Gazebo model is named after the 3DM-GX2; the
    # two share these attitude figures). Datasheet (LORD MicroStrain 3DM-GX3-25, not in this
    # sandbox's corpus: quoted from the published datasheet): static attitude accuracy ±0.5°,
    # resolution < 0.1°, repeatability 0.2°; gyro range ±300°/s, bias stability ±0.2°/s,
    # noise density 0.03°/s/√Hz.
    "imu_bias_max_rad": 0.5 * _DEG,  # a per-run bias, uniform in ±0.5° (static accuracy)
    # The attitude is the AHRS's own filter output: gyro-integrated between the accelerometer's
    # slow corrections, so its error over seconds is the gyro's angle random walk, σ·√t with
    # σ = the noise density 0.03°/s/√Hz = 0.03°/√s [D], not a fresh error per sample (the
    # resolution, < 0.1°, is the output's step; white noise of 0.1° per 1 ms tick was this
    # preset's first form; docs: decisions).
    "imu_angle_random_walk_rad_per_sqrt_s": 0.03 * _DEG,
    "gyro_bias_max_rad_per_s": 0.2 * _DEG,  # bias stability
    # σ at the 333 Hz quaternion stream of the COMAN driver: 0.03°/s/√Hz · √(333/2 Hz) [D]
    "gyro_noise_rad_per_s": 0.03 * _DEG * math.sqrt(333.0 / 2.0),
    "gyro_range_rad_per_s": 300.0 * _DEG,
    # The driver reads the quaternion stream at 333 Hz over 115200-baud serial
    # (rtt_coman imu_3DM-GX3-25.cpp): ≤ 3 ms sample age + ≈ 2 ms transfer → 3 ticks [D].
    "imu_delay_ticks": 3,
    # Foot F/T: COMAN's own sensor is an IIT DSP "FT board" (rtt_coman force_torque_sensor.h);
    # its datasheet was not found, so the figures are the sister IIT strain-gauge sensor's, the
    # iCub FTSens (icub-tech-iit.github.io/documentation/ft_sensors): range Fx, Fy 1500 N,
    # Fz 2000 N, Tx, Ty 35 N·m, Tz 25 N·m; resolution 0.25 N, 0.005 N·m (Tz 0.004 N·m)
    # "after dropping three counts of noise" (σ taken as one resolution step [A]).
    "ft_range": [1500.0, 1500.0, 2000.0, 35.0, 35.0, 25.0],
    "ft_noise": [0.25, 0.25, 0.25, 0.005, 0.005, 0.004],
    # The FT boards broadcast integers in mN and mN·m (rtt_coman: ``ft_bc_data.fx / 1000.``).
    "ft_quantization": [1e-3] * 6,
    # rtt_coman config.yaml ``ft_board: bc_rate: 2`` (unit not documented; read as 2 ms → a
    # mean age of 1 tick at 1 kHz [A]).
    "ft_delay_ticks": 1,
    # Link-side joint encoders: COMAN's resolution was not found; 12-bit absolute magnetic
    # encoders (2π/4096 rad) assumed [A]. Velocities are left exact (no controller block reads
    # them; the SEA's springs act on the true deflection).
    "encoder_quantization_rad": 2.0 * math.pi / 4096.0,
}


def _coman_preset(seed: int) -> list:
    """The ``coman`` preset: the robot's sensors from their datasheets (:data:`COMAN_SENSING`).

    The IMU's attitude bias is drawn per run from ``seed`` (uniform in ±0.5° on roll and pitch,
    the static accuracy; yaw is unused by the controller and left unbiased), as a power-up bias
    would differ from run to run.
    """
    c = COMAN_SENSING
    rng = np.random.default_rng([int(seed), 15])
    bias = rng.uniform(-c["imu_bias_max_rad"], c["imu_bias_max_rad"], 2)
    gyro_bias = rng.uniform(-c["gyro_bias_max_rad_per_s"], c["gyro_bias_max_rad_per_s"], 3)
    q_step = [c["encoder_quantization_rad"]] * 12 + [0.0] * 12
    return [
        _imperfection("imu_rpy", "bias", [bias[0], bias[1], 0.0]),
        _imperfection("imu_rpy", "drift", [c["imu_angle_random_walk_rad_per_sqrt_s"]] * 2 + [0.0]),
        _imperfection("imu_rpy", "delay", c["imu_delay_ticks"]),
        _imperfection("imu_rate", "bias", gyro_bias),
        _imperfection("imu_rate", "noise", c["gyro_noise_rad_per_s"]),
        _imperfection("imu_rate", "saturation", c["gyro_range_rad_per_s"]),
        _imperfection("imu_rate", "delay", c["imu_delay_ticks"]),
        _imperfection("encoders", "quantization", q_step),
    ] + [f for side in ("ft_l", "ft_r") for f in (
        _imperfection(side, "noise", c["ft_noise"]),
        _imperfection(side, "saturation", c["ft_range"]),
        _imperfection(side, "quantization", c["ft_quantization"]),
        _imperfection(side, "delay", c["ft_delay_ticks"]))]


#: Preset name → function of the seed returning its imperfections (start 0, to the end).
PRESETS = {"ideal": lambda seed: [], "coman": _coman_preset}
#: Preset name → the IMU latency (ticks) its documentation states: what the robot's software
#: knows and the IMU latency compensation (an extension) compensates by default.
PRESET_IMU_LATENCY_TICKS = {"ideal": 0, "coman": COMAN_SENSING["imu_delay_ticks"]}


@dataclasses.dataclass
class SensingParams(Config):
    """The scenario's ``sensing`` section (DESIGN.md §7).

    Attributes:
        preset: ``ideal`` (the default: the truth, on time) or ``coman`` (the robot's sensors:
            noise, resolution, range and rate from their datasheets, :data:`PRESETS`).
        seed: the seed of the sensor noise (an integer ≥ 0): a seed reproduces a run exactly.
        faults: timed faults added to the preset's imperfections (:class:`SensorFault`).
    """

    VALIDATE_ON_INIT = False  # a scenario section: checked with its path
    PREFIX = "sensing"

    preset: str = Field("ideal", choices=PRESET_NAMES)
    seed: int = Field(0, "", f"[0, {2**31 - 1}]")
    faults: typing.List[SensorFault] = Field([])

    def _CheckConsistency(self, prefix: str):
        """The delays of each channel add up to at most the delay line's length."""
        faults = self.effective_faults()
        for channel in RAW_SLICES:  # delays that act together add up: the sum must fit
            total = sum(int(f.axis_values()[0]) for f in faults
                        if f.channel == channel and f.kind == "delay")
            if total > MAX_DELAY_TICKS:
                raise ValueError(f"{prefix}.faults: the delays on channel {channel!r} add up to "
                                 f"{total} ticks: accepted range [0, {MAX_DELAY_TICKS}] ticks "
                                 "(the preset's latency included)")

    def is_ideal(self) -> bool:
        """True when the sensors report the truth: the faults block is left out."""
        return not self.effective_faults()

    def effective_faults(self) -> list:
        """The preset's imperfections followed by the scenario's faults."""
        return list(PRESETS[self.preset](self.seed)) + list(self.faults)


class SensorFaults(LeafSystem):
    """The raw measurements as the robot's sensors give them: imperfections and timed faults.

    Ports:
        input ``raw_truth`` (42): the ideal raw measurements (:data:`RAW_CHANNELS`), from
            ``ComanSensors.raw_truth``.
        input ``unit_noise`` (84): independent standard-normal samples, new each tick (a
            Gaussian :class:`~pydrake.systems.primitives.RandomSource`): the first 42 drive the
            white noise, the last 42 the drift's random walk.
        output ``raw_measured`` (42): the measurements, to ``ComanSensors.raw_measured``.

    State (one discrete group): the drift (42), the last output (42, for ``stuck``), then the
    last ``max_delay`` sensed vectors (42 each, newest first), updated once per control tick.
    The output is recomputed from the inputs, the state and the time (direct feedthrough).

    Args:
        faults: the imperfections and faults (:meth:`SensingParams.effective_faults`).
        period_s: the control period (s): the tick of the delays and of the drift.
    """

    def __init__(self, faults, period_s: float = 0.001):
        LeafSystem.__init__(self)
        self._period_s = CheckPeriod(period_s)
        self._faults = [dataclasses.replace(f) for f in faults]
        for i, fault in enumerate(self._faults):
            fault.validate(f"faults[{i}]")
        n = RAW_SIZE
        self._kinds = {k: [(f, RAW_SLICES[f.channel], f.axis_values())
                           for f in self._faults if f.kind == k] for k in FAULT_KINDS}
        self._delays = [(f, s, int(v[0])) for f, s, v in self._kinds["delay"]]
        # The longest delay a channel can have: all of its delays acting at once.
        self._max_delay = max([sum(d for f, _, d in self._delays if f.channel == channel)
                               for channel in RAW_SLICES], default=0)
        self._truth = self.DeclareVectorInputPort("raw_truth", n)
        self._noise = self.DeclareVectorInputPort("unit_noise", 2 * n)
        size = 2 * n + n * self._max_delay
        self._state = self.DeclareDiscreteState(size)
        self._measured = self.DeclareVectorOutputPort(
            "raw_measured", n, self._calc_output,
            prerequisites_of_calc={self.all_sources_ticket()})
        self.DeclarePeriodicDiscreteUpdateEvent(self._period_s, 0.0, self._update)
        if self._max_delay:  # the delay line starts full of the initial measurement
            self.DeclareInitializationDiscreteUpdateEvent(self._initialize)

    def state_names(self) -> tuple:
        """Names of the discrete state entries."""
        names = [f"drift_{i}" for i in range(RAW_SIZE)] + [f"last_{i}" for i in range(RAW_SIZE)]
        for d in range(self._max_delay):
            names += [f"delayed_{d + 1}_{i}" for i in range(RAW_SIZE)]
        return tuple(names)

    def faults(self) -> list:
        """The faults this block applies (copies)."""
        return [dataclasses.replace(f) for f in self._faults]

    def _sensed(self, t, x, truth, noise):
        """Y before the delay: truth + bias + drift + noise + spike, saturated, quantised."""
        n = RAW_SIZE
        y = truth + x[:n]  # the drift (zero where no drift acts)
        for f, s, v in self._kinds["bias"]:
            if f.active(t):
                y[s] += v
        for f, s, v in self._kinds["noise"]:
            if f.active(t):
                y[s] += v * noise[s]
        for f, s, v in self._kinds["spike"]:
            if f.active(t):
                y[s] += v
        for f, s, v in self._kinds["saturation"]:
            if f.active(t):
                limit = np.where(v > 0.0, v, np.inf)
                y[s] = np.clip(y[s], -limit, limit)
        for f, s, v in self._kinds["quantization"]:
            if f.active(t):
                step = np.where(v > 0.0, v, 1.0)
                y[s] = np.where(v > 0.0, step * np.round(y[s] / step), y[s])
        return y

    def _output(self, context):
        t = context.get_time()
        x = context.get_discrete_state(self._state).get_value()
        truth = self._truth.Eval(context)
        noise = self._noise.Eval(context)
        n = RAW_SIZE
        y = self._sensed(t, x, truth, noise)
        delays = {}  # channel → (slice, the sum of its active delays, ticks)
        for f, s, d in self._delays:
            if d > 0 and f.active(t):
                delays[f.channel] = (s, delays.get(f.channel, (s, 0))[1] + d)
        for s, d in delays.values():
            # delayed_k holds the sensed vector of k ticks ago (k = 1 newest).
            a = 2 * n + (d - 1) * n
            y[s] = x[a + s.start:a + s.stop]
        for f, s, _ in self._kinds["stuck"]:
            if f.active(t):
                y[s] = x[n + s.start:n + s.stop]
        for f, s, _ in self._kinds["dropout"]:
            if f.active(t):
                y[s] = np.nan
        return y

    def _initialize(self, context, discrete_state):
        n = RAW_SIZE
        x = np.array(context.get_discrete_state(self._state).get_value(), copy=True)
        sensed = self._sensed(context.get_time(), x, self._truth.Eval(context),
                              self._noise.Eval(context))
        x[n:2 * n] = sensed
        x[2 * n:] = np.tile(sensed, self._max_delay)
        discrete_state.set_value(self._state, x)

    def _calc_output(self, context, output: BasicVector):
        output.SetFromVector(self._output(context))

    def _update(self, context, discrete_state):
        """Once per tick: the drift steps (random walk), the last output and the sensed vector
        enter the state (the values of the tick that ends).
        """
        t = context.get_time()
        n = RAW_SIZE
        x = np.array(context.get_discrete_state(self._state).get_value(), copy=True)
        noise = self._noise.Eval(context)
        truth = self._truth.Eval(context)
        new = x.copy()
        # The output the controller read over the tick that ends (the stuck value); a NaN
        # entry (dropout) keeps the value before it, so the state stays finite.
        out = self._measured.Eval(context)  # the cached reading of this tick
        new[n:2 * n] = np.where(np.isfinite(out), out, x[n:2 * n])
        if self._max_delay:
            sensed = self._sensed(t, x, truth, noise)
            new[3 * n:] = x[2 * n:2 * n + (self._max_delay - 1) * n]
            new[2 * n:3 * n] = sensed
        step = math.sqrt(self._period_s)
        for f, s, v in self._kinds["drift"]:
            if f.active(t):
                new[s] += v * step * noise[n + s.start:n + s.stop]  # σ·√T·N(0, 1) per tick
        discrete_state.set_value(self._state, new)


def SeedSensingNoise(diagram, context, seed: int):
    """Seeds the sensor noise source of ``diagram`` (``sensing_noise``) in ``context``; does
    nothing in a diagram without one (ideal sensing).
    """
    if not diagram.HasSubsystemNamed("sensing_noise"):
        return
    source = diagram.GetSubsystemByName("sensing_noise")
    source.SetRandomContext(source.GetMyMutableContextFromRoot(context),
                            RandomGenerator(int(seed)))


__all__ = ["COMAN_SENSING", "FAULT_KINDS", "MAX_DELAY_TICKS", "PRESETS", "PRESET_IMU_LATENCY_TICKS",
           "PRESET_NAMES", "RAW_CHANNELS",
           "RAW_SIZE", "RAW_SLICES", "SeedSensingNoise", "SensingParams", "SensorFault",
           "SensorFaults"]
