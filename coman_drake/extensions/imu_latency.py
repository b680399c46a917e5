"""IMU latency compensation: the late IMU attitude brought up to date by leg odometry (ours).

What it changes. The robot's IMU reports the waist's attitude a few ticks late (the ``coman``
sensing preset: 3 ticks, from the driver's 333 Hz serial stream). The sensors, given this
strategy, keep each foot's orientation in the waist frame from the joint encoders over those
ticks; a foot at rest in W fixes R_WFt, so

    R_WWaist(t) = R_WWaist(t − n) · R_WaistFt(t − n) · R_WaistFt(t)ᵀ                     (L1)

and every kinematic output (α_f of eq. 16, Σ_B, the COM) is computed from the attitude that L1
brings up to date. Each foot gives such a correction, weighted by its normal force (a swinging
foot does not count); the blend is projected back onto a rotation (SVD).

Why. A late attitude enters α_f (eq. 14) and Σ_B directly; uncompensated, the 3-tick latency of
the robot's IMU turned into estimate error and torso motion in the sensing runs, and with it the
torso of exp4 stays within 0.1° of an on-time IMU's run (docs: extensions/imu-latency).

Where it acts: inside the sensors (``robot.sensors.ComanSensors``, given this object), with
realistic sensing only (ideal sensing has no latency: the plant is read directly). A latency
added as a sensor fault is unknown to the robot's software and not compensated.
"""

import dataclasses
import math
import typing

import numpy as np

from coman_drake._internal.config import Config, Field
from coman_drake.extensions.base import Extension
from coman_drake.robot.sensor_faults import MAX_DELAY_TICKS, PRESET_IMU_LATENCY_TICKS


@dataclasses.dataclass
class ImuLatencyParams(Config):
    """Settings of the IMU latency compensation (``controller.imu_latency_compensation``).

    Attributes:
        ticks: the IMU latency the robot's software knows and compensates, control ticks; None
            (the default): the sensing preset's documented latency (``coman``: 3; ``ideal``: 0).
    """

    ticks: typing.Optional[int] = Field(None, "ticks", f"[0, {MAX_DELAY_TICKS}]")


def CompensatedTicks(params: ImuLatencyParams, sensing) -> int:
    """The latency compensated (ticks): ``params.ticks``, or the preset's; 0 with ideal
    sensing (the sensors then read the plant itself).
    """
    if sensing.is_ideal():
        return 0
    if params.ticks is not None:
        return int(params.ticks)
    return PRESET_IMU_LATENCY_TICKS[sensing.preset]


def LatencyTurn(M_WWaist, M_WFt, history, fz_l, fz_r, force_min_N=10.0):
    """The rotation Δ (3×3, in W) of eq. L1 that brings a late IMU attitude up to date.

    The IMU reports R_WWaist(t − n); ``history`` holds the rows of R_WaistFt(t − n), left then
    right. Each foot's correction is weighted by its normal force ``fz_l``, ``fz_r`` (N; with
    less than ``force_min_N`` in all, both count equally); the blend is projected back onto a
    rotation (SVD). Returned in W about the waist: Δ = R_WWaist(t − n) · ΔR · R_WWaist(t − n)ᵀ,
    so the up-to-date kinematics are the late ones turned by Δ about the waist origin
    (:func:`TurnAboutWaist`). ``M_WWaist`` and ``M_WFt`` are poses as 3 rows [R | p] computed
    with the late attitude.
    """
    R_W = np.array(M_WWaist)[:, :3]
    weights = [max(f, 0.0) if math.isfinite(f) else 0.0 for f in (fz_l, fz_r)]
    if sum(weights) < force_min_N:
        weights = [1.0, 1.0]
    blend = np.zeros((3, 3))
    for k, (M, w) in enumerate(zip(M_WFt, weights)):
        R_now = R_W.T @ np.array(M)[:, :3]  # R_WaistFt(t)
        R_old = np.asarray(history[9 * k:9 * k + 9]).reshape(3, 3)
        blend += w * (R_old @ R_now.T)
    u, _, vt = np.linalg.svd(blend)
    turn = u @ vt
    if np.linalg.det(turn) < 0.0:  # (never for a blend of near-identity rotations)
        turn = u @ np.diag([1.0, 1.0, -1.0]) @ vt
    return R_W @ turn @ R_W.T


def TurnAboutWaist(turn, M_WWaist, M_WFt, com_W):
    """The poses (3 rows [R | p]) and the COM (3), turned by ``turn`` about the waist origin."""
    p_w = np.array([row[3] for row in M_WWaist])

    def pose(M):
        M = np.array(M)
        return np.hstack([turn @ M[:, :3], (p_w + turn @ (M[:, 3] - p_w))[:, None]]).tolist()

    com = (p_w + turn @ (np.asarray(com_W) - p_w)).tolist()
    return pose(M_WWaist), [pose(M) for M in M_WFt], com


class ImuLatencyCompensation:
    """The strategy the sensors are given: eq. L1 over ``ticks`` control ticks.

    Args:
        ticks: the latency compensated, control ticks (≥ 1).
    """

    def __init__(self, ticks: int):
        if isinstance(ticks, bool) or not isinstance(ticks, (int, np.integer)) or \
                not 1 <= ticks <= MAX_DELAY_TICKS:
            raise ValueError(f"ImuLatencyCompensation.ticks = {ticks!r}: accepted an integer in "
                             f"[1, {MAX_DELAY_TICKS}]")
        self.ticks = int(ticks)

    def Turn(self, M_WWaist, M_WFt, com_W, history, fz_l, fz_r):
        """The kinematics (waist and plate poses as rows [R | p], the COM) brought up to date;
        ``history``: the foot orientations in the waist frame ``ticks`` ticks ago (18 rows).
        """
        turn = LatencyTurn(M_WWaist, M_WFt, history, fz_l, fz_r)
        return TurnAboutWaist(turn, M_WWaist, M_WFt, com_W)


class ImuLatencyExtension(Extension):
    """The IMU latency compensation as an extension: the sensors' ``imu_latency``."""

    NAME = "imu_latency_compensation"
    SETTINGS = ImuLatencyParams

    def SensorStrategies(self, scenario) -> dict:
        """Eq. L1 over the latency compensated, where the sensing has one."""
        ticks = CompensatedTicks(self.settings, scenario.sensing)
        return {"imu_latency": ImuLatencyCompensation(ticks)} if ticks > 0 else {}


__all__ = ["CompensatedTicks", "ImuLatencyCompensation", "ImuLatencyExtension",
           "ImuLatencyParams", "LatencyTurn", "TurnAboutWaist"]
