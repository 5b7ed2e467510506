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

Inertia. Each moving link carries the merged inertia of every body rigidly attached to it,
combined with the parallel-axis theorem (``<inertial>`` origins may be rotated: I_link =
R I R^T): the links reached from it through fixed joints, and the links behind joints that are
*off* the base-to-tip chain (a gripper's jaw or fingers, a sensor on its own joint). Those
joints are locked — at 0 clipped into their limits, or at the positions given in ``locked`` —
exactly as ``pinocchio.buildReducedModel`` locks joints, so the arm's dynamics include its
gripper. ``metadata["locked"]`` maps every locked joint to its position and
``metadata["merged_links"]`` lists the links merged into each moving link. A link with no
``<inertial>`` is massless. Links before the first moving joint (and anything locked onto
them) do not move: they fold into the base and their mass is dropped
(``metadata["static_links"]``); links outside the tree below ``base_link`` are dropped
(``metadata["ignored_links"]``).

Joints: revolute, continuous (no position limits) and prismatic, any axis (normalised; the URDF
default is x). ``<limit>``: a missing ``lower``/``upper`` means unbounded; ``effort`` or
``velocity`` missing or 0 (the "not given" value many URDFs use) means unbounded (inf).
``<dynamics damping friction>`` become viscous [N·m·s/rad] and Coulomb [N·m] friction. Mimic,
floating and planar joints on the chain raise :class:`~armdyn.errors.ModelError`; off the
chain they are locked (floating and planar joints at their origin).

Meshes (for pictures only). Each ``<visual>`` and ``<collision>`` ``<mesh>`` of a link that
moves with the chain (or with the base) is kept in ``metadata["visual_meshes"]`` and
``metadata["collision_meshes"]``: per armdyn link (``base_link`` and every ``link_names[i]``) a
list of ``{"file", "scale", "pose", "urdf_link"}``, ``file`` the resolved path (``None`` where
it cannot be found), ``scale`` three factors and ``pose`` the 4x4 (nested lists) armdyn link
frame <- mesh frame, merged links and locked bodies included. ``package://PKG/rest`` is looked
up in the folders above the URDF file (one named PKG, or one holding a folder PKG) and then in
``ROS_PACKAGE_PATH``; ``file://`` and relative names are against the URDF's folder. Nothing is
read: the dynamics do not depend on the meshes.

Checks. The file must be a regular file of bounded size (:func:`armdyn._yaml.read_text`); the
joints must form a forest (a cycle, such as a joint whose parent is its child, is refused at
once); every link's ``<inertial>`` is checked (mass >= 0, a physical inertia), every number is
finite and bounded (see :mod:`armdyn.model.model`); at most ``MAX_ELEMENTS`` links and joints.
"""

from __future__ import annotations

import difflib
import math
import os
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path
from typing import Mapping

import defusedxml
import defusedxml.ElementTree as SafeET
import numpy as np
from numpy.typing import NDArray

from armdyn import _yaml
from armdyn.errors import ModelError
from armdyn.model.model import (MAX_LENGTH, MAX_MASS, MAX_POSITION, Model, build_model,
                                check_inertia, check_name)
from armdyn.model.transforms import xyz_rpy

FloatArray = NDArray[np.float64]
WORLD_GRAVITY = (0.0, 0.0, -9.81)
_MOVING = {"revolute": "revolute", "continuous": "revolute", "prismatic": "prismatic"}
_KNOWN_TYPES = {"revolute", "continuous", "prismatic", "fixed", "floating", "planar"}
MAX_ELEMENTS = 10_000  # links plus joints in one URDF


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
              tip_link: str | None = None,
              locked: Mapping[str, float] | None = None) -> Model:
    """Build a model of the serial chain ``base_link`` -> ``tip_link`` of a URDF.

    Args:
        path_or_string: a path to a ``.urdf`` file, or the URDF text itself (a string that
            starts with "<").
        base_link: the link whose frame is the base frame (default: the root link).
        tip_link: the link whose frame is the end frame (default: the only leaf below
            ``base_link``).
        locked: positions [rad or m] of joints off the chain, by joint name; the others are
            locked at 0 clipped into their limits.

    Raises:
        ModelError: unreadable or unsafe XML, a broken tree, unknown link names (the valid
            ones are listed), several leaves and no ``tip_link`` (the leaves are listed), bad
            numbers, a ``locked`` entry that is not an off-chain moving joint or is outside its
            limits, or a mimic, floating or planar joint on the chain. The message names the
            file.
    """
    if isinstance(path_or_string, str) and path_or_string.lstrip().startswith("<"):
        return model_from_urdf_string(path_or_string, base_link=base_link, tip_link=tip_link,
                                      locked=locked)
    path = Path(path_or_string)
    text = _yaml.read_text(path, error=ModelError, what="URDF file")
    return model_from_urdf_string(text, base_link=base_link, tip_link=tip_link,
                                  where=str(path), locked=locked,
                                  mesh_folder=path.resolve().parent)


def model_from_urdf_string(text: str, *, base_link: str | None = None,
                           tip_link: str | None = None, where: str = "<urdf string>",
                           locked: Mapping[str, float] | None = None,
                           mesh_folder: str | Path | None = None) -> Model:
    """Build a model from URDF text (see :func:`load_urdf`); ``where`` names it in errors,
    ``mesh_folder`` is the folder relative mesh names are resolved against (default: none;
    relative names and ``package://`` names outside ``ROS_PACKAGE_PATH`` are then not found)."""
    folder = Path(mesh_folder) if mesh_folder is not None else None
    for what, value in (("base_link", base_link), ("tip_link", tip_link)):
        if value is not None and not isinstance(value, str):
            raise ModelError(f"{what}: expected a link name, got {_brief(value)}")
    if locked is not None and (not isinstance(locked, Mapping)
                               or not all(isinstance(k, str) for k in locked)):
        raise ModelError(f"locked: expected a mapping of joint names to positions, got "
                         f"{_brief(locked)}")
    if len(where) > 300:
        where = where[:300] + "..."
    if not isinstance(text, str):
        raise ModelError(f"{where}: expected URDF text, got {type(text).__name__}")
    if len(text) > _yaml.MAX_BYTES:
        raise ModelError(f"{where}: URDF text is {len(text)} characters; at most "
                         f"{_yaml.MAX_BYTES} are accepted")
    try:
        root = SafeET.fromstring(text)
    except defusedxml.DefusedXmlException as exc:
        raise ModelError(f"{where}: refused unsafe XML (entity declarations and external "
                         f"references are not allowed): {exc!r}") from None
    except ET.ParseError as exc:
        raise ModelError(f"{where}: not well-formed XML: {exc}") from None
    except (ValueError, RecursionError) as exc:  # e.g. characters XML does not allow
        raise ModelError(f"{where}: not readable as XML ({type(exc).__name__})") from None
    if root.tag != "robot":
        raise ModelError(f"{where}: the root element must be <robot>, got "
                         f"<{str(root.tag)[:80]}>")
    xacro_hint = " (this looks like a xacro file: run xacro first)" if _is_xacro(root) else ""
    try:
        return _build(root, where, base_link, tip_link, dict(locked or {}), folder)
    except ModelError as exc:
        if xacro_hint:
            raise ModelError(f"{exc}{xacro_hint}") from None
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
        shown = text if len(text) <= 80 else text[:80] + "..."
        raise ModelError(f"{what}: expected {count} numbers, got {shown!r}") from None
    if len(vals) != count or not all(math.isfinite(v) for v in vals):
        shown = text if len(text) <= 80 else text[:80] + "..."
        raise ModelError(f"{what}: expected {count} finite numbers, got {shown!r}")
    return vals


def _float(elem: ET.Element, attr: str, default: float, what: str) -> float:
    return _floats(elem.get(attr), 1, (default,), f"{what} {attr}")[0]


def _origin(elem: ET.Element | None, what: str) -> FloatArray:
    if elem is None:
        return np.eye(4)
    xyz = _floats(elem.get("xyz"), 3, (0.0, 0.0, 0.0), f"{what} <origin> xyz")
    rpy = _floats(elem.get("rpy"), 3, (0.0, 0.0, 0.0), f"{what} <origin> rpy")
    if max(abs(v) for v in xyz) > MAX_LENGTH:
        raise ModelError(f"{what} <origin> xyz: beyond {MAX_LENGTH:g} m, got {xyz}")
    if max(abs(v) for v in rpy) > MAX_POSITION:
        raise ModelError(f"{what} <origin> rpy: beyond {MAX_POSITION:g} rad, got {rpy}")
    return xyz_rpy(xyz, rpy)


def _parse_inertial(link: ET.Element, where: str) -> _Inertial:
    name = link.get("name")
    elem = link.find("inertial")
    if elem is None:
        return _Inertial()
    what = f"{where}: link {name!r} <inertial>"
    mass_e = elem.find("mass")
    mass = 0.0 if mass_e is None else _float(mass_e, "value", 0.0, f"{what} <mass>")
    if mass < 0 or mass > MAX_MASS:
        raise ModelError(f"{what} <mass> value: must be >= 0 and <= {MAX_MASS:g} kg, "
                         f"got {mass}")
    I = np.zeros((3, 3))
    ie = elem.find("inertia")
    if ie is not None:
        v = {k: _float(ie, k, 0.0, f"{what} <inertia>")
             for k in ("ixx", "iyy", "izz", "ixy", "ixz", "iyz")}
        I = np.array([[v["ixx"], v["ixy"], v["ixz"]],
                      [v["ixy"], v["iyy"], v["iyz"]],
                      [v["ixz"], v["iyz"], v["izz"]]])
    return _Inertial(mass, _origin(elem.find("origin"), what), I)


def _parse_joint(elem: ET.Element, where: str) -> _Joint:
    name = elem.get("name")
    if not name:
        raise ModelError(f"{where}: a <joint> has no name")
    name = check_name(name, f"{where}: <joint> name")
    what = f"{where}: joint {name!r}"
    jtype = elem.get("type", "")
    if jtype not in _KNOWN_TYPES:
        raise ModelError(f"{what} type: must be one of {sorted(_KNOWN_TYPES)}, "
                         f"got {jtype[:80]!r}")
    ends = []
    for tag in ("parent", "child"):
        e = elem.find(tag)
        if e is None or not e.get("link"):
            raise ModelError(f"{what}: missing <{tag} link=...>")
        ends.append(check_name(str(e.get("link")), f"{what}: <{tag} link>"))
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


def _build(root: ET.Element, where: str, base_link: str | None, tip_link: str | None,
           locked: dict[str, float], folder: Path | None) -> Model:
    robot_name = check_name(root.get("name") or "robot", f"{where}: <robot> name")
    link_elems = root.findall("link")
    joint_elems = root.findall("joint")
    if len(link_elems) + len(joint_elems) > MAX_ELEMENTS:
        raise ModelError(f"{where}: {len(link_elems)} links and {len(joint_elems)} joints; at "
                         f"most {MAX_ELEMENTS} in all are accepted")
    links: dict[str, ET.Element] = {}
    for link in link_elems:
        name = link.get("name")
        if not name:
            raise ModelError(f"{where}: a <link> has no name")
        name = check_name(name, f"{where}: <link> name")
        if name in links:
            raise ModelError(f"{where}: link {name!r} is defined twice")
        links[name] = link
    if not links:
        raise ModelError(f"{where}: the URDF has no <link>")
    inertials = {name: _parse_inertial(elem, where) for name, elem in links.items()}
    joints = [_parse_joint(j, where) for j in joint_elems]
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
                                 f"defined; links are {_listing(links)}")
        if j.child in parent_joint:
            raise ModelError(f"{where}: link {j.child!r} is the child of two joints "
                             f"({parent_joint[j.child].name!r} and {j.name!r}): not a tree")
        parent_joint[j.child] = j
        children[j.parent].append(j)
        if j.type != "fixed" and np.linalg.norm(j.axis) < 1e-12:
            raise ModelError(f"{where}: joint {j.name!r} <axis> xyz: must be non-zero, got "
                             f"{j.axis.tolist()}")
    _refuse_cycles(parent_joint, where)

    roots = [name for name in links if name not in parent_joint]
    if base_link is None:
        if len(roots) != 1:
            raise ModelError(f"{where}: the links form {len(roots)} trees (roots "
                             f"{_listing(roots)}); pass base_link")
        base_link = roots[0]
    elif base_link not in links:
        raise ModelError(f"{where}: unknown base_link {_brief(base_link)}"
                         f"{_near(base_link, links)}; links are {_listing(links)}")

    check_inertia(inertials[base_link].inertia,
                  f"{where}: link {base_link!r} <inertial> <inertia>")
    below = _subtree(base_link, children)
    if tip_link is None:
        leaves = [name for name in below if not children[name]]
        if len(leaves) != 1:
            raise ModelError(f"{where}: {len(leaves)} leaf links below {base_link!r}: "
                             f"{_listing(leaves)}; pass tip_link to choose the chain's end")
        tip_link = leaves[0]
    elif tip_link not in links:
        raise ModelError(f"{where}: unknown tip_link {_brief(tip_link)}{_near(tip_link, links)}; "
                         f"links are {_listing(links)}")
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
    moving_names = {j.name for j in moving}

    # off-chain joints below base_link: locked (a given position, else 0 clipped to limits)
    lockable = {j.name: j for name in below for j in children[name]
                if j.name not in moving_names and j.type != "fixed"}
    for name, value in locked.items():
        if name not in lockable:
            what = ("is on the chain" if name in moving_names else
                    "is fixed" if name in seen_joints else "is not a joint of the file")
            raise ModelError(f"{where}: locked: joint {_brief(name)} {what}; joints off the "
                             f"chain are {_listing(lockable)}")
    positions: dict[str, float] = {}
    for name, j in lockable.items():
        positions[name] = _lock_position(j, locked.get(name), where)

    # placements: fold the fixed transforms into the next moving joint, and the rest into tool
    placement, T_acc = [], np.eye(4)
    for j in chain:
        T_acc = T_acc @ j.origin
        if j.type in _MOVING:
            placement.append(T_acc)
            T_acc = np.eye(4)
    tool = T_acc

    # inertia: each moving link with every body rigidly attached to it once off-chain joints
    # are locked
    mass, com, inertia, merged = [], [], [], {}
    for j in moving:
        group = _rigid_group(j.child, children, moving_names, positions)
        for name, _ in group:
            check_inertia(inertials[name].inertia, f"{where}: link {name!r} <inertial> <inertia>")
        m, c, I = _combine([(inertials[name], T) for name, T in group])
        mass.append(m)
        com.append(c)
        inertia.append(I)
        merged[j.child] = [name for name, _ in group]
    static_group = _rigid_group(base_link, children, moving_names, positions)
    static = [name for name, _ in static_group]
    groups = [(base_link, static_group)] + [
        (j.child, _rigid_group(j.child, children, moving_names, positions)) for j in moving]
    meshes = {kind: {link: [m for name, T in group
                            for m in _meshes(links[name], kind, T, folder, where)]
                     for link, group in groups}
              for kind in ("visual", "collision")}
    ignored = sorted(set(links) - set(below))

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
                      "locked": positions, "static_links": static,
                      "ignored_links": ignored,
                      "visual_meshes": meshes["visual"],
                      "collision_meshes": meshes["collision"]},
            base_link=base_link, tip_link=tip_link,
        )
    except ModelError as exc:
        raise ModelError(f"{where}: {exc}") from None


