"""The robot file's meshes the views may draw: regular files of bounded size.

    from armdyn.viz.meshes import bounded_meshes
    model, refused = bounded_meshes(robot.model)   # oversized meshes dropped: file -> why

MuJoCo reads an STL or OBJ whole (a 26 MB OBJ takes it ~8 s and its vertices stay in memory
for every frame), and a mesh path may name a device or a FIFO that never ends. So before the
meshes are handed on, each planned file (:func:`armdyn.model.mjcf.mesh_plan`) must be a regular
file of at most :data:`MAX_MESH_BYTES`, all of them together at most :data:`MAX_TOTAL_BYTES`
(the largest mesh of example-robot-data's 491 STL/OBJ files is 2.8 MB). A file that is not is
dropped from the model's mesh lists, so its link is drawn as the primitives;
:func:`mesh_notice` is the one line that names it and why.
"""

from __future__ import annotations

import dataclasses
import os
import stat
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from armdyn.model.model import Model

__all__ = ["bounded_meshes", "mesh_notice", "MAX_MESH_BYTES", "MAX_TOTAL_BYTES"]

#: the largest mesh file drawn [bytes]
MAX_MESH_BYTES = 10_000_000
#: the most bytes of mesh files drawn for one robot
MAX_TOTAL_BYTES = 50_000_000


def _refusal(file: str, total: int) -> tuple[str | None, int]:
    """(why ``file`` is not drawn or None, its size [bytes])."""
    try:
        info = os.stat(file)
    except OSError as exc:
        return f"cannot read it: {exc.strerror or exc}", 0
    if not stat.S_ISREG(info.st_mode):
        return "not a regular file", 0
    if info.st_size > MAX_MESH_BYTES:
        return f"{info.st_size / 1e6:.1f} MB, more than {MAX_MESH_BYTES / 1e6:g} MB", 0
    if total + info.st_size > MAX_TOTAL_BYTES:
        return f"the meshes together pass {MAX_TOTAL_BYTES / 1e6:g} MB", 0
    return None, int(info.st_size)


def bounded_meshes(model: "Model") -> tuple["Model", dict[str, str]]:
    """``model`` without the meshes that are too large or not regular files (see the module
    docstring; ``model`` itself when every mesh is fine), and those dropped: file -> why."""
    from armdyn.model.mjcf import mesh_plan

    plan, _ = mesh_plan(model)
    files = list(dict.fromkeys(e["file"] for entries in plan.values() for e in entries))
    refused: dict[str, str] = {}
    total = 0
    for file in files:
        why, size = _refusal(file, total)
        if why is None:
            total += size
        else:
            refused[file] = why
    if not refused:
        return model, refused
    meta: dict[str, Any] = dict(model.metadata)
    for key in ("visual_meshes", "collision_meshes"):
        lists = meta.get(key)
        if isinstance(lists, dict):
            meta[key] = {link: [e for e in entries if e.get("file") not in refused]
                         for link, entries in lists.items()}
    return dataclasses.replace(model, metadata=meta), refused


def mesh_notice(refused: dict[str, str], unused: list[str]) -> str | None:
    """One line naming the meshes not drawn: ``refused`` (file -> why, from
    :func:`bounded_meshes`) and ``unused`` (missing, or not STL/OBJ with no stand-in:
    :func:`armdyn.model.mjcf.mesh_plan`); None if there are none."""
    parts = [f"{Path(f).name} ({why})" for f, why in refused.items()]
    if unused:
        names = ", ".join(Path(u).name for u in unused[:3]) + (" ..." if len(unused) > 3 else "")
        parts.append(f"missing, or not STL/OBJ: {names}")
    if not parts:
        return None
    shown = "; ".join(parts[:4]) + (" ..." if len(parts) > 4 else "")
    return (f"armdyn: {len(refused) + len(unused)} mesh file(s) of the robot cannot be drawn "
            f"({shown}); those links are drawn as primitives")
