"""A robot written as URDF or MJCF, for other tools (and the reference engines) to load.

Both formats get the same tree. Frame 0 is the root ("world"); when the robot file places its
base, a fixed joint "base_joint" carries `robot.base` to a link "base". Each joint i becomes

    parent link --joint i: <origin> = pre_i, <axis> = axis_i--> "<joint>_frame" --fixed: post_i--> link i

so that the link named like lagdyn's link i has exactly frame i (⁰A_i of `forward_kinematics`).
When post_i = I (URDF robots) the intermediate "<joint>_frame" is left out. The inertial of
link i is given in frame i: origin at the COM, axes of frame i, inertia about the COM.

MuJoCo refuses a moving body whose mass or principal moments are below its mjMINVAL = 1e-15
(a point mass, as in the course's examples, or a massless link). The MJCF therefore raises such
a link's mass to MJCF_MIN_MASS and adds MJCF_MIN_INERTIA · 1 to its inertia; `mjcf_floors` lists
where that happened. The change, 1e-14 kg·m², is far below the 1e-10 the suite asks of
quantities of ordinary size, and the file says so in a comment. The URDF is exact.

Numbers are written with repr(), which round-trips every float exactly.
"""
from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from . import transforms as tf
from .files import write_atomic
from .model import Robot

FORMATS = ("urdf", "mjcf")
MJCF_MIN_MASS = 1e-14       # kg
MJCF_MIN_INERTIA = 1e-14    # kg·m², added to every principal moment of a too-thin link


def _num(x) -> str:
    x = float(x)
    return "0" if x == 0 else repr(x)


def _vec(v) -> str:
    return " ".join(_num(x) for x in v)


def rpy_from_matrix(R) -> np.ndarray:
    """URDF roll, pitch, yaw with R = Rz(yaw) Ry(pitch) Rx(roll).

    yaw first, then roll and pitch from R' = Rz(−yaw) R = Ry(pitch) Rx(roll), whose entries used
    are of size 1 at every pitch: near gimbal lock (pitch = ±90°, where yaw is ill-determined)
    roll still matches the yaw taken, so the matrix is reproduced to rounding."""
    R = np.asarray(R, float)
    yaw = math.atan2(R[1, 0], R[0, 0])
    Rp = tf.rot_z(-yaw)[:3, :3] @ R           # [[cp, sp sr, sp cr], [0, cr, −sr], [−sp, cp sr, cp cr]]
    roll = math.atan2(-Rp[1, 2], Rp[1, 1])
    pitch = math.atan2(-Rp[2, 0], Rp[0, 0])
    return np.array([roll, pitch, yaw])


def quat_from_matrix(R) -> np.ndarray:
    """Unit quaternion (w, x, y, z) of a rotation matrix (Shepperd's method, MuJoCo's order)."""
    R = np.asarray(R, float)
    t = np.trace(R)
    if t > max(R[0, 0], R[1, 1], R[2, 2]):
        w = 0.5 * math.sqrt(1 + t)
        q = [w, (R[2, 1] - R[1, 2]) / (4 * w), (R[0, 2] - R[2, 0]) / (4 * w), (R[1, 0] - R[0, 1]) / (4 * w)]
    else:
        i = int(np.argmax(np.diag(R)))
        j, k = (i + 1) % 3, (i + 2) % 3
        s = 0.5 * math.sqrt(1 + R[i, i] - R[j, j] - R[k, k])
        q = [0.0] * 4
        q[0] = (R[k, j] - R[j, k]) / (4 * s)
        q[1 + i] = s
        q[1 + j] = (R[j, i] + R[i, j]) / (4 * s)
        q[1 + k] = (R[k, i] + R[i, k]) / (4 * s)
    q = np.array(q)
    return q / np.linalg.norm(q)


def _is_identity(T) -> bool:
    return bool(np.array_equal(T, np.eye(4)))


