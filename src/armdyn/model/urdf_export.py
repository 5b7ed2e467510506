"""URDF export: a :class:`~armdyn.model.model.Model` -> URDF text that ROS tools (RViz, Gazebo,
MoveIt), Pinocchio and MuJoCo read, and that :func:`armdyn.model.urdf.load_urdf` reads back to
the same kinematics and dynamics.

Layout. Link ``base_link`` is the base frame; URDF link i (named after ``model.link_names[i]``)
is joint frame J_i, so joint i's ``<origin>`` is ``placement[i]`` (xyz [m], URDF rpy [rad])
and its ``<axis>`` is ``axis[i]``. The end frame is link ``tool``, fixed to the last link by
``link_offset[n-1] @ tool``. If ``model.base`` is not the identity, a root link ``world`` holds
``base_link`` at that pose (load the file back with ``base_link="base_link"`` to get the base
frame again).

Not representable in URDF, so not written: gravity (URDF has none: importers assume
[0, 0, -9.81] m/s² in the root link), armature and gear ratios, and the DH link frames L_i of a
DH model (only J_i and the end frame are links; J_i and L_i differ by ``link_offset``).

Limits: a revolute joint without finite position limits is ``continuous``. Unknown velocity or
effort limits (inf) are written as 0, the value that :mod:`armdyn.model.urdf` reads as "not
given" (URDF requires both attributes on ``<limit>``). Friction goes to
``<dynamics damping friction>``. Inertials sit at the CoM with the link's axes.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from armdyn.model.model import Model
from armdyn.model.transforms import matrix_to_rpy

FloatArray = NDArray[np.float64]


def _num(x: float) -> str:
    """Shortest decimal text that reads back to the same float64."""
    v = float(x)
    return "0" if v == 0.0 else repr(v)


def _vec(v: object) -> str:
    return " ".join(_num(x) for x in np.asarray(v, dtype=float).ravel())


def _origin(parent: ET.Element, T: FloatArray) -> None:
    ET.SubElement(parent, "origin", xyz=_vec(T[:3, 3]), rpy=_vec(matrix_to_rpy(T[:3, :3])))


def _unique(names: list[str], taken: set[str]) -> list[str]:
    out = []
    for name in names:
        candidate, k = name, 1
        while candidate in taken:
            k += 1
            candidate = f"{name}_{k}"
        taken.add(candidate)
        out.append(candidate)
    return out


def _rotation_z_to(d: FloatArray) -> FloatArray:
    """A rotation taking +z onto the unit vector ``d``."""
    z = np.array([0.0, 0.0, 1.0])
    v, c = np.cross(z, d), float(z @ d)
    if np.linalg.norm(v) < 1e-12:
        return np.eye(3) if c > 0 else np.diag([1.0, -1.0, -1.0])
    K = np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])
    return np.eye(3) + K + K @ K / (1.0 + c)


def _visuals(link: ET.Element, path: list[FloatArray], radius: float, color: str) -> None:
    """A sphere at the frame origin and cylinders along the polyline origin -> ``path`` [m]."""
    vis = ET.SubElement(link, "visual")
    ET.SubElement(vis, "origin", xyz="0 0 0", rpy="0 0 0")
    ET.SubElement(ET.SubElement(vis, "geometry"), "sphere", radius=_num(1.5 * radius))
    ET.SubElement(vis, "material", name=color)
    start = np.zeros(3)
    for point in path:
        segment = np.asarray(point, dtype=float) - start
        length = float(np.linalg.norm(segment))
        if length > 1e-6:
            vis = ET.SubElement(link, "visual")
            T = np.eye(4)
            T[:3, :3] = _rotation_z_to(segment / length)
            T[:3, 3] = start + 0.5 * segment
            _origin(vis, T)
            ET.SubElement(ET.SubElement(vis, "geometry"), "cylinder", radius=_num(radius),
                          length=_num(length))
            ET.SubElement(vis, "material", name=color)
        start = np.asarray(point, dtype=float)


def to_urdf(model: Model, *, geometry: bool = True) -> str:
    """URDF text of ``model`` (see the module docstring for the layout and what is lost).

    Args:
        model: the model.
        geometry: add primitive visuals (a sphere at each joint frame, cylinders through the
            link frame to the next joint frame) so viewers show the arm; they carry no mass.
    """
    n = model.dof
    end = model.link_offset[-1] @ model.tool
    taken: set[str] = set()
    base_name, tool_name = _unique(["base_link", "tool"], taken)
    world_name = _unique(["world"], taken)[0] if not np.allclose(model.base, np.eye(4),
                                                                 atol=0, rtol=0) else None
    link_names = _unique(list(model.link_names), taken)
    joint_names = _unique(list(model.joint_names), set())
    tool_joint, base_joint = _unique(["tool_joint", "base_joint"], set(joint_names))
    reach = float(sum(np.linalg.norm(model.placement[:, :3, 3], axis=1))
                  + np.linalg.norm(end[:3, 3]))
    radius = min(max(0.03 * reach, 0.005), 0.05)

    robot = ET.Element("robot", name=model.name)
    robot.append(ET.Comment(f" exported by armdyn from: {model.source or model.name} "
                            .replace("--", "- -")))
    if geometry:
        # MuJoCo's URDF importer drops visuals unless told otherwise (others ignore this tag)
        ET.SubElement(ET.SubElement(robot, "mujoco"), "compiler", discardvisual="false")
        for color, rgba in (("armdyn_grey", "0.6 0.6 0.65 1"), ("armdyn_orange", "1 0.5 0.1 1")):
            ET.SubElement(ET.SubElement(robot, "material", name=color), "color", rgba=rgba)
    if world_name is not None:
        ET.SubElement(robot, "link", name=world_name)
        j = ET.SubElement(robot, "joint", name=base_joint, type="fixed")
        _origin(j, model.base)
        ET.SubElement(j, "parent", link=world_name)
        ET.SubElement(j, "child", link=base_name)
    base = ET.SubElement(robot, "link", name=base_name)
    if geometry:
        _visuals(base, [model.placement[0][:3, 3]], 1.5 * radius, "armdyn_grey")

    parent = base_name
    for i in range(n):
        revolute = model.joint_types[i] == 0
        bounded = bool(np.isfinite(model.lower[i]) or np.isfinite(model.upper[i]))
        jtype = "prismatic" if not revolute else ("revolute" if bounded else "continuous")
        joint = ET.SubElement(robot, "joint", name=joint_names[i], type=jtype)
        _origin(joint, model.placement[i])
        ET.SubElement(joint, "parent", link=parent)
        ET.SubElement(joint, "child", link=link_names[i])
        ET.SubElement(joint, "axis", xyz=_vec(model.axis[i]))
        limit: dict[str, str] = {}
        for attr, value in (("lower", model.lower[i]), ("upper", model.upper[i])):
            if math.isfinite(value):
                limit[attr] = _num(value)
        for attr, value in (("effort", model.effort_limit[i]),
                            ("velocity", model.velocity_limit[i])):
            limit[attr] = _num(value) if math.isfinite(value) else "0"
        if jtype != "continuous" or any(v != "0" for v in limit.values()):
            ET.SubElement(joint, "limit", **limit)
        if model.viscous[i] or model.coulomb[i]:
            ET.SubElement(joint, "dynamics", damping=_num(model.viscous[i]),
                          friction=_num(model.coulomb[i]))

        link = ET.SubElement(robot, "link", name=link_names[i])
        if model.mass[i] > 0 or model.inertia[i].any():
            inertial = ET.SubElement(link, "inertial")
            ET.SubElement(inertial, "origin", xyz=_vec(model.com[i]), rpy="0 0 0")
            ET.SubElement(inertial, "mass", value=_num(model.mass[i]))
            I = model.inertia[i]
            ET.SubElement(inertial, "inertia", ixx=_num(I[0, 0]), iyy=_num(I[1, 1]),
                          izz=_num(I[2, 2]), ixy=_num(I[0, 1]), ixz=_num(I[0, 2]),
                          iyz=_num(I[1, 2]))
        if geometry:
            # along the link: J_i -> link frame L_i (DH: a along x) -> next joint frame
            nxt = model.placement[i + 1][:3, 3] if i + 1 < n else end[:3, 3]
            _visuals(link, [model.link_offset[i][:3, 3], nxt], radius,
                     "armdyn_orange" if i % 2 else "armdyn_grey")
        parent = link_names[i]

    joint = ET.SubElement(robot, "joint", name=tool_joint, type="fixed")
    _origin(joint, end)
    ET.SubElement(joint, "parent", link=parent)
    ET.SubElement(joint, "child", link=tool_name)
    ET.SubElement(robot, "link", name=tool_name)
    ET.indent(robot)
    return '<?xml version="1.0"?>\n' + ET.tostring(robot, encoding="unicode") + "\n"


def save_urdf(model: Model, path: str | Path, *, geometry: bool = True) -> Path:
    """Write :func:`to_urdf` of ``model`` to ``path`` (UTF-8) and return the path."""
    out = Path(path)
    out.write_text(to_urdf(model, geometry=geometry), encoding="utf-8")
    return out
