"""The DCM stabiliser as a stabiliser kind (``controller.kind: dcm``): a LIPM/DCM stabiliser with
whole-body admittance through the feet, after Caron, Kheddar and Tempier (ICRA 2019) and the
``LIPMStabilizer`` of mc_rtc, on COMAN's position-controlled series-elastic joints.

The loop, each block a LeafSystem at the control period:

    sensors → DcmEstimator (c, ċ, ξ in G; measured ZMP) → DcmFeedback (desired ZMP)
            → WrenchDistribution (forces and COPs per foot)
            → FootDamping (ankle offsets) and ForceDifferenceControl (foot heights)
    sensors → SupportTargets (COM above the support centre, torso upright, in Σ_B; ξ_d)
    → ComInverseKinematics (the paper's) → + ankle offsets → the SEA's references.

It gets the slope through the IMU and the legs' kinematics (the support's tilt from gravity,
R_BG), not through an estimator; it complies at the ankles through foot damping. The paper's
extensions do not apply to it (``controller.extensions`` is not read).

Defaults (``DcmParams``; decision record 0032). The published HRP-4 values — the HRP-4
configuration of Caron's ``lipm_walking_controller`` (ICRA 2019): DCM gains prop 5 /s and
integral 10 /s with a 10 s integrator time constant, CoP admittance 0.01 rad/(s·N·m), dfz
admittance 1e-4 m/(N·s), COM height 0.78 m; mc_rtc's foot-damping rate limit 0.3 rad/s;
HRP-4's mass 39 kg (Kaneko et al., IROS 2011) — scaled to COMAN by Froude similarity (the
same g; lengths by h = 0.3497 m / 0.78 m, masses by 15.95 kg / 39 kg, times by √ of the
length ratio, 0.670): k_ξ = prop/ω_HRP4 = 1.41 (dimensionless, the same on both robots);
τ_i = 10 s × 0.670 = 6.7 s; k_i = integral/(ω τ_i) = 0.42 /s; foot damping K = admittance ×
the double-support load per foot, 1.91 rad/(m·s) on HRP-4, × (length ratio)^-1.5 = 6.4
rad/(m·s); rate limit 0.3 / 0.670 = 0.45 rad/s; K_z = 1e-4 × √0.448 × 39/15.95 = 1.64e-4
m/(N·s). The two gains with the most effect, k_ξ and K, were then chosen on a training set of
standing cases that are none of the experiments', sweeps' or COMTEST's
(``runs/sweeps/stabilizer_training.yaml``), a factor of two either side of these values, after
the full loop's linearisation found every candidate stable; the sag offset on or off on the same
set (``stabilizer_training_sag.yaml``).
"""

import dataclasses
import typing

import numpy as np
from pydrake.systems.primitives import Adder, ConstantVectorSource, Demultiplexer, Multiplexer

from coman_drake._internal.config import Config, Field
from coman_drake.controllers.dcm.distribution import WrenchDistribution
from coman_drake.controllers.dcm.estimator import DcmEstimator, DcmEstimatorParams
from coman_drake.controllers.dcm.feedback import DcmFeedback, DcmFeedbackParams
from coman_drake.controllers.dcm.foot_control import (
    FootDamping,
    FootDampingParams,
    ForceDifferenceControl,
    ForceDifferenceParams,
)
from coman_drake.controllers.dcm.targets import SupportTargets
from coman_drake.controllers.interface import Stabilizer
from coman_drake.extensions.sag_compensation import SagCompensation, SagTableSpec
from coman_drake.robot.model import (
    LEG_JOINT_NAMES,
    SOLE_X_RANGE_M,
    SOLE_Y_RANGE_M,
    MakeComanPlant,
)
from coman_drake.robot.sway import AnkleInSole

#: The joints foot damping turns, in its output's order.
ANKLE_JOINTS = ("LAnkLat", "LAnkSag", "RAnkLat", "RAnkSag")


