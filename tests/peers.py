"""Build the peer libraries' models from an armdyn model, for cross-checks.

The peers are independent: Pinocchio gets the chain joint by joint (placements, axes, body
inertias) through its own API; it computes everything else itself.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from armdyn.model.model import Model
from armdyn.model.packed import end_offset


def to_pinocchio(model: Model) -> tuple[pin.Model, int]:
    """A Pinocchio model of ``model`` and the id of its end frame."""
    pm = pin.Model()
    parent = 0
    for i in range(model.dof):
        a = model.axis[i]
        if model.joint_types[i] == 0:
            jm = pin.JointModelRevoluteUnaligned(a[0], a[1], a[2])
        else:
            jm = pin.JointModelPrismaticUnaligned(a[0], a[1], a[2])
        placement = pin.SE3(model.placement[i][:3, :3].copy(), model.placement[i][:3, 3].copy())
        jid = pm.addJoint(parent, jm, placement, model.joint_names[i])
        inertia = pin.Inertia(float(model.mass[i]), model.com[i].copy(), model.inertia[i].copy())
        pm.appendBodyToJoint(jid, inertia, pin.SE3.Identity())
        parent = jid
    pm.armature = np.asarray(model.armature, dtype=float).copy()
    E = end_offset(model)
    fid = pm.addFrame(pin.Frame("end", parent, 0, pin.SE3(E[:3, :3].copy(), E[:3, 3].copy()),
                                pin.FrameType.OP_FRAME))
    pm.gravity = pin.Motion(np.concatenate([model.gravity, np.zeros(3)]))
    return pm, fid