def _brief(value: object) -> str:
    text = repr(value)
    return text if len(text) <= 80 else text[:80] + "..."


def _near(name: object, names: object) -> str:
    """ " (did you mean ...?)" for a misspelt name, else ""."""
    candidates = [str(n) for n in names]  # type: ignore[attr-defined]
    close = difflib.get_close_matches(str(name)[:200], candidates, n=3)
    return f" (did you mean {', '.join(map(repr, close))}?)" if close else ""


def _listing(names: object, limit: int = 30) -> str:
    """Sorted names for an error message, cut after ``limit``."""
    items = sorted(str(n) for n in names)  # type: ignore[attr-defined]
    if len(items) <= limit:
        return str(items)
    return f"{items[:limit]} and {len(items) - limit} more"


def _refuse_cycles(parent_joint: dict[str, _Joint], where: str) -> None:
    """Raise ModelError if following parent joints from some link comes back to it."""
    state: dict[str, int] = {}  # 1: on the current walk, 2: known to reach a root
    for start in parent_joint:
        path: list[str] = []
        link = start
        while link in parent_joint and state.get(link) is None:
            state[link] = 1
            path.append(link)
            link = parent_joint[link].parent
        if state.get(link) == 1:  # came back onto this walk
            loop = path[path.index(link):]
            joints = [parent_joint[name].name for name in loop]
            raise ModelError(f"{where}: the joints {_listing(joints)} form a cycle through "
                             f"links {_listing(loop)}: a URDF must be a tree")
        for name in path:
            state[name] = 2


