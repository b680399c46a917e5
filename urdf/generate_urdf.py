#!/usr/bin/env python3
"""Writes coman_lower_body.urdf, coman_whole_body.urdf, tilting_platform.urdf and impact_pendulum.urdf.

Every number comes from ``shared/coman_facts.md`` (source keys URDF, RBT, P16 there), from the
URDF source's arm, forearm and hand files (cited where used), or is a modelling assumption named
in ``urdf/README.md``. Run ``python urdf/generate_urdf.py`` after editing a number;
``python urdf/generate_urdf.py --check`` (run by ``tests/robot/test_model.py``) checks that the
committed files match this script.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent

# --- coman_facts.md §2: masses [kg], COM [m] in the link frame, inertia about the COM [kg m^2]
# (right-side links; the left mirrors y -> -y and flips Ixy, Iyz). Source: URDF.
# Tuple: mass, com, (ixx, iyy, izz, ixy, ixz, iyz)
LINKS_RIGHT = {
    "HipMot": (0.8925823, (-0.000327, -0.023587, -0.000265),
               (4.7672e-4, 5.4580e-4, 5.1269e-4, 0.0, 0.0, 0.0)),
    "ThighUpLeg": (1.0246101, (0.001259, -0.016896, -0.058903),
                   (9.1657e-4, 1.04850e-3, 6.8637e-4, 0.0, 0.0, 2.55e-5)),
    "ThighLowLeg": (1.7001134, (0.000987, 0.000670, -0.075717),
                    (3.8980e-3, 3.9361e-3, 9.0219e-4, 0.0, 0.0, 4.52e-5)),
    "LowLeg": (1.4098179, (0.002461, -0.005310, -0.085989),
               (4.0604e-3, 4.0057e-3, 1.2414e-3, 0.0, 0.0, 5.190e-4)),
    "Footmot": (0.7299213, (0.000881, -0.000922, 0.000230),
                (3.2034e-4, 3.6584e-4, 3.6065e-4, 0.0, 0.0, 0.0)),
    "Foot": (0.6664668, (0.009692, -0.009046, -0.043062),
             (1.2945e-3, 1.5852e-3, 1.3327e-3, -9.24e-5, 2.008e-4, 2.760e-4)),
}
# Pelvis and the two waist-module links lumped onto it at q_waist = 0 (coman_facts.md §1-2).
WAIST_PARTS = [
    # mass, COM in the Waist frame, inertia about own COM (link axes = Waist axes, rpy = 0)
    (1.8008695, (-0.026391, -0.000582, 0.052632), (5.1033e-3, 6.2416e-3, 2.4518e-3, 0.0, 1.6921e-3, 0.0)),
    # DWL: joint origin (0.020281504, 0, 0.11912053) + COM (0.000430, -0.009765, 0.033011)
    (0.5458877, (0.020281504 + 0.000430, -0.009765, 0.11912053 + 0.033011),
     (9.7127e-4, 7.4687e-4, 6.2196e-4, 0.0, 0.0, -1.745e-4)),
    # DWS: same origin as DWL (WaistSag origin 0) + COM (-0.002127, 0.003358, -0.001008)
    (0.7539840, (0.020281504 - 0.002127, 0.003358, 0.11912053 - 0.001008),
     (3.4093e-4, 3.9582e-4, 3.7450e-4, 0.0, 0.0, 0.0)),
]

# --- coman_facts.md §1: joints (right leg), origin in parent, axis, limits [rad]. Source: URDF.
# name suffix, parent link, child link, origin, axis, (lower, upper)
JOINTS_RIGHT = [
    ("HipSag", "waist", "HipMot", (0.0, -0.023, 0.0), (0, 1, 0), (-1.9199, 0.7854)),
    ("HipLat", "HipMot", "ThighUpLeg", (0.0, -0.0496, 0.0), (1, 0, 0), (-1.0472, 0.4363)),
    ("HipYaw", "ThighUpLeg", "ThighLowLeg", (0.0, 0.0, -0.1024), (0, 0, 1), (-0.8727, 0.8727)),
    ("KneeSag", "ThighLowLeg", "LowLeg", (0.0, 0.0, -0.1234), (0, 1, 0), (-0.1745, 1.9199)),
    ("AnkLat", "LowLeg", "Footmot", (0.0, 0.0, -0.201), (1, 0, 0), (-0.6109, 0.6109)),
    ("AnkSag", "Footmot", "Foot", (0.0, 0.0, 0.0), (0, 1, 0), (-1.2217, 1.2217)),
]
EFFORT_LIMIT_NM = 50.0  # coman_facts.md §1 (URDF, marked "fake"); no datasheet value found
VELOCITY_LIMIT_RADPS = 4.0  # coman_facts.md §1 (URDF)

# --- Foot (coman_facts.md §1 "recommended foot", §4 F/T placement)
ANKLE_TO_SOLE_M = 0.09  # URDF r_sole_joint
ANKLE_TO_FT_M = 0.065  # URDF l/r_leg_ft
SOLE_X_RANGE_M = (-0.06, 0.13)  # P16 19 cm foot, RBT contact grid
SOLE_HALF_WIDTH_M = 0.05  # P16 10 cm wide foot
# Assumption (urdf/README.md): the part of the foot below the F/T sensor is a 25 mm sole plate
# of 0.05 kg taken out of the URDF Foot link, so that the link's published total is kept.
SOLE_PLATE_MASS_KG = 0.05
CONTACT_SPHERE_RADIUS_M = 0.004

# Collision box on the front of the pelvis (for the impact pendulum); assumption, README.
WAIST_FRONT_SIZE_M = (0.04, 0.16, 0.10)
WAIST_FRONT_CENTER_M = (0.05, 0.0, 0.05)

# IMU on the pelvis: URDF imu_link position; axes taken aligned with the waist (urdf/README.md).
IMU_POSITION_M = (-0.072, -0.0068, 0.044)


def _inertia_matrix(i):
    ixx, iyy, izz, ixy, ixz, iyz = i
    return np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])


def _mirror(mass, com, inertia):
    ixx, iyy, izz, ixy, ixz, iyz = inertia
    return mass, (com[0], -com[1], com[2]), (ixx, iyy, izz, -ixy, ixz, -iyz)


def _lump(parts):
    """Combines (mass, com, inertia) parts expressed in one frame (parallel-axis theorem)."""
    m = sum(p[0] for p in parts)
    c = sum(p[0] * np.asarray(p[1]) for p in parts) / m
    inertia = np.zeros((3, 3))
    for mi, ci, ii in parts:
        d = np.asarray(ci) - c
        inertia += _inertia_matrix(ii) + mi * (d @ d * np.eye(3) - np.outer(d, d))
    return m, c, inertia


def _split_off(total, part_mass, part_com, part_inertia):
    """Removes a part from a (mass, com, inertia) total: returns the remainder."""
    m, c, i_c = total[0], np.asarray(total[1]), _inertia_matrix(total[2])
    mr = m - part_mass
    cr = (m * c - part_mass * np.asarray(part_com)) / mr
    # I_total about c = I_r about cr + shift + I_part about its com + shift.
    dp = np.asarray(part_com) - c
    dr = cr - c
    i_r = (i_c - _inertia_matrix(part_inertia)
           - part_mass * (dp @ dp * np.eye(3) - np.outer(dp, dp))
           - mr * (dr @ dr * np.eye(3) - np.outer(dr, dr)))
    return mr, cr, i_r


def _box_inertia(m, lx, ly, lz):
    return (m * (ly**2 + lz**2) / 12, m * (lx**2 + lz**2) / 12, m * (lx**2 + ly**2) / 12,
            0.0, 0.0, 0.0)


def _fmt(v):
    return " ".join(f"{x:.9g}" for x in v)


def _revolute_joint(name, parent, child, origin, axis, lower, upper, extra=""):
    """A revolute joint's URDF text (rpy 0; the file's effort and velocity limits)."""
    return (f'  <joint name="{name}" type="revolute">\n'
            f'    <parent link="{parent}"/>\n    <child link="{child}"/>\n'
            f'    <origin xyz="{_fmt(origin)}" rpy="0 0 0"/>\n'
            f'    <axis xyz="{_fmt(axis)}"/>\n'
            f'    <limit lower="{lower}" upper="{upper}" effort="{EFFORT_LIMIT_NM}" '
            f'velocity="{VELOCITY_LIMIT_RADPS}"/>\n' + extra + '  </joint>\n')


def _inertial(mass, com, inertia):
    inertia = _inertia_matrix(inertia) if not isinstance(inertia, np.ndarray) else inertia
    return (f'    <inertial>\n      <origin xyz="{_fmt(com)}" rpy="0 0 0"/>\n'
            f'      <mass value="{mass:.9g}"/>\n'
            f'      <inertia ixx="{inertia[0, 0]:.9g}" ixy="{inertia[0, 1]:.9g}" '
            f'ixz="{inertia[0, 2]:.9g}" iyy="{inertia[1, 1]:.9g}" iyz="{inertia[1, 2]:.9g}" '
            f'izz="{inertia[2, 2]:.9g}"/>\n    </inertial>\n')


def _visual_cylinder(length, radius, xyz, rpy=(0, 0, 0), material="grey"):
    return (f'    <visual>\n      <origin xyz="{_fmt(xyz)}" rpy="{_fmt(rpy)}"/>\n'
            f'      <geometry><cylinder length="{length:.6g}" radius="{radius:.6g}"/></geometry>\n'
            f'      <material name="{material}"/>\n    </visual>\n')


def _visual_box(size, xyz, material="grey"):
    return (f'    <visual>\n      <origin xyz="{_fmt(xyz)}" rpy="0 0 0"/>\n'
            f'      <geometry><box size="{_fmt(size)}"/></geometry>\n'
            f'      <material name="{material}"/>\n    </visual>\n')


def _coman_header(robot_name):
    """The XML declaration, the generated-file note, the ``<robot>`` tag and the materials."""
    return ['<?xml version="1.0"?>\n',
            '<!-- GENERATED by urdf/generate_urdf.py from shared/coman_facts.md; do not edit. -->\n',
            f'<robot name="{robot_name}" xmlns:drake="http://drake.mit.edu">\n',
            '  <material name="grey"><color rgba="0.6 0.6 0.65 1"/></material>\n',
            '  <material name="dark"><color rgba="0.25 0.25 0.3 1"/></material>\n',
            '  <material name="orange"><color rgba="0.9 0.5 0.1 1"/></material>\n']


def _lower_body_elements():
    """The lower body's elements, in file order: the ``waist`` lump (with the pelvis front box and
    the ``imu`` frame), then per leg its links, sole plate (contact spheres), joints, F/T weld,
    ``*_ft`` / ``*_sole`` frames and transmissions. Both COMAN files contain exactly these.
    """
    out = []
    m, c, inertia = _lump(WAIST_PARTS)
    out.append('  <link name="waist">\n' + _inertial(m, c, inertia)
               + _visual_box((0.12, 0.2, 0.1), (-0.02, 0, 0.05), "orange")
               + _visual_box((0.08, 0.12, 0.08), (0.0, 0, 0.15), "orange")
               # Front of the pelvis, where the impact pendulum of Exp. III strikes (assumption).
               + '    <collision name="waist_front">\n'
               f'      <origin xyz="{_fmt(WAIST_FRONT_CENTER_M)}" rpy="0 0 0"/>\n'
               f'      <geometry><box size="{_fmt(WAIST_FRONT_SIZE_M)}"/></geometry>\n'
               '    </collision>\n'
               + '  </link>\n')
    out.append(f'  <frame name="imu" link="waist" xyz="{_fmt(IMU_POSITION_M)}" rpy="0 0 0"/>\n')
    plate_thickness = ANKLE_TO_SOLE_M - ANKLE_TO_FT_M
    sole_len = SOLE_X_RANGE_M[1] - SOLE_X_RANGE_M[0]
    sole_cx = 0.5 * (SOLE_X_RANGE_M[0] + SOLE_X_RANGE_M[1])
    for side, sign in (("L", 1.0), ("R", -1.0)):
        s = side.lower()
        for suffix, (mass, com, inertia) in LINKS_RIGHT.items():
            if side == "L":
                mass, com, inertia = _mirror(mass, com, inertia)
            name = f"{side}{suffix}"
            if suffix == "Foot":
                # Split off the sole plate below the F/T sensor (assumption, README).
                plate_com = (sole_cx, 0.0, -ANKLE_TO_FT_M - 0.5 * plate_thickness)
                plate_i = _box_inertia(SOLE_PLATE_MASS_KG, sole_len, 2 * SOLE_HALF_WIDTH_M,
                                       plate_thickness)
                mass, com, inertia = _split_off((mass, com, inertia), SOLE_PLATE_MASS_KG,
                                                plate_com, plate_i)
            vis = ""
            if suffix == "ThighLowLeg":
                vis = _visual_cylinder(0.20, 0.035, (0, 0, -0.07))
            elif suffix == "ThighUpLeg":
                vis = _visual_cylinder(0.09, 0.035, (0, 0, -0.05), material="dark")
            elif suffix == "LowLeg":
                vis = _visual_cylinder(0.19, 0.03, (0, 0, -0.1))
            elif suffix == "HipMot":
                vis = _visual_cylinder(0.06, 0.035, (0, sign * 0.02, 0), (1.5708, 0, 0), "dark")
            elif suffix == "Footmot":
                vis = _visual_cylinder(0.05, 0.025, (0, 0, 0), (0, 1.5708, 0), "dark")
            elif suffix == "Foot":
                vis = _visual_box((0.06, 0.06, 0.06), (0.0, 0, -0.035), "dark")
            out.append(f'  <link name="{name}">\n' + _inertial(mass, com, inertia) + vis
                       + '  </link>\n')
        # Sole plate below the F/T sensor; its body frame is the sensor frame {s}_ft.
        plate_i = _box_inertia(SOLE_PLATE_MASS_KG, sole_len, 2 * SOLE_HALF_WIDTH_M,
                               plate_thickness)
        plate_z = -0.5 * plate_thickness
        out.append(f'  <link name="{s}_foot_plate">\n'
                   + _inertial(SOLE_PLATE_MASS_KG, (sole_cx, 0, plate_z), plate_i)
                   + _visual_box((sole_len, 2 * SOLE_HALF_WIDTH_M, plate_thickness),
                                 (sole_cx, 0, plate_z), "orange"))
        r = CONTACT_SPHERE_RADIUS_M
        z_sphere = -plate_thickness + r
        k = 0
        for x in SOLE_X_RANGE_M:
            for y in (-SOLE_HALF_WIDTH_M, SOLE_HALF_WIDTH_M):
                k += 1
                out.append(
                    f'    <collision name="{s}_sole_sphere{k}">\n'
                    f'      <origin xyz="{_fmt((x, y, z_sphere))}" rpy="0 0 0"/>\n'
                    f'      <geometry><sphere radius="{r:.6g}"/></geometry>\n'
                    '    </collision>\n')
        out.append('  </link>\n')
        for suffix, parent, child, origin, axis, limits in JOINTS_RIGHT:
            lo, hi = limits
            ox, oy, oz = origin
            if side == "L":
                oy = -oy
                if suffix in ("HipLat",):
                    lo, hi = -hi, -lo  # coman_facts.md §1: L HipLat [-0.4363, 1.0472]
            parent_name = parent if parent == "waist" else f"{side}{parent}"
            out.append(_revolute_joint(f"{side}{suffix}", parent_name, f"{side}{child}",
                                       (ox, oy, oz), axis, lo, hi))
        # The F/T sensor: a weld between the ankle link and the sole plate at the sensor frame.
        out.append(
            f'  <joint name="{s}_ft_weld" type="fixed">\n'
            f'    <parent link="{side}Foot"/>\n    <child link="{s}_foot_plate"/>\n'
            f'    <origin xyz="0 0 {-ANKLE_TO_FT_M}" rpy="0 0 0"/>\n  </joint>\n')
        out.append(f'  <frame name="{s}_ft" link="{s}_foot_plate" xyz="0 0 0" rpy="0 0 0"/>\n')
        out.append(f'  <frame name="{s}_sole" link="{s}_foot_plate" '
                   f'xyz="0 0 {-plate_thickness:.9g}" rpy="0 0 0"/>\n')
        for suffix, *_ in JOINTS_RIGHT:
            out.append(
                f'  <transmission name="{side}{suffix}_tran">\n'
                '    <type>transmission_interface/SimpleTransmission</type>\n'
                f'    <joint name="{side}{suffix}"><hardwareInterface>EffortJointInterface'
                '</hardwareInterface></joint>\n'
                f'    <actuator name="{side}{suffix}_motor"><mechanicalReduction>1'
                '</mechanicalReduction></actuator>\n  </transmission>\n')
    return out


def coman_lower_body_urdf() -> str:
    """Returns the text of coman_lower_body.urdf."""
    return "".join(_coman_header("coman_lower_body") + _lower_body_elements() + ['</robot>\n'])


# --- Upper body of the whole-body file (the robot of P16: 4 DOF per arm, no head modelled).
# Source: URDF parts/torso.urdf.xacro (through coman_facts.md §1-2), parts/arms.urdf.xacro,
# parts/forearms.urdf.xacro, parts/soft_hand.urdf.xacro. Inertia tuples as LINKS_RIGHT.
# DWYTorso, the lumped torso (coman_facts.md §2; products other than Ixz ~0 there).
TORSO_LINK = (6.3617175, (-0.035850, 0.000018, 0.117557),
              (3.4089e-2, 3.0117e-2, 2.5297e-2, 0.0, -7.565e-4, 0.0))
# waist -> DWYTorso weld with the three waist joints at 0: WaistLat origin + WaistSag origin (0)
# + WaistYaw origin (0, 0, 0.0475); every rpy 0 (coman_facts.md §1). The waist lump already holds
# DWL and DWS.
WAIST_TO_TORSO_M = (0.020281504, 0.0, 0.11912053 + 0.0475)
# URDF torso_joint: the ``torso`` frame on DWYTorso, level with the shoulder joints.
TORSO_FRAME_M = (-0.014976504, 0.0, 0.15770847)


def _urdf_inertia(ixx, ixy, ixz, iyy, iyz, izz):
    """An inertia given in the URDF attribute order, as the (ixx, iyy, izz, ixy, ixz, iyz) tuple."""
    return (ixx, iyy, izz, ixy, ixz, iyz)


# Right arm links (URDF arms.urdf.xacro): mass, COM, inertia about the COM.
ARM_LINKS_RIGHT = {
    "Shp": (0.56782202, (0.0099500565, -0.038682024, 1.6446924e-4),
            _urdf_inertia(7.8337456e-4, 1.9035768e-4, -3.0037676e-6, 6.3399921e-4, 4.3840774e-6,
                          0.001008054)),
    "Shr": (0.77683752, (-0.0038936743, 2.2022151e-6, -0.0048616005),
            _urdf_inertia(4.5812904e-4, -2.4111086e-7, 9.2521185e-6, 4.3089204e-4, -4.7216950e-7,
                          3.4174855e-4)),
    "Shy": (1.0462304, (0.0022714213, -0.0071091517, -0.057455221),
            _urdf_inertia(0.0030934574, 6.6702837e-5, 3.0222291e-4, 0.0029181573, -5.2663661e-4,
                          8.0830389e-4)),
    "Elb": (0.63306933, (-6.5553403e-4, -9.3464748e-4, -9.3101289e-4),
            _urdf_inertia(2.2599075e-4, -2.6376470e-7, -9.8007285e-6, 2.7781302e-4, -2.0435288e-6,
                          2.1878992e-4)),
}
# Right arm joints (URDF arms.urdf.xacro): suffix, parent, child, origin, axis, limits [rad].
ARM_JOINTS_RIGHT = [
    ("ShSag", "DWYTorso", "Shp", (-0.014976504, -0.0825, 0.15770847), (0, 1, 0), (-3.4034, 1.6581)),
    ("ShLat", "Shp", "Shr", (0.0, -0.0733, 0.0), (1, 0, 0), (-2.094, 0.31415)),
    ("ShYaw", "Shr", "Shy", (0.0, 0.0, -0.04480847), (0, 0, 1), (-1.5708, 1.5708)),
    ("Elbj", "Shy", "Elb", (0.015, 0.0, -0.13519153), (0, 1, 0), (-2.3562, 0.0)),
]
# The arm joints carry no transmission: the package holds them at 0 (the named pose "arms
# hanging") with servos it adds in code, so the actuators stay the 12 leg joints (README).
ARM_DAMPING_NMS_PER_RAD = 0.0

# Forearm and hand (URDF forearms.urdf.xacro, soft_hand.urdf.xacro): welded at the joints' zero
# (P16's robot has 4 DOF per arm). The source marks these inertias "wrong numbers" (README).
WRJ1_TO_FT_M = 0.0568  # forearms.urdf.xacro Wrj1_to_FT, folded into the offsets below
HAND_LINKS_RIGHT = {
    "Forearm": (0.93351655, (0.0, 0.0, -0.085 + WRJ1_TO_FT_M), (0.001, 0.001, 0.001, 0.0, 0.0, 0.0)),
    "WrMot2": (0.26070556, (0.0, 0.0, 0.0), (1.32e-4, 1.32e-4, 5.213e-5, 0.0, 0.0, 0.0)),
    "WrMot3": (0.054007518, (0.0, 0.0, 0.0), (2.16e-5, 2.16e-5, 2.16e-5, 0.0, 0.0, 0.0)),
    "SoftHand": (0.3, (0.0, 0.0, 0.0), (0.001, 0.001, 0.001, 0.0, 0.0, 0.0)),
}
# Fixed joints: name (side prefix added), parent, child, origin.
HAND_WELDS_RIGHT = [
    ("RForearmPlate", "Elb", "Forearm", (-0.015, 0.0, -0.051 - WRJ1_TO_FT_M)),
    ("RWrj1", "Forearm", "WrMot2", (0.0, 0.0, -0.14368 + WRJ1_TO_FT_M)),
    ("RWrj2", "WrMot2", "WrMot3", (0.0, 0.0, 0.0)),
    ("r_handj", "WrMot3", "SoftHand", (0.0, 0.0, -0.04)),
]

# Visual shapes only (no upper-body collision geometry; README): the source's meshes are not used.
TORSO_VISUAL_BOX_M = ((0.14, 0.18, 0.20), (-0.03, 0.0, 0.08))


def _arm_visual(suffix, sign):
    """A simple visual for one arm link (``sign`` = +1 left, -1 right)."""
    if suffix == "Shp":
        return _visual_cylinder(0.06, 0.03, (0, sign * 0.04, 0), (1.5708, 0, 0), "dark")
    if suffix == "Shr":
        return _visual_cylinder(0.05, 0.03, (0, 0, 0), (0, 1.5708, 0), "dark")
    if suffix == "Shy":
        return _visual_cylinder(0.15, 0.03, (0, 0, -0.065))
    if suffix == "Elb":
        return _visual_cylinder(0.05, 0.025, (0, 0, 0), (1.5708, 0, 0), "dark")
    if suffix == "Forearm":
        return _visual_cylinder(0.18, 0.025, (0, 0, 0.01))
    if suffix == "WrMot2":
        return _visual_cylinder(0.05, 0.02, (0, 0, 0), (1.5708, 0, 0), "dark")
    if suffix == "SoftHand":
        return _visual_box((0.07, 0.07, 0.07), (0, 0, 0), "orange")  # the source's hand box
    return ""


def _upper_body_elements():
    """The whole body's torso, arms, forearms and hands (appended to the lower body)."""
    mass, com, inertia = TORSO_LINK
    size, centre = TORSO_VISUAL_BOX_M
    out = ['  <link name="DWYTorso">\n' + _inertial(mass, com, inertia)
           + _visual_box(size, centre, "orange") + '  </link>\n',
           '  <joint name="waist_torso" type="fixed">\n'
           '    <parent link="waist"/>\n    <child link="DWYTorso"/>\n'
           f'    <origin xyz="{_fmt(WAIST_TO_TORSO_M)}" rpy="0 0 0"/>\n  </joint>\n',
           f'  <frame name="torso" link="DWYTorso" xyz="{_fmt(TORSO_FRAME_M)}" rpy="0 0 0"/>\n']
    for side, sign in (("L", 1.0), ("R", -1.0)):
        links = dict(ARM_LINKS_RIGHT, **HAND_LINKS_RIGHT)
        for suffix, (mass, com, inertia) in links.items():
            if side == "L":
                mass, com, inertia = _mirror(mass, com, inertia)
                # + 0.0 turns a mirrored -0.0 into 0 (written "0", not "-0").
                com, inertia = [x + 0.0 for x in com], [x + 0.0 for x in inertia]
            out.append(f'  <link name="{side}{suffix}">\n' + _inertial(mass, com, inertia)
                       + _arm_visual(suffix, sign) + '  </link>\n')
        for suffix, parent, child, origin, axis, limits in ARM_JOINTS_RIGHT:
            lo, hi = limits
            ox, oy, oz = origin
            if side == "L":
                oy = 0.0 - oy  # mirrored; 0.0 - 0.0 is 0, not -0
                if suffix == "ShLat":
                    lo, hi = -hi, -lo  # URDF: LShLat [-0.31415, 2.094]
            parent_name = parent if parent == "DWYTorso" else f"{side}{parent}"
            out.append(_revolute_joint(
                f"{side}{suffix}", parent_name, f"{side}{child}", (ox, oy, oz), axis, lo, hi,
                f'    <dynamics damping="{ARM_DAMPING_NMS_PER_RAD}"/>\n'))
        for name, parent, child, (ox, oy, oz) in HAND_WELDS_RIGHT:
            if side == "L":
                name = "l" + name[1:] if name.startswith("r_") else "L" + name[1:]
                oy = 0.0 - oy
            out.append(
                f'  <joint name="{name}" type="fixed">\n'
                f'    <parent link="{side}{parent}"/>\n    <child link="{side}{child}"/>\n'
                f'    <origin xyz="{_fmt((ox, oy, oz))}" rpy="0 0 0"/>\n  </joint>\n')
    return out