class _Names:
    """Link and joint names of the exported tree: lagdyn's own, plus unique helper names."""

    def __init__(self, robot: Robot):
        self.used = set(robot.joint_names) | {l.name for l in robot.links}
        self.root = self.unique("world")
        self.base = self.unique("base") if not _is_identity(robot.base) else self.root
        self.base_joint = self.unique("base_joint") if self.base != self.root else None
        self.moving = [self.unique(f"{j.name}_frame") if not _is_identity(j.post) else None
                       for j in robot.joints]
        self.fixed = [self.unique(f"{l.name}_fixed") if m else None
                      for l, m in zip(robot.links, self.moving)]

    def unique(self, name: str) -> str:
        out, k = name, 1
        while out in self.used:
            k += 1
            out = f"{name}{k}"
        self.used.add(out)
        return out


def _check(robot: Robot):
    links = [l.name for l in robot.links]
    for kind, names in (("link", links), ("joint", robot.joint_names)):
        dup = sorted({n for n in names if names.count(n) > 1})
        if dup:
            raise ValueError(f"{robot.name}: {kind} names must be unique to export, "
                             f"'{dup[0]}' is used {names.count(dup[0])} times")


# -- URDF -------------------------------------------------------------------------------------
def to_urdf(robot: Robot) -> str:
    """The robot as URDF text (frames, axes, limits and inertials exactly as lagdyn holds them)."""
    _check(robot)
    names = _Names(robot)
    root = ET.Element("robot", name=robot.name)
    root.append(ET.Comment(f" exported by lagdyn from {robot.source or 'memory'}; frame 0 is "
                           f"link '{names.root}'; effort/velocity limits are not part of the model "))
    ET.SubElement(root, "link", name=names.root)
    if names.base_joint:
        ET.SubElement(root, "link", name=names.base)
        _urdf_fixed(root, names.base_joint, names.root, names.base, robot.base)
    frame_of = [l.name for l in robot.links]
    for i, (joint, link) in enumerate(zip(robot.joints, robot.links)):
        parent = names.base if joint.parent < 0 else frame_of[joint.parent]
        child = names.moving[i] or link.name
        j = ET.SubElement(root, "joint", name=joint.name, type=joint.type)
        _urdf_origin(j, joint.pre)
        ET.SubElement(j, "parent", link=parent)
        ET.SubElement(j, "child", link=child)
        ET.SubElement(j, "axis", xyz=_vec(joint.axis))
        ET.SubElement(j, "limit", lower=_num(joint.limits[0]), upper=_num(joint.limits[1]),
                      effort="0", velocity="0")
        if names.moving[i]:
            ET.SubElement(root, "link", name=names.moving[i])
        l = ET.SubElement(root, "link", name=link.name)
        inertial = ET.SubElement(l, "inertial")
        ET.SubElement(inertial, "origin", xyz=_vec(link.com), rpy="0 0 0")
        ET.SubElement(inertial, "mass", value=_num(link.mass))
        I = link.inertia
        ET.SubElement(inertial, "inertia", ixx=_num(I[0, 0]), ixy=_num(I[0, 1]), ixz=_num(I[0, 2]),
                      iyy=_num(I[1, 1]), iyz=_num(I[1, 2]), izz=_num(I[2, 2]))
        if names.moving[i]:
            _urdf_fixed(root, names.fixed[i], names.moving[i], link.name, joint.post)
    ET.indent(root)
    return '<?xml version="1.0"?>\n' + ET.tostring(root, encoding="unicode") + "\n"


def _urdf_origin(el, T):
    ET.SubElement(el, "origin", xyz=_vec(T[:3, 3]), rpy=_vec(rpy_from_matrix(T[:3, :3])))


def _urdf_fixed(root, name, parent, child, T):
    j = ET.SubElement(root, "joint", name=name, type="fixed")
    _urdf_origin(j, T)
    ET.SubElement(j, "parent", link=parent)
    ET.SubElement(j, "child", link=child)


