"""The robot file's meshes in the browser view, the same ones ``--video`` draws.

    meshes = LinkMeshes.make(server, robot, q, err=sys.stderr)   # None: the robot has none
    meshes.set(q)                                                 # pose them at q

The meshes are those of :func:`armdyn.model.mjcf.mesh_plan` (STL/OBJ visuals, else the link's
STL/OBJ collision mesh), within :func:`armdyn.viz.meshes.bounded_meshes`'s size limits, read
with trimesh (a dependency of viser), scaled as the URDF says and placed at each link's frame
times the mesh's pose in it; coloured like the video's links (grey and orange, alternating by
link). A mesh that cannot be read is left out, with one line on ``err`` naming it.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any, TextIO

import numpy as np
from numpy.typing import NDArray

if TYPE_CHECKING:
    from armdyn.robot import Robot

__all__ = ["LinkMeshes", "read_mesh"]

_GREY = (128, 128, 128)        # the exported MJCF's link colours (rgba 0.5 0.5 0.5, 1 0.5 0.1)
_ORANGE = (255, 128, 26)


def read_mesh(file: str, scale: list[float]) -> tuple[NDArray[np.float32], NDArray[np.uint32]]:
    """(V, 3) vertices [m], scaled, and (F, 3) triangles of an STL or OBJ file.

    Raises:
        ValueError: the file cannot be read as a triangle mesh (naming it)."""
    import trimesh

    try:
        mesh = trimesh.load(file, force="mesh", process=False)
        vertices = np.asarray(mesh.vertices, dtype=np.float64) * np.asarray(scale, dtype=float)
        faces = np.asarray(mesh.faces, dtype=np.int64)
    except Exception as exc:  # noqa: BLE001 - trimesh raises many kinds for a bad file
        raise ValueError(f"{Path(file).name}: not a readable mesh "
                         f"({' '.join(str(exc).split())[:100] or type(exc).__name__})") from None
    if faces.ndim != 2 or faces.shape[1] != 3 or not len(faces) or not np.isfinite(vertices).all():
        raise ValueError(f"{Path(file).name}: no triangles to draw")
    if faces.min() < 0 or faces.max() >= len(vertices):
        raise ValueError(f"{Path(file).name}: a face names a vertex that is not there")
    return vertices.astype(np.float32), faces.astype(np.uint32)


def _wxyz(R: NDArray[np.float64]) -> NDArray[np.float64]:
    from armdyn.kinematics.rotations import rotation_to_quaternion

    return rotation_to_quaternion(R)


class LinkMeshes:
    """Scene nodes of the robot's meshes, one per mesh, posed with the links."""

    def __init__(self, server: Any, robot: "Robot",
                 items: list[tuple[int, NDArray[np.float64], Any]]) -> None:
        self.server, self.robot = server, robot
        #: (link index into robot.link_poses, link <- mesh pose (4, 4), viser handle)
        self.items = items

    @classmethod
    def make(cls, server: Any, robot: "Robot", q: NDArray[np.float64], err: TextIO,
             prefix: str = "/arm/mesh") -> "LinkMeshes | None":
        """The robot's meshes in the scene at q, or None where it has none to draw."""
        from armdyn.model.mjcf import mesh_plan
        from armdyn.viz.meshes import bounded_meshes, mesh_notice

        model, refused = bounded_meshes(robot.model)
        plan, unused = mesh_plan(model)
        notice = mesh_notice(refused, unused)
        if notice:
            err.write(notice + "\n")
        if not any(plan.values()):
            return None
        poses = robot.link_poses(q)
        links = (model.base_link, *model.link_names)
        items: list[tuple[int, NDArray[np.float64], Any]] = []
        bad: list[str] = []
        for i, link in enumerate(links[: poses.shape[0]]):
            for entry in plan.get(link, []):
                try:
                    vertices, faces = read_mesh(entry["file"], entry["scale"])
                except ValueError as exc:
                    bad.append(str(exc))
                    continue
                T = poses[i] @ entry["pose"]
                handle = server.scene.add_mesh_simple(
                    f"{prefix}/{len(items)}", vertices, faces,
                    color=_GREY if i % 2 == 0 else _ORANGE, side="double", cast_shadow=False,
                    receive_shadow=False,
                    position=T[:3, 3], wxyz=_wxyz(T[:3, :3]))
                items.append((i, np.asarray(entry["pose"], dtype=float), handle))
        if bad:
            err.write(f"armdyn view: {len(bad)} mesh file(s) not drawn ({'; '.join(bad[:3])}"
                      f"{' ...' if len(bad) > 3 else ''})\n")
        return cls(server, robot, items) if items else None

    def set(self, q: NDArray[np.float64]) -> None:
        """Pose every mesh at q (call inside the server's ``atomic()``)."""
        poses = self.robot.link_poses(q)
        for i, pose, handle in self.items:
            T = poses[i] @ pose
            handle.position, handle.wxyz = T[:3, 3], _wxyz(T[:3, :3])
