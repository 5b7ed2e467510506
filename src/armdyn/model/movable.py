"""Can a model move? Refuse, at load, an arm whose mass matrix is singular by construction.

Joint i of a serial chain moves the links i … n−1 (its subtree). If they carry no mass (a
prismatic joint) or no inertia about the joint's axis (a revolute joint), the diagonal entry
B_ii of the mass matrix is zero and forward dynamics has no solution: the arm cannot be
simulated or controlled by inverse dynamics. That is what a URDF without ``<inertial>``
elements gives (every mass zero). :func:`immovable_joint` finds such a joint from the model's
arrays alone (at q = 0, the rotor armature left out); :func:`kinematics_only_reason` says why
in one line, and :func:`mark_kinematics_only` keeps the model for kinematics, flagged so that
:class:`armdyn.robot.Robot` refuses its dynamics.
"""

from __future__ import annotations

import numpy as np

from armdyn.model.model import PRISMATIC, Model

__all__ = ["KINEMATICS_ONLY", "immovable_joint", "is_kinematics_only", "kinematics_only_reason",
           "mark_kinematics_only"]

#: the model's ``metadata`` key that marks a model loaded for kinematics only (its value: why)
KINEMATICS_ONLY = "kinematics_only"

#: B_ii [kg·m² or kg] at or below this counts as zero (far below any real link's inertia)
_TOLERANCE = 1e-12


def _subtree_inertia(model: Model, i: int) -> float:
    """B_ii at q = 0 without armature: the inertia of links i … n−1 about joint i's axis
    (revolute) or their mass (prismatic)."""
    axis = model.axis[i]
    T = np.eye(4)
    total = 0.0
    for k in range(i, model.dof):
        if k > i:
            T = T @ model.placement[k]
        m = float(model.mass[k])
        if model.joint_types[i] == PRISMATIC:
            total += m
            continue
        R, p = T[:3, :3], T[:3, 3]
        c = R @ model.com[k] + p
        arm = np.cross(axis, c)
        total += float(axis @ (R @ model.inertia[k] @ R.T) @ axis) + m * float(arm @ arm)
    return total


def immovable_joint(model: Model) -> int:
    """The last joint whose subtree carries no mass or inertia for it (B_ii(0) = 0), or −1."""
    for i in range(model.dof - 1, -1, -1):
        if not _subtree_inertia(model, i) > _TOLERANCE:
            return i
    return -1


def kinematics_only_reason(model: Model) -> str:
    """"" if ``model`` can move, else one line naming the link (and joint) that cannot."""
    i = immovable_joint(model)
    if i < 0:
        return ""
    what = "mass" if model.joint_types[i] == PRISMATIC else "mass or inertia about its axis"
    text = (f"link {model.link_names[i]!r} (moved by joint {model.joint_names[i]!r}) and the "
            f"links beyond it carry no {what}, so the mass matrix is singular")
    massless = [name for name, m in zip(model.link_names, model.mass) if not m > 0.0]
    if massless:
        text += f"; links without mass: {', '.join(repr(n) for n in massless[:10])}"
        if len(massless) > 10:
            text += f" and {len(massless) - 10} more"
    return text


def mark_kinematics_only(model: Model, reason: str) -> Model:
    """``model`` flagged as loaded for kinematics only (``reason``: why its dynamics are
    refused)."""
    meta = dict(model.metadata)
    meta[KINEMATICS_ONLY] = reason or "loaded with kinematics_only=True"
    return model.with_changes(metadata=meta)


def is_kinematics_only(model: Model) -> str:
    """The reason ``model`` was loaded for kinematics only, or "" (a full model)."""
    value = model.metadata.get(KINEMATICS_ONLY, "")
    return str(value) if value else ""
