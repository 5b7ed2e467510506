"""URDF front end: a URDF file or string -> :class:`~armdyn.model.model.Model`.

The XML is parsed with :mod:`defusedxml` (entity declarations and external references are
refused), so a hostile file cannot expand entities or read other files.

Frames. The base frame is the frame of ``base_link``; joint frame J_i is the frame of the URDF
child link of the i-th moving joint on the chain from ``base_link`` to ``tip_link``, so
``link_offset`` is the identity and ``placement[i]`` is the product of the ``<origin>``
transforms of the fixed joints before joint i and of joint i itself (fixed joints are merged).
``tool`` is the fixed transform from the last moving joint's child link to ``tip_link``.
``base`` is root link <- ``base_link`` when the path between them has fixed joints only
(identity otherwise), and gravity is URDF's world gravity [0, 0, -9.81] m/s² in the root link,
expressed in the base frame.

Inertia. Each moving link carries the merged inertia of every link rigidly attached to it (the
links reached from it through fixed joints, on the chain or hanging off it), combined with the
parallel-axis theorem; ``<inertial>`` origins may be rotated (I_link = R I R^T). A link with no
``<inertial>`` is massless. Links before the first moving joint fold into the base: they do not
move, so their mass is dropped. Links behind a moving joint that is not on the chain (e.g. a
gripper's fingers when the tip is the hand) are ignored with their joints; their mass is
dropped too (``metadata["ignored_links"]`` lists them).

Joints: revolute, continuous (no position limits) and prismatic, any axis (normalised; the URDF
default is x). ``<limit>``: a missing ``lower``/``upper`` means unbounded; ``effort`` or
``velocity`` missing or 0 (the "not given" value many URDFs use) means unbounded (inf).
``<dynamics damping friction>`` become viscous [N·m·s/rad] and Coulomb [N·m] friction. Mimic,
floating and planar joints on the chain raise :class:`~armdyn.errors.ModelError`.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

import defusedxml
import defusedxml.ElementTree as SafeET
import numpy as np
from numpy.typing import NDArray

from armdyn.errors import ModelError
from armdyn.model.model import Model, build_model, check_inertia
from armdyn.model.transforms import xyz_rpy

FloatArray = NDArray[np.float64]
WORLD_GRAVITY = (0.0, 0.0, -9.81)
_MOVING = {"revolute": "revolute", "continuous": "revolute", "prismatic": "prismatic"}
_KNOWN_TYPES = {"revolute", "continuous", "prismatic", "fixed", "floating", "planar"}


@dataclass
class _Inertial:
    mass: float = 0.0
    origin: FloatArray = field(default_factory=lambda: np.eye(4))  # link <- inertial frame
    inertia: FloatArray = field(default_factory=lambda: np.zeros((3, 3)))  # about CoM


@dataclass
class _Joint:
    name: str
    type: str
    parent: str
    child: str
    origin: FloatArray  # parent link <- child link at q = 0
    axis: FloatArray
    mimic: bool
    lower: float
    upper: float
    velocity: float
    effort: float
    damping: float
    friction: float


def load_urdf(path_or_string: str | Path, *, base_link: str | None = None,
              tip_link: str | None = None) -> Model:
    """Build a model of the serial chain ``base_link`` -> ``tip_link`` of a URDF.

    Args:
        path_or_string: a path to a ``.urdf`` file, or the URDF text itself (a string that
            starts with "<").
        base_link: the link whose frame is the base frame (default: the root link).
        tip_link: the link whose frame is the end frame (default: the only leaf below
            ``base_link``).

    Raises:
        ModelError: unreadable or unsafe XML, a broken tree, unknown link names (the valid
            ones are listed), several leaves and no ``tip_link``, bad numbers, or a mimic,
            floating or planar joint on the chain. The message names the file.
    """
    if isinstance(path_or_string, str) and path_or_string.lstrip().startswith("<"):
        return model_from_urdf_string(path_or_string, base_link=base_link, tip_link=tip_link)
    path = Path(path_or_string)
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise ModelError(f"{path}: cannot read the URDF file ({exc})") from exc
    return model_from_urdf_string(text, base_link=base_link, tip_link=tip_link,
                                  where=str(path))


def model_from_urdf_string(text: str, *, base_link: str | None = None,
                           tip_link: str | None = None, where: str = "<urdf string>") -> Model:
    """Build a model from URDF text (see :func:`load_urdf`); ``where`` names it in errors."""
    try:
        root = SafeET.fromstring(text)
    except defusedxml.DefusedXmlException as exc:
        raise ModelError(f"{where}: refused unsafe XML (entity declarations and external "
                         f"references are not allowed): {exc!r}") from exc
    except ET.ParseError as exc:
        raise ModelError(f"{where}: not well-formed XML: {exc}") from exc
    if root.tag != "robot":
        raise ModelError(f"{where}: the root element must be <robot>, got <{root.tag}>")
    xacro_hint = " (this looks like a xacro file: run xacro first)" if _is_xacro(root) else ""
    try:
        return _build(root, where, base_link, tip_link)
    except ModelError as exc:
        if xacro_hint:
            raise ModelError(f"{exc}{xacro_hint}") from exc
        raise


# ------------------------------------------------------------------------------ parsing
def _is_xacro(root: ET.Element) -> bool:
    """True if the tree holds xacro elements or ``${...}`` / ``$(...)`` substitutions."""
    for elem in root.iter():
        if "xacro" in str(elem.tag):
            return True
        if any("${" in v or "$(" in v for v in elem.attrib.values()):
            return True
    return False


def _floats(text: str | None, count: int, default: tuple[float, ...], what: str) -> list[float]:
    if text is None:
        return list(default)
    try:
        vals = [float(v) for v in text.split()]
    except ValueError:
        raise ModelError(f"{what}: expected {count} numbers, got {text!r}") from None
    if len(vals) != count or not all(math.isfinite(v) for v in vals):
        raise ModelError(f"{what}: expected {count} finite numbers, got {text!r}")
    return vals


def _float(elem: ET.Element, attr: str, default: float, what: str) -> float:
    return _floats(elem.get(attr), 1, (default,), f"{what} {attr}")[0]


def _origin(elem: ET.Element | None, what: str) -> FloatArray:
    if elem is None:
        return np.eye(4)
    xyz = _floats(elem.get("xyz"), 3, (0.0, 0.0, 0.0), f"{what} <origin> xyz")
    rpy = _floats(elem.get("rpy"), 3, (0.0, 0.0, 0.0), f"{what} <origin> rpy")
    return xyz_rpy(xyz, rpy)


def _parse_inertial(link: ET.Element, where: str) -> _Inertial:
    name = link.get("name")
    elem = link.find("inertial")
    if elem is None:
        return _Inertial()
    what = f"{where}: link {name!r} <inertial>"
    mass_e = elem.find("mass")
    mass = 0.0 if mass_e is None else _float(mass_e, "value", 0.0, f"{what} <mass>")
    if mass < 0:
        raise ModelError(f"{what} <mass> value: must be >= 0, got {mass}")
    I = np.zeros((3, 3))
    ie = elem.find("inertia")
    if ie is not None:
        v = {k: _float(ie, k, 0.0, f"{what} <inertia>")
             for k in ("ixx", "iyy", "izz", "ixy", "ixz", "iyz")}
        I = np.array([[v["ixx"], v["ixy"], v["ixz"]],
                      [v["ixy"], v["iyy"], v["iyz"]],
                      [v["ixz"], v["iyz"], v["izz"]]])
    check_inertia(I, f"{what} <inertia>")
    return _Inertial(mass, _origin(elem.find("origin"), what), I)


def _parse_joint(elem: ET.Element, where: str) -> _Joint:
    name = elem.get("name")
    if not name:
        raise ModelError(f"{where}: a <joint> has no name")
    what = f"{where}: joint {name!r}"
    jtype = elem.get("type", "")
    if jtype not in _KNOWN_TYPES:
        raise ModelError(f"{what} type: must be one of {sorted(_KNOWN_TYPES)}, got {jtype!r}")
    ends = []
    for tag in ("parent", "child"):
        e = elem.find(tag)
        if e is None or not e.get("link"):
            raise ModelError(f"{what}: missing <{tag} link=...>")
        ends.append(str(e.get("link")))
    axis = np.array(_floats(elem.find("axis").get("xyz") if elem.find("axis") is not None
                            else None, 3, (1.0, 0.0, 0.0), f"{what} <axis> xyz"))
    lower, upper, velocity, effort = -np.inf, np.inf, np.inf, np.inf
    lim = elem.find("limit")
    if lim is not None:
        if jtype != "continuous":
            lower = _float(lim, "lower", -np.inf, f"{what} <limit>") if lim.get("lower") \
                else -np.inf
            upper = _float(lim, "upper", np.inf, f"{what} <limit>") if lim.get("upper") \
                else np.inf
            if lower > upper:
                raise ModelError(f"{what} <limit>: lower {lower} > upper {upper}")
        for attr in ("velocity", "effort"):
            val = _float(lim, attr, 0.0, f"{what} <limit>")
            if val < 0:
                raise ModelError(f"{what} <limit> {attr}: must be >= 0, got {val}")
            if attr == "velocity":
                velocity = val if val > 0 else np.inf
            else:
                effort = val if val > 0 else np.inf
    damping = friction = 0.0
    dyn = elem.find("dynamics")
    if dyn is not None:
        damping = _float(dyn, "damping", 0.0, f"{what} <dynamics>")
        friction = _float(dyn, "friction", 0.0, f"{what} <dynamics>")
        for attr, val in (("damping", damping), ("friction", friction)):
            if val < 0:
                raise ModelError(f"{what} <dynamics> {attr}: must be >= 0, got {val}")
    return _Joint(name, jtype, ends[0], ends[1], _origin(elem.find("origin"), what), axis,
                  elem.find("mimic") is not None, lower, upper, velocity, effort, damping,
                  friction)


# ---------------------------------------------------------------------------- the chain
def _combine(parts: list[tuple[_Inertial, FloatArray]]) -> tuple[float, FloatArray, FloatArray]:
    """Mass [kg], CoM (3,) [m] and inertia about it (3, 3) [kg·m²] of rigidly joined bodies,
    each given with its link's pose T (J <- link); results in J."""
    masses, coms, inertias = [], [], []
    for inertial, T in parts:
        T_c = T @ inertial.origin
        R = T_c[:3, :3]
        masses.append(inertial.mass)
        coms.append(T_c[:3, 3])
        inertias.append(R @ inertial.inertia @ R.T)
    m = float(sum(masses))
    if m == 0.0:
        return 0.0, np.zeros(3), sum(inertias, np.zeros((3, 3)))
    c = sum((mi * ci for mi, ci in zip(masses, coms)), np.zeros(3)) / m
    I = np.zeros((3, 3))
    for mi, ci, Ii in zip(masses, coms, inertias):
        d = ci - c
        I += Ii + mi * (d @ d * np.eye(3) - np.outer(d, d))
    return m, c, 0.5 * (I + I.T)