def _lock_position(j: _Joint, value: object, where: str) -> float:
    """Position at which the off-chain joint ``j`` is locked [rad or m]."""
    if j.type in ("floating", "planar"):
        if value is not None:
            raise ModelError(f"{where}: locked: joint {j.name!r} is {j.type}; it is locked at "
                             "its origin and takes no position")
        return 0.0
    if value is None:
        lo = j.lower if np.isfinite(j.lower) else -np.inf
        return float(min(max(0.0, lo), j.upper))
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
        raise ModelError(f"{where}: locked: joint {j.name!r}: expected a number, got "
                         f"{_brief(value)}")
    x = float(value)
    if not math.isfinite(x) or not j.lower <= x <= j.upper:
        raise ModelError(f"{where}: locked: joint {j.name!r}: {x} is outside its limits "
                         f"[{j.lower}, {j.upper}]")
    if abs(x) > (MAX_LENGTH if j.type == "prismatic" else MAX_POSITION):
        raise ModelError(f"{where}: locked: joint {j.name!r}: {x} is too large")
    return x


def _joint_motion(j: _Joint, position: float) -> FloatArray:
    """Child link <- joint frame motion M(q) of a locked joint (identity for fixed ones)."""
    M = np.eye(4)
    if j.type == "fixed" or position == 0.0:
        return M
    u = j.axis / np.linalg.norm(j.axis)
    if j.type == "prismatic":
        M[:3, 3] = position * u
        return M
    K = np.array([[0.0, -u[2], u[1]], [u[2], 0.0, -u[0]], [-u[1], u[0], 0.0]])
    M[:3, :3] = np.eye(3) + math.sin(position) * K + (1.0 - math.cos(position)) * K @ K
    return M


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