# -- MJCF -------------------------------------------------------------------------------------
def mjcf_floors(robot: Robot) -> list[str]:
    """The links whose mass or inertia `to_mjcf` raises to MuJoCo's minimum, and by how much."""
    out = []
    for link in robot.links:
        mass, inertia = mjcf_inertial(link)
        if mass != link.mass:
            out.append(f"link '{link.name}': mass {link.mass:.6g} kg raised to {mass:.1e} kg")
        if not np.array_equal(inertia, link.inertia):
            out.append(f"link '{link.name}': principal moments "
                       f"{np.round(np.linalg.eigvalsh(link.inertia), 12).tolist()} kg·m² raised by "
                       f"{MJCF_MIN_INERTIA:.0e} kg·m² (MuJoCo refuses a moving body thinner than 1e-15)")
    return out


def mjcf_inertial(link):
    """(mass, inertia) as `to_mjcf` writes them for the link: raised to MuJoCo's minimum."""
    mass = link.mass if link.mass >= MJCF_MIN_MASS else MJCF_MIN_MASS
    I = np.asarray(link.inertia, float)
    if np.linalg.eigvalsh(I).min() < MJCF_MIN_INERTIA:
        I = I + MJCF_MIN_INERTIA * np.eye(3)
    return mass, I


def to_mjcf(robot: Robot) -> str:
    """The robot as MJCF text: same tree and frames as `to_urdf`, gravity from the robot."""
    _check(robot)
    names = _Names(robot)
    mj = ET.Element("mujoco", model=robot.name)
    mj.append(ET.Comment(f" exported by lagdyn from {robot.source or 'memory'}; frame 0 is the world "))
    floors = mjcf_floors(robot)
    if floors:
        mj.append(ET.Comment(" MuJoCo needs mass and inertia > 1e-15 in moving bodies: "
                             + "; ".join(floors) + " "))
    ET.SubElement(mj, "compiler", angle="radian", inertiafromgeom="false", balanceinertia="false",
                  autolimits="true")
    ET.SubElement(mj, "option", gravity=_vec(robot.g))
    world = ET.SubElement(mj, "worldbody")
    top = world
    if names.base_joint:
        top = ET.SubElement(world, "body", name=names.base, **_mjcf_pose(robot.base))
        ET.SubElement(top, "inertial", pos="0 0 0", mass="0", diaginertia="0 0 0")   # for Pinocchio
    bodies = []
    for i, (joint, link) in enumerate(zip(robot.joints, robot.links)):
        parent = top if joint.parent < 0 else bodies[joint.parent]
        moving = ET.SubElement(parent, "body", name=names.moving[i] or link.name, **_mjcf_pose(joint.pre))
        ET.SubElement(moving, "joint", name=joint.name, type="hinge" if joint.type == "revolute" else "slide",
                      axis=_vec(joint.axis), range=_vec(joint.limits))
        body = moving
        if names.moving[i]:
            # an explicit zero inertial: a body with none is refused by Pinocchio's MJCF parser
            ET.SubElement(moving, "inertial", pos="0 0 0", mass="0", diaginertia="0 0 0")
            body = ET.SubElement(moving, "body", name=link.name, **_mjcf_pose(joint.post))
        mass, I = mjcf_inertial(link)
        ET.SubElement(body, "inertial", pos=_vec(link.com), mass=_num(mass),
                      fullinertia=_vec([I[0, 0], I[1, 1], I[2, 2], I[0, 1], I[0, 2], I[1, 2]]))
        bodies.append(body)
    ET.indent(mj)
    return ET.tostring(mj, encoding="unicode") + "\n"


def _mjcf_pose(T) -> dict:
    out = {}
    if np.any(T[:3, 3] != 0):
        out["pos"] = _vec(T[:3, 3])
    if not np.array_equal(T[:3, :3], np.eye(3)):
        out["quat"] = _vec(quat_from_matrix(T[:3, :3]))
    return out


# -- files ------------------------------------------------------------------------------------
def export(robot: Robot, fmt: str) -> str:
    if fmt == "urdf":
        return to_urdf(robot)
    if fmt == "mjcf":
        return to_mjcf(robot)
    raise ValueError(f"unknown format {fmt!r} (expected one of {', '.join(FORMATS)})")


def write(robot: Robot, path, fmt: str) -> Path:
    """Write the robot as `fmt` to `path`, whole or not at all."""
    return write_atomic(path, export(robot, fmt))