def coman_whole_body_urdf() -> str:
    """Returns the text of coman_whole_body.urdf: the lower body's elements unchanged, then the
    upper body.
    """
    return "".join(_coman_header("coman_whole_body") + _lower_body_elements()
                   + _upper_body_elements() + ['</robot>\n'])


# --- Tilting platform (DESIGN.md §4): base welded to the world, roll (x) then pitch (y), pivot on
# the plate's top surface. Plate 1.0 x 1.0 x 0.04 m of 20 kg (assumption, README).
PLATE_SIZE_M = (1.0, 1.0, 0.04)
PLATE_MASS_KG = 20.0
ROLL_LINK_MASS_KG = 2.0
PLATFORM_EFFORT_NM = 2000.0


def tilting_platform_urdf() -> str:
    """Returns the text of tilting_platform.urdf."""
    lx, ly, lz = PLATE_SIZE_M
    pi = _box_inertia(PLATE_MASS_KG, lx, ly, lz)
    ri = _box_inertia(ROLL_LINK_MASS_KG, 0.3, 0.05, 0.05)
    return f"""<?xml version="1.0"?>
<!-- GENERATED by urdf/generate_urdf.py; do not edit. -->
<robot name="tilting_platform" xmlns:drake="http://drake.mit.edu">
  <material name="plate"><color rgba="0.55 0.7 0.55 1"/></material>
  <link name="platform_base">
    <visual><origin xyz="0 0 -0.25" rpy="0 0 0"/><geometry><box size="0.2 0.2 0.4"/></geometry>
      <material name="plate"/></visual>
  </link>
  <joint name="platform_base_weld" type="fixed">
    <parent link="world"/><child link="platform_base"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <link name="platform_roll_link">
{_inertial(ROLL_LINK_MASS_KG, (0, 0, 0), ri)}  </link>
  <joint name="platform_roll" type="revolute">
    <parent link="platform_base"/><child link="platform_roll_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="1 0 0"/>
    <limit lower="-0.5236" upper="0.5236" effort="{PLATFORM_EFFORT_NM}" velocity="3"/>
  </joint>
  <link name="platform_plate">
{_inertial(PLATE_MASS_KG, (0, 0, -lz / 2), pi)}    <visual><origin xyz="0 0 {-lz / 2}" rpy="0 0 0"/>
      <geometry><box size="{lx} {ly} {lz}"/></geometry><material name="plate"/></visual>
    <collision name="plate_top"><origin xyz="0 0 {-lz / 2}" rpy="0 0 0"/>
      <geometry><box size="{lx} {ly} {lz}"/></geometry></collision>
  </link>
  <joint name="platform_pitch" type="revolute">
    <parent link="platform_roll_link"/><child link="platform_plate"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-0.5236" upper="0.5236" effort="{PLATFORM_EFFORT_NM}" velocity="3"/>
  </joint>
  <frame name="platform_top" link="platform_plate" xyz="0 0 0" rpy="0 0 0"/>
  <transmission name="platform_roll_tran">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="platform_roll"><hardwareInterface>EffortJointInterface</hardwareInterface></joint>
    <actuator name="platform_roll_motor"/>
  </transmission>
  <transmission name="platform_pitch_tran">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="platform_pitch"><hardwareInterface>EffortJointInterface</hardwareInterface></joint>
    <actuator name="platform_pitch_motor"/>
  </transmission>
</robot>
"""