def _rigid_group(start: str, children: dict[str, list[_Joint]], moving: set[str],
                 positions: dict[str, float]) -> list[tuple[str, FloatArray]]:
    """``start`` and the links reached from it without crossing a moving chain joint (fixed
    joints, and off-chain joints at their locked ``positions``), with their poses in
    ``start``'s frame (``start`` first)."""
    out: list[tuple[str, FloatArray]] = []
    stack = [(start, np.eye(4))]
    while stack:
        name, T = stack.pop()
        out.append((name, T))
        for j in children[name]:
            if j.name not in moving:
                stack.append((j.child, T @ j.origin @ _joint_motion(j, positions.get(j.name,
                                                                                      0.0))))
    return out


# ------------------------------------------------------------------------------ meshes
def _meshes(link: ET.Element, kind: str, T: FloatArray, folder: Path | None,
            where: str) -> list[dict[str, object]]:
    """The ``<mesh>`` elements of ``link``'s ``<visual>`` (or ``<collision>``) elements, with
    ``T`` (armdyn link <- this URDF link) applied to their origins."""
    out: list[dict[str, object]] = []
    name = link.get("name")
    for elem in link.findall(kind):
        mesh = elem.find("geometry/mesh")
        if mesh is None or not mesh.get("filename"):
            continue
        what = f"{where}: link {name!r} <{kind}>"
        scale = _floats(mesh.get("scale"), 3, (1.0, 1.0, 1.0), f"{what} <mesh> scale")
        if max(abs(v) for v in scale) > MAX_LENGTH:
            raise ModelError(f"{what} <mesh> scale: beyond {MAX_LENGTH:g}, got {scale}")
        pose = T @ _origin(elem.find("origin"), what)
        resolved = resolve_mesh(str(mesh.get("filename")), folder)
        out.append({"file": None if resolved is None else str(resolved),
                    "filename": str(mesh.get("filename"))[:1000], "scale": scale,
                    "pose": pose.tolist(), "urdf_link": name})
    return out


