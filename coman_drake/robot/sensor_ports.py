"""The outputs of the robot's sensors (``robot.sensors.ComanSensors``): their names and sizes in
the order of the block's tick vectors, and the groups computed together (the closed loop reads
each group through one C++ Demultiplexer, so a tick crosses into Python once per group).
"""


#: (name, size) of every output, in the order of the internal tick vector.
SENSOR_OUTPUTS = (
    ("imu_rpy", 3), ("imu_angular_velocity", 3), ("joint_state", 24),
    ("foot_orientation_l", 4), ("foot_orientation_r", 4),
    ("sole_position_l", 3), ("sole_position_r", 3),
    ("cop_l", 2), ("cop_r", 2), ("force_z_l", 1), ("force_z_r", 1),
    ("wrench_l", 6), ("wrench_r", 6), ("sensor_position_l", 3), ("sensor_position_r", 3),
    ("support_pose_in_waist", 7), ("com_B", 3),
    ("true_platform_angles", 2), ("true_com_W", 3), ("true_com_B", 3), ("true_torso_tilt", 1),
    ("true_sole_pose_l_W", 7), ("true_sole_pose_r_W", 7), ("true_foot_tilt", 2),
    ("true_platform_pose_W", 7),
)
#: Outputs expressed in Σ_B (they depend on how Σ_B is oriented, see ``support_from_estimate``).
SUPPORT_OUTPUTS = ("sensor_position_l", "sensor_position_r", "support_pose_in_waist", "com_B")
#: Outputs computed from the sampled F/T state (the rest come from the current kinematics).
FORCE_OUTPUTS = ("cop_l", "cop_r", "force_z_l", "force_z_r", "wrench_l", "wrench_r")
#: Outputs the float path computes in their own port calc, only when read (the closed loop
#: reads neither).
_ON_DEMAND_OUTPUTS = ("imu_angular_velocity", "support_pose_in_waist")
#: Ground-truth outputs, computed in their own cache entry (only when someone reads them).
TRUTH_OUTPUTS = ("true_platform_angles", "true_com_W", "true_com_B", "true_torso_tilt",
                 "true_sole_pose_l_W", "true_sole_pose_r_W", "true_foot_tilt",
                 "true_platform_pose_W")


def _Group(name: str) -> str:
    """The cache group an output is computed in (see ``SENSOR_GROUPS``)."""
    if name in SUPPORT_OUTPUTS:
        return "support"
    if name in TRUTH_OUTPUTS:
        return "truth"
    if name in ("wrench_l", "wrench_r"):
        return "wrenches"
    if name in FORCE_OUTPUTS:
        return "forces"
    return "kin"


#: Group output ports (``group_<group>``): the outputs computed together, stacked in this order
#: (every output but the two on-demand ones). The diagram reads them through C++
#: Demultiplexers, so a tick crosses into Python once per group, not once per output.
SENSOR_GROUPS = {g: tuple((n, k) for n, k in SENSOR_OUTPUTS
                          if _Group(n) == g and n not in _ON_DEMAND_OUTPUTS)
                 for g in ("kin", "support", "forces", "wrenches", "truth")}


__all__ = ["FORCE_OUTPUTS", "SENSOR_GROUPS", "SENSOR_OUTPUTS", "SUPPORT_OUTPUTS", "TRUTH_OUTPUTS"]