# --- Impact pendulum (paper Exp. III, coman_facts.md §5): 5 kg bob on a 0.75 m massless-like rod.
PENDULUM_MASS_KG = 5.0  # P16
PENDULUM_LENGTH_M = 0.75  # P16
BOB_RADIUS_M = 0.05  # assumption (README)


def impact_pendulum_urdf() -> str:
    """Returns the text of impact_pendulum.urdf (pivot frame = model root, swings about y)."""
    r = BOB_RADIUS_M
    i_bob = 2.0 / 5.0 * PENDULUM_MASS_KG * r**2
    rod_mass = 0.05
    return f"""<?xml version="1.0"?>
<!-- GENERATED by urdf/generate_urdf.py; do not edit. -->
<robot name="impact_pendulum">
  <material name="bob"><color rgba="0.8 0.2 0.2 1"/></material>
  <link name="pendulum_pivot"/>
  <link name="pendulum_bob">
    <inertial><origin xyz="0 0 {-PENDULUM_LENGTH_M}" rpy="0 0 0"/><mass value="{PENDULUM_MASS_KG + rod_mass}"/>
      <inertia ixx="{i_bob:.6g}" ixy="0" ixz="0" iyy="{i_bob:.6g}" iyz="0" izz="{i_bob:.6g}"/></inertial>
    <visual><origin xyz="0 0 {-PENDULUM_LENGTH_M}" rpy="0 0 0"/><geometry><sphere radius="{r}"/></geometry>
      <material name="bob"/></visual>
    <visual><origin xyz="0 0 {-PENDULUM_LENGTH_M / 2}" rpy="0 0 0"/>
      <geometry><cylinder length="{PENDULUM_LENGTH_M}" radius="0.004"/></geometry></visual>
    <collision name="bob"><origin xyz="0 0 {-PENDULUM_LENGTH_M}" rpy="0 0 0"/>
      <geometry><sphere radius="{r}"/></geometry></collision>
  </link>
  <joint name="pendulum_joint" type="revolute">
    <parent link="pendulum_pivot"/><child link="pendulum_bob"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-3.1416" upper="3.1416" effort="0" velocity="100"/>
  </joint>
</robot>
"""


FILES = {
    "coman_lower_body.urdf": coman_lower_body_urdf,
    "coman_whole_body.urdf": coman_whole_body_urdf,
    "tilting_platform.urdf": tilting_platform_urdf,
    "impact_pendulum.urdf": impact_pendulum_urdf,
}


def main(argv=None) -> int:
    """Writes (or with --check, compares) the generated URDF files."""
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--check", action="store_true", help="fail if a committed file differs")
    args = ap.parse_args(argv)
    stale = []
    for name, make in FILES.items():
        text = make()
        path = HERE / name
        if args.check:
            if not path.exists() or path.read_text() != text:
                stale.append(name)
        else:
            path.write_text(text)
    if stale:
        print("stale:", ", ".join(stale), file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