def resolve_mesh(filename: str, folder: Path | None) -> Path | None:
    """The file a URDF mesh name points to, or None if there is none.

    ``package://PKG/rest``: ``rest`` under the first folder named PKG among ``folder`` and its
    ancestors (or a folder PKG inside one of them), then inside the ``ROS_PACKAGE_PATH``
    entries; ``file://path`` and plain names: against ``folder`` when relative. The result is
    absolute and normalised (no ``..``)."""
    if len(filename) > 1000 or "\0" in filename:
        return None
    if filename.startswith("package://"):
        pkg, _, rest = filename[len("package://"):].partition("/")
        if not pkg or not rest:
            return None
        roots: list[Path] = []
        for up in (() if folder is None else (folder, *folder.parents)):
            roots += [up] if up.name == pkg else []
            roots.append(up / pkg)
        for entry in os.environ.get("ROS_PACKAGE_PATH", "").split(os.pathsep):
            if entry:
                roots += [Path(entry)] if Path(entry).name == pkg else []
                roots.append(Path(entry) / pkg)
        for root in roots:
            candidate = root / rest
            try:
                if candidate.is_file():
                    return Path(os.path.abspath(candidate))
            except OSError:
                continue
        return None
    path = Path(filename[len("file://"):] if filename.startswith("file://") else filename)
    if not path.is_absolute():
        if folder is None:
            return None
        path = folder / path
    try:
        return Path(os.path.abspath(path)) if path.is_file() else None
    except OSError:  # a name too long for the file system, ...
        return None