@dataclasses.dataclass
class DcmParams(Config):
    """The DCM stabiliser's parameters (``controller.params`` of kind ``dcm``).

    Attributes:
        com_height_m: H, the COM target's height above the support centre and the LIPM's
            height (ω = √(g/H)), m; None: the model's standing COM height above Σ_B.
        observer_bandwidth_hz: the COM velocity observer's error poles, Hz.
        dcm_gain: k_ξ, the DCM error's gain beyond 1 (dimensionless).
        integral_gain_per_s: k_i, the DCM integral's gain, 1/s.
        integrator_time_constant_s: τ_i, the DCM integral's leak, s.
        support_margin_m: the desired ZMP's margin inside the support box, m.
        cop_gain_rad_per_m_s: foot damping's K, rad/(m·s), [sagittal, lateral].
        damping_velocity_max_rad_s: foot damping's rate limit, rad/s.
        damping_time_constant_s: foot damping's leak, s.
        force_difference_gain_m_per_N_s: K_z, m/(N·s).
        force_difference_time_constant_s: τ_z, s.
        force_difference_height_max_m: the largest foot height difference, m.
        force_min_N: a foot's COP is trusted above this normal force, N.
        sag_compensation: add the flat-ground sag offset to the references (the shared block
            of the paper's stabiliser's sag compensation, ``SagCompensation``: references
            standing_q + Δ hold standing_q statically under the robot's weight on the SEA).
    """

    com_height_m: typing.Optional[float] = Field(None, "m", "(0.1, 1]")
    observer_bandwidth_hz: float = Field(4.0, "Hz", "(0, 100]")
    dcm_gain: float = Field(1.41, "", "(0, 20]")
    integral_gain_per_s: float = Field(0.42, "1/s", "[0, 50]")
    integrator_time_constant_s: float = Field(6.7, "s", "(0, 1000]")
    support_margin_m: float = Field(0.01, "m", "[0, 0.05]")
    cop_gain_rad_per_m_s: list[float] = Field([6.4, 6.4], "rad/(m·s)", "[0, 100]", size=2)
    damping_velocity_max_rad_s: float = Field(0.45, "rad/s", "(0, 5]")
    damping_time_constant_s: float = Field(1.0, "s", "(0, 100]")
    force_difference_gain_m_per_N_s: float = Field(1.64e-4, "m/(N·s)", "[0, 0.01]")
    force_difference_time_constant_s: float = Field(1.0, "s", "(0, 100]")
    force_difference_height_max_m: float = Field(0.02, "m", "(0, 0.1]")
    force_min_N: float = Field(20.0, "N", "[0, 500]")
    sag_compensation: bool = Field(False)