def _build(root: ET.Element, where: str, base_link: str | None,
           tip_link: str | None) -> Model:
    robot_name = root.get("name") or "robot"
    links: dict[str, ET.Element] = {}
    for link in root.findall("link"):
        name = link.get("name")
        if not name:
            raise ModelError(f"{where}: a <link> has no name")
        if name in links:
            raise ModelError(f"{where}: link {name!r} is defined twice")
        links[name] = link
    if not links:
        raise ModelError(f"{where}: the URDF has no <link>")
    joints = [_parse_joint(j, where) for j in root.findall("joint")]
    parent_joint: dict[str, _Joint] = {}
    children: dict[str, list[_Joint]] = {name: [] for name in links}
    seen_joints: set[str] = set()
    for j in joints:
        if j.name in seen_joints:
            raise ModelError(f"{where}: joint {j.name!r} is defined twice")
        seen_joints.add(j.name)
        for end in (j.parent, j.child):
            if end not in links:
                raise ModelError(f"{where}: joint {j.name!r} names link {end!r}, which is not "
                                 f"defined; links are {sorted(links)}")
        if j.child in parent_joint:
            raise ModelError(f"{where}: link {j.child!r} is the child of two joints "
                             f"({parent_joint[j.child].name!r} and {j.name!r}): not a tree")
        parent_joint[j.child] = j
        children[j.parent].append(j)

    roots = [name for name in links if name not in parent_joint]
    if base_link is None:
        if len(roots) != 1:
            raise ModelError(f"{where}: the links form {len(roots)} trees (roots {roots}); "
                             "pass base_link")
        base_link = roots[0]
    elif base_link not in links:
        raise ModelError(f"{where}: unknown base_link {base_link!r}; links are {sorted(links)}")

    below = _subtree(base_link, children)
    if tip_link is None:
        leaves = [name for name in below if not children[name]]
        if len(leaves) != 1:
            raise ModelError(f"{where}: {len(leaves)} leaf links below {base_link!r}: {leaves}; "
                             "pass tip_link to choose the chain's end")
        tip_link = leaves[0]
    elif tip_link not in links:
        raise ModelError(f"{where}: unknown tip_link {tip_link!r}; links are {sorted(links)}")
    if tip_link not in below:
        raise ModelError(f"{where}: tip_link {tip_link!r} is not below base_link {base_link!r}")

    chain: list[_Joint] = []  # base -> tip
    link = tip_link
    while link != base_link:
        j = parent_joint[link]
        chain.append(j)
        link = j.parent
    chain.reverse()
    chain_links = [base_link] + [j.child for j in chain]
    for j in chain:
        if j.type in ("floating", "planar"):
            raise ModelError(f"{where}: joint {j.name!r} on the chain {base_link!r} -> "
                             f"{tip_link!r} is {j.type}: only revolute, continuous, prismatic "
                             "and fixed joints are supported")
        if j.mimic and j.type in _MOVING:
            raise ModelError(f"{where}: joint {j.name!r} on the chain {base_link!r} -> "
                             f"{tip_link!r} has a <mimic>: mimic joints are not supported")
    moving = [j for j in chain if j.type in _MOVING]
    if not moving:
        raise ModelError(f"{where}: the chain {base_link!r} -> {tip_link!r} has no moving joint")

    # placements: fold the fixed transforms into the next moving joint, and the rest into tool
    placement, T_acc = [], np.eye(4)
    for j in chain:
        T_acc = T_acc @ j.origin
        if j.type in _MOVING:
            placement.append(T_acc)
            T_acc = np.eye(4)
    tool = T_acc

    # inertia: each moving link with everything rigidly attached to it
    mass, com, inertia, merged = [], [], [], {}
    for j in moving:
        group = _rigid_group(j.child, children)
        m, c, I = _combine([(_parse_inertial(links[name], where), T) for name, T in group])
        mass.append(m)
        com.append(c)
        inertia.append(I)
        merged[j.child] = [name for name, _ in group]
    kept = {name for names in merged.values() for name in names}
    static = [name for name, _ in _rigid_group(base_link, children)]
    ignored = sorted(set(below) - kept - set(static))
    for axis_j in moving:
        if np.linalg.norm(axis_j.axis) < 1e-12:
            raise ModelError(f"{where}: joint {axis_j.name!r} <axis> xyz: must be non-zero, got "
                             f"{axis_j.axis.tolist()}")

    base = np.eye(4)
    link = base_link
    while link in parent_joint and parent_joint[link].type == "fixed":
        base = parent_joint[link].origin @ base
        link = parent_joint[link].parent
    if link in parent_joint:  # a moving joint above base_link: no fixed world pose
        base = np.eye(4)
    gravity = base[:3, :3].T @ np.array(WORLD_GRAVITY)

    try:
        return build_model(
            name=robot_name,
            joint_names=[j.name for j in moving],
            link_names=[j.child for j in moving],
            joint_types=[_MOVING[j.type] for j in moving],
            placement=np.array(placement),
            axis=np.array([j.axis for j in moving]),
            mass=mass, com=np.array(com), inertia=np.array(inertia),
            tool=tool, base=base, gravity=gravity,
            lower=[j.lower for j in moving], upper=[j.upper for j in moving],
            velocity_limit=[j.velocity for j in moving],
            effort_limit=[j.effort for j in moving],
            viscous=[j.damping for j in moving], coulomb=[j.friction for j in moving],
            source=f"URDF {where}",
            metadata={"format": "urdf", "file": where, "base_link": base_link,
                      "tip_link": tip_link, "urdf_links": chain_links,
                      "urdf_joints": [j.name for j in chain], "merged_links": merged,
                      "static_links": static, "ignored_links": ignored},
        )
    except ModelError as exc:
        raise ModelError(f"{where}: {exc}") from exc


def _subtree(start: str, children: dict[str, list[_Joint]]) -> list[str]:
    """Links below ``start`` (itself included), depth first."""
    out, stack, seen = [], [start], set()
    while stack:
        name = stack.pop()
        if name in seen:
            continue
        seen.add(name)
        out.append(name)
        stack.extend(j.child for j in reversed(children[name]))
    return out


def _rigid_group(start: str, children: dict[str, list[_Joint]]) -> list[tuple[str, FloatArray]]:
    """``start`` and the links reached from it through fixed joints, with their poses in
    ``start``'s frame (``start`` first)."""
    out: list[tuple[str, FloatArray]] = []
    stack = [(start, np.eye(4))]
    while stack:
        name, T = stack.pop()
        out.append((name, T))
        for j in children[name]:
            if j.type == "fixed":
                stack.append((j.child, T @ j.origin))
    return out