class DcmStabilizer(Stabilizer):
    """The kind ``dcm`` (module docstring)."""

    NAME = "dcm"
    Params = DcmParams
    WHY_NOT_WALKING = ("the walking pattern plans joint-space support phases and sole poses, not "
                       "the ZMP and DCM references this stabiliser tracks")
    DIAGNOSTICS = (("dcm_estimator", "dcm_G"), ("dcm_estimator", "zmp_G"),
                   ("dcm_feedback", "zmp_desired_G"), ("dcm_feedback", "zmp_clamped"),
                   ("foot_damping", "ankle_offsets"),
                   ("force_difference", "foot_height_offsets"), ("com_ik", "ik_residual"))

    def Build(self, loop, params):
        """Adds the blocks (module docstring); returns the references' port."""
        connect, sensor = loop.builder.Connect, loop.Sensor
        # the controller's model of the robot simulated (nominal masses, arms at the named pose)
        model = MakeComanPlant(model=loop.start.model)
        robot = model.GetModelInstanceByName("coman")
        ankles = AnkleInSole(model, robot)
        height = loop.start.com_height_m if params.com_height_m is None else params.com_height_m
        mass = sum(model.get_body(i).default_mass() for i in model.GetBodyIndices(robot))
        est = loop.AddSystem("dcm_estimator", DcmEstimator(DcmEstimatorParams(
            com_height_m=height, observer_bandwidth_hz=params.observer_bandwidth_hz,
            force_min_N=params.force_min_N), loop.period_s, ankles))
        for i in range(est.num_input_ports()):
            name = est.get_input_port(i).get_name()
            connect(sensor(name), est.get_input_port(i))
        targets = loop.AddSystem("support_targets", SupportTargets(
            height, loop.start.foot_poses, ankles))
        connect(sensor("imu_rpy"), targets.GetInputPort("imu_rpy"))
        connect(sensor("support_pose_in_waist"), targets.GetInputPort("support_pose_in_waist"))
        fb = loop.AddSystem("dcm_feedback", DcmFeedback(DcmFeedbackParams(
            dcm_gain=params.dcm_gain, integral_gain_per_s=params.integral_gain_per_s,
            integrator_time_constant_s=params.integrator_time_constant_s,
            support_margin_m=params.support_margin_m), loop.period_s, SOLE_X_RANGE_M,
            SOLE_Y_RANGE_M))
        connect(est.GetOutputPort("dcm_G"), fb.GetInputPort("dcm_G"))
        connect(targets.GetOutputPort("dcm_target_G"), fb.GetInputPort("dcm_target_G"))
        connect(est.GetOutputPort("ankles_G"), fb.GetInputPort("ankles_G"))
        share = loop.AddSystem("wrench_distribution", WrenchDistribution(
            mass, SOLE_X_RANGE_M, SOLE_Y_RANGE_M))
        connect(fb.GetOutputPort("zmp_desired_G"), share.GetInputPort("zmp_desired_G"))
        connect(est.GetOutputPort("ankles_G"), share.GetInputPort("ankles_G"))
        damping = self._AddFootControl(loop, params, share, targets)
        ik = loop.AddComIk(targets.GetOutputPort("com_position"),
                           targets.GetOutputPort("torso_orientation"),
                           [targets.GetOutputPort("foot_pose_l"),
                            targets.GetOutputPort("foot_pose_r")])
        return self._AddAnkleOffsets(loop, ik, damping, self._SagOffset(loop, params))

    def _SagOffset(self, loop, params):
        """The flat-ground sag offset (12, rad), or None without ``sag_compensation``."""
        if not params.sag_compensation:
            return None
        return SagCompensation(loop.start.standing_q,
                               SagTableSpec(loop.joint_stiffness_Nm_per_rad, slope_range_deg=0.0))

    def ReferenceAtRest(self, loop, params):
        """The standing pose, plus the sag offset when it is on."""
        sag = self._SagOffset(loop, params)
        rest = np.asarray(loop.start.standing_q, dtype=float)
        return rest if sag is None else rest + sag

    def _AddFootControl(self, loop, params, share, targets):
        connect, sensor = loop.builder.Connect, loop.Sensor
        damping = loop.AddSystem("foot_damping", FootDamping(FootDampingParams(
            cop_gain_rad_per_m_s=list(params.cop_gain_rad_per_m_s),
            velocity_max_rad_s=params.damping_velocity_max_rad_s,
            leak_time_constant_s=params.damping_time_constant_s,
            force_min_N=params.force_min_N), loop.period_s))
        for side in "lr":
            connect(share.GetOutputPort(f"cop_desired_{side}"),
                    damping.GetInputPort(f"cop_desired_{side}"))
            connect(sensor(f"cop_{side}"), damping.GetInputPort(f"cop_{side}"))
            connect(sensor(f"force_z_{side}"), damping.GetInputPort(f"force_z_{side}"))
        forces = loop.AddSystem("force_difference", ForceDifferenceControl(ForceDifferenceParams(
            gain_m_per_N_s=params.force_difference_gain_m_per_N_s,
            leak_time_constant_s=params.force_difference_time_constant_s,
            height_max_m=params.force_difference_height_max_m), loop.period_s))
        connect(share.GetOutputPort("force_z_desired"), forces.GetInputPort("force_z_desired"))
        for side in "lr":
            connect(sensor(f"force_z_{side}"), forces.GetInputPort(f"force_z_{side}"))
        connect(forces.GetOutputPort("foot_height_offsets"),
                targets.GetInputPort("foot_height_offsets"))
        return damping

    def _AddAnkleOffsets(self, loop, ik, damping, sag=None):
        """The IK's references plus foot damping's ankle offsets (and the sag offset, when on;
        C++ plumbing).
        """
        split = loop.AddSystem("ankle_offsets_split", Demultiplexer(4, 1))
        loop.builder.Connect(damping.GetOutputPort("ankle_offsets"), split.get_input_port())
        zero = [None] * len(LEG_JOINT_NAMES)
        for k, name in enumerate(ANKLE_JOINTS):
            zero[LEG_JOINT_NAMES.index(name)] = k
        # a 12-vector with the 4 offsets in their joints' places, zeros elsewhere
        nothing = loop.AddSystem("no_offset", ConstantVectorSource(np.zeros(1)))
        stack = loop.AddSystem("ankle_offsets_12", Multiplexer(len(LEG_JOINT_NAMES)))
        for i, k in enumerate(zero):
            source = nothing.get_output_port() if k is None else split.get_output_port(k)
            loop.builder.Connect(source, stack.get_input_port(i))
        total = loop.AddSystem("references", Adder(2 if sag is None else 3,
                                                   len(LEG_JOINT_NAMES)))
        loop.builder.Connect(ik.GetOutputPort("joint_position_reference"),
                             total.get_input_port(0))
        loop.builder.Connect(stack.get_output_port(), total.get_input_port(1))
        if sag is not None:
            offset = loop.AddSystem("sag_offset", ConstantVectorSource(sag))
            loop.builder.Connect(offset.get_output_port(), total.get_input_port(2))
        return total.get_output_port()


__all__ = ["ANKLE_JOINTS", "DcmParams", "DcmStabilizer"]
