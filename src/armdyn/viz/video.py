"""A video of one run, replayed from its log: MuJoCo offscreen, or a matplotlib stick figure.

    from armdyn.viz.video import render_video
    info = render_video(result.log, result.built.robot, "circle.mp4")   # or ".gif"
    info.frames, info.renderer                                          # 199, "mujoco"

What is drawn: the arm from the exported MJCF (:func:`armdyn.model.mjcf.to_mjcf`): the URDF's
meshes where the robot file has them (``to_mjcf(meshes=True)``: STL/OBJ visuals, else the
link's STL collision mesh; a one-line notice names meshes that cannot be drawn), elsewhere its
primitive geometry sized from the links; the reference path (green) and the end-effector trace up to
the frame's time (blue), the payload (a blue sphere) while the plant carries it, and a time
stamp. The scene is turned so that the model's gravity points down on screen; the camera frames
the arm and the paths. Frames are taken at ``fps`` from the log (nearest physics sample), so the
video plays in real time for ``speed`` = 1; ``frames = floor(duration · fps / speed) + 1``.

The renderer is MuJoCo's offscreen OpenGL (``MUJOCO_GL=egl`` or ``osmesa``; set before MuJoCo is
first imported, see :func:`prepare_gl`). Where MuJoCo or a GL context is not available, the
same video is drawn as a matplotlib 3D stick figure (joint origins joined by lines), with a
one-line notice on ``err``. Files are written by imageio (+ imageio-ffmpeg for MP4): the
``armdyn[video]`` extra.
"""

from __future__ import annotations

import math
import os
import sys
import xml.etree.ElementTree as ET
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, TextIO

import numpy as np
from numpy.typing import NDArray

if TYPE_CHECKING:
    from armdyn.model.model import Model
    from armdyn.robot import Robot
    from armdyn.sim.log import SimLog

FloatArray = NDArray[np.float64]

__all__ = ["VideoInfo", "render_video", "frame_indices", "prepare_gl", "mujoco_frames",
           "stick_frames", "SUFFIXES"]

#: the file types a video can be written as
SUFFIXES = (".mp4", ".gif")
_REF_RGBA = np.array([0.1, 0.7, 0.3, 1.0], dtype=np.float32)     # green: apart from the links
_SKY = np.array([226, 231, 239], dtype=np.uint8)
_ACT_RGBA = np.array([0.15, 0.45, 0.95, 1.0], dtype=np.float32)


@dataclass(frozen=True)
class VideoInfo:
    """What :func:`render_video` wrote.

    Attributes:
        path: the file.
        frames: number of frames.
        fps: frames per second.
        width, height: frame size [px].
        renderer: ``"mujoco"`` or ``"matplotlib"``.
        duration_s: simulated time the video covers [s].
    """

    path: Path
    frames: int
    fps: float
    width: int
    height: int
    renderer: str
    duration_s: float


def prepare_gl() -> None:
    """Choose MuJoCo's offscreen GL (EGL) where none is chosen and there is no display.

    Call before MuJoCo is first imported; MuJoCo reads ``MUJOCO_GL`` on import."""
    if "MUJOCO_GL" not in os.environ and not os.environ.get("DISPLAY"):
        os.environ["MUJOCO_GL"] = "egl"
        os.environ.setdefault("PYOPENGL_PLATFORM", "egl")


def _imageio() -> Any:
    try:
        import imageio.v2 as imageio
    except ImportError as exc:
        raise ImportError("writing a video needs imageio: pip install 'armdyn[video]'") from exc
    return imageio


def frame_indices(t: FloatArray, fps: float, speed: float = 1.0) -> NDArray[np.int64]:
    """Indices into the log's samples ``t`` [s] of the frames at ``fps`` [1/s] (nearest sample).

    ``speed`` > 1 plays faster than real time."""
    if not (math.isfinite(fps) and fps > 0):
        raise ValueError(f"fps: must be a finite number > 0, got {fps}")
    if not (math.isfinite(speed) and speed > 0):
        raise ValueError(f"speed: must be a finite number > 0, got {speed}")
    duration = float(t[-1] - t[0])
    count = int(math.floor(duration * fps / speed + 1e-9)) + 1
    times = t[0] + speed * np.arange(count) / fps
    idx = np.searchsorted(t, times)
    idx = np.clip(idx, 0, t.size - 1)
    prev = np.clip(idx - 1, 0, t.size - 1)
    nearer = np.abs(t[prev] - times) <= np.abs(t[idx] - times)
    return np.where(nearer, prev, idx).astype(np.int64)


def _model_of(robot: "Robot | Model") -> "Model":
    return getattr(robot, "model", robot)


def _upright_mjcf(model: "Model", payload_kg: float, payload_com: FloatArray,
                  meshes: bool = False) -> str:
    """The exported MJCF, its world turned so that gravity is −z (MuJoCo's free camera is
    z-up), with a light for the picture (the floor is added per frame; no skybox: the empty
    background is filled in by :func:`_stamp`, a third cheaper than drawing a sky).
    Physics is not run on it."""
    from armdyn.kinematics.rotations import rotation_to_quaternion
    from armdyn.model.mjcf import to_mjcf

    xml = to_mjcf(model, payload_mass=payload_kg, payload_com=payload_com, meshes=meshes)
    root = ET.fromstring(xml)
    option = root.find("option")
    g = np.array([float(x) for x in (option.get("gravity", "0 0 -9.81") if option is not None
                                     else "0 0 -9.81").split()])
    down = g / np.linalg.norm(g) if np.linalg.norm(g) > 0 else np.array([0.0, 0.0, -1.0])
    R = _rotation_onto(down, np.array([0.0, 0.0, -1.0]))
    world = root.find("worldbody")
    assert world is not None
    turned = ET.Element("body", name="armdyn_view_upright",
                        quat=" ".join(repr(float(x)) for x in rotation_to_quaternion(R)))
    for child in list(world):
        world.remove(child)
        turned.append(child)
    world.append(turned)
    # joint spheres of consecutive bodies often sit at one point (DH frames with a = d = 0):
    # grow each body's sphere a little so that they do not z-fight
    for depth, body in enumerate(turned.iter("body")):
        for geom in body.findall("geom"):
            if geom.get("type") != "sphere":
                continue
            grow = 2.2 if body.get("name") == "payload" else 1.0 + 0.04 * depth
            geom.set("size", repr(float(geom.get("size", "0.01")) * grow))
    world.insert(0, ET.Element("light", name="armdyn_view_light", directional="true",
                               pos="0 0 3", dir="0 0.3 -1", diffuse="0.6 0.6 0.6"))
    vis = ET.SubElement(root, "visual")
    ET.SubElement(vis, "quality", shadowsize="0", offsamples="2", numslices="16", numstacks="8")
    ET.SubElement(vis, "headlight", ambient="0.45 0.45 0.45", diffuse="0.5 0.5 0.5")
    return ET.tostring(root, encoding="unicode")


def _compiled(mujoco: Any, model: "Model", payload_kg: float, payload_com: FloatArray,
              err: TextIO) -> Any:
    """The MjModel of :func:`_upright_mjcf`, with meshes where the model has usable ones."""
    from armdyn.model.mjcf import mesh_plan
    from armdyn.viz.meshes import bounded_meshes, mesh_notice

    model, refused = bounded_meshes(model)
    plan, unused = mesh_plan(model)
    notice = mesh_notice(refused, unused)
    if notice:
        err.write(notice + "\n")
    if any(plan.values()):
        try:
            return mujoco.MjModel.from_xml_string(_upright_mjcf(model, payload_kg, payload_com,
                                                                meshes=True))
        except ValueError as exc:
            err.write(f"armdyn: MuJoCo refused the robot's meshes "
                      f"({' '.join(str(exc).split())[:120]}); drawing primitives\n")
    return mujoco.MjModel.from_xml_string(_upright_mjcf(model, payload_kg, payload_com))


def _rotation_onto(a: FloatArray, b: FloatArray) -> FloatArray:
    """(3, 3) rotation taking unit vector ``a`` onto unit vector ``b`` (about a × b; for
    opposite vectors, a half turn about any axis normal to a)."""
    from armdyn.kinematics.rotations import rotation_about_axis

    axis = np.cross(a, b)
    angle = math.atan2(float(np.linalg.norm(axis)), float(np.dot(a, b)))
    if np.linalg.norm(axis) < 1e-12:
        if angle < 1.0:
            return np.eye(3)
        axis = np.cross(a, [1.0, 0.0, 0.0])
        if np.linalg.norm(axis) < 1e-6:
            axis = np.cross(a, [0.0, 1.0, 0.0])
    return rotation_about_axis(axis, angle)


def _decimate(P: FloatArray, count: int) -> FloatArray:
    if P.shape[0] <= count:
        return P
    idx = np.unique(np.linspace(0, P.shape[0] - 1, count).round().astype(int))
    return P[idx]


def _stamp(frame: NDArray[np.uint8], text: str) -> NDArray[np.uint8]:
    """``frame`` (changed in place) with MuJoCo's black background made light and ``text`` in
    its top-left corner (Pillow, a matplotlib dependency, drawing on that corner only)."""
    from PIL import Image, ImageDraw, ImageFont

    empty = (frame[..., 0] | frame[..., 1] | frame[..., 2]) == 0      # MuJoCo clears to black
    np.copyto(frame, _SKY, where=empty[..., None])
    size = max(12, frame.shape[0] // 28)
    try:
        font = ImageFont.load_default(size=size)
    except TypeError:  # Pillow < 10.1
        font = ImageFont.load_default()
    h, w = min(frame.shape[0], 3 * size), min(frame.shape[1], 16 * size)
    corner = Image.fromarray(np.ascontiguousarray(frame[:h, :w]))
    draw = ImageDraw.Draw(corner)
    x0, y0, x1, y1 = draw.textbbox((10, 8), text, font=font)
    draw.rectangle((x0 - 5, y0 - 4, x1 + 5, y1 + 4), fill=(255, 255, 255))
    draw.text((10, 8), text, fill=(20, 20, 20), font=font)
    frame[:h, :w] = np.asarray(corner)
    return frame


def mujoco_frames(log: "SimLog", robot: "Robot | Model", indices: NDArray[np.int64], *,
                  width: int = 640, height: int = 480, label: str = "",
                  err: TextIO | None = None) -> Iterator[NDArray[np.uint8]]:
    """(height, width, 3) uint8 frames of the log's samples ``indices``, rendered by MuJoCo,
    with the robot's meshes where it has them (a one-line notice on ``err``, default stderr,
    for meshes that cannot be drawn, and for mesh files MuJoCo refuses: then primitives).

    Raises:
        ImportError: mujoco is not installed.
        RuntimeError / mujoco.FatalError: no OpenGL context can be made (no GL).
    """
    import mujoco

    model = _model_of(robot)
    payload = float(log.plant.payload_kg)
    m = _compiled(mujoco, model, payload, np.asarray(log.plant.payload_com_m, dtype=float),
                  sys.stderr if err is None else err)
    d = mujoco.MjData(m)
    # the joints of the arm, in the model's order (hinge/slide, by name)
    ids = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, name) for name in model.joint_names]
    if min(ids) < 0:  # an export that renamed the joints: its moving joints in chain order
        moving = (int(mujoco.mjtJoint.mjJNT_HINGE), int(mujoco.mjtJoint.mjJNT_SLIDE))
        ids = [j for j in range(m.njnt) if int(m.jnt_type[j]) in moving][: log.dof]
    if len(ids) != log.dof:
        raise ValueError(f"robot: the exported model has {len(ids)} moving joints, the log {log.dof}")
    qadr = np.array([m.jnt_qposadr[j] for j in ids], dtype=int)
    site = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, "end_effector")
    site = site if site >= 0 else m.nsite - 1
    payload_geoms = np.zeros(0, dtype=int)
    if payload > 0:
        body = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "payload")
        payload_geoms = np.flatnonzero(m.geom_bodyid == body)
    rgba0 = m.geom_rgba.copy()

    # world <- base from the end-frame pose at the first sample (the base is fixed)
    d.qpos[qadr] = log.q[0]
    mujoco.mj_kinematics(m, d)
    T_ws = np.eye(4)
    T_ws[:3, :3] = d.site_xmat[site].reshape(3, 3)
    T_ws[:3, 3] = d.site_xpos[site]
    T_bs = np.eye(4)
    T_bs[:3, :3] = log.rotation[0]
    T_bs[:3, 3] = log.position[0]
    T_wb = T_ws @ np.linalg.inv(T_bs)
    world = lambda P: P @ T_wb[:3, :3].T + T_wb[:3, 3]  # noqa: E731
    ref_w = world(log.position_ref)
    act_w = world(log.position)

    # camera: frame the arm's bodies over the run and both paths
    pts = [ref_w, act_w]
    for k in np.linspace(0, log.t.size - 1, 12).round().astype(int):
        d.qpos[qadr] = log.q[k]
        mujoco.mj_kinematics(m, d)
        pts.append(d.xpos[1:].copy())
    allp = np.vstack(pts)
    lo, hi = allp.min(axis=0), allp.max(axis=0)
    centre = 0.5 * (lo + hi)
    radius = max(0.5 * float(np.linalg.norm(hi - lo)), 0.05)
    cam = mujoco.MjvCamera()
    cam.type = mujoco.mjtCamera.mjCAMERA_FREE
    cam.lookat[:] = centre
    cam.azimuth, cam.elevation = 135.0, -25.0
    fovy = float(m.vis.global_.fovy)
    cam.distance = 1.25 * radius / math.sin(math.radians(0.5 * fovy))

    path_ref = _decimate(ref_w, 200)
    trace_every = max(1, log.t.size // 200)
    geom_budget = 2 * 200 + 220 + m.ngeom + 50
    renderer = mujoco.Renderer(m, height=height, width=width, max_geom=geom_budget)
    opt = mujoco.MjvOption()
    try:
        scene = renderer.scene
        scene.flags[int(mujoco.mjtRndFlag.mjRND_SHADOW)] = False
        scene.flags[int(mujoco.mjtRndFlag.mjRND_REFLECTION)] = False
        z_floor = float(lo[2] - 0.15 * radius)      # a floor under everything (gravity is −z)
        for k in indices:
            d.qpos[qadr] = log.q[k]
            mujoco.mj_kinematics(m, d)
            if payload_geoms.size:
                held = bool(log.payload_attached[k])
                m.geom_rgba[payload_geoms, 3] = rgba0[payload_geoms, 3] if held else 0.0
            renderer.update_scene(d, camera=cam, scene_option=opt)
            _add_floor(scene, centre, z_floor, 12.0 * radius)
            _add_polyline(scene, path_ref, 3.0, _REF_RGBA)
            trace = act_w[: k + 1: trace_every]
            if trace.shape[0] >= 1:
                trace = np.vstack([trace, act_w[k]])
            _add_polyline(scene, _decimate(trace, 200), 4.0, _ACT_RGBA)
            frame = renderer.render()
            yield _stamp(frame, f"{label}t = {log.t[k]:6.2f} s")
    finally:
        renderer.close()


def _add_floor(scene: Any, centre: FloatArray, z: float, half: float) -> None:
    import mujoco

    if scene.ngeom >= scene.maxgeom:
        return
    g = scene.geoms[scene.ngeom]
    # the third size is the plane's render grid spacing: one cell keeps it cheap
    mujoco.mjv_initGeom(g, int(mujoco.mjtGeom.mjGEOM_PLANE), np.array([half, half, 2.0 * half]),
                        np.array([centre[0], centre[1], z]), np.eye(3).ravel(),
                        np.array([0.80, 0.82, 0.85, 1.0], dtype=np.float32))
    g.emission = 0.15
    scene.ngeom += 1


def _add_polyline(scene: Any, P: FloatArray, width: float, rgba: NDArray[np.float32]) -> None:
    """Line segments [px wide] through the points ``P`` (world frame [m]) in the scene."""
    import mujoco

    cap = int(mujoco.mjtGeom.mjGEOM_LINE)
    for a, b in zip(P[:-1], P[1:]):
        if scene.ngeom >= scene.maxgeom:
            return
        if np.linalg.norm(b - a) < 1e-9:
            continue
        g = scene.geoms[scene.ngeom]
        mujoco.mjv_initGeom(g, cap, np.zeros(3), np.zeros(3), np.eye(3).ravel(), rgba)
        mujoco.mjv_connector(g, cap, width, a, b)
        scene.ngeom += 1


def stick_frames(log: "SimLog", robot: "Robot | Model", indices: NDArray[np.int64], *,
                 width: int = 640, height: int = 480, label: str = "") -> Iterator[NDArray[np.uint8]]:
    """The same frames drawn with matplotlib's 3D axes (no GL): joint origins joined by lines,
    the reference path, the trace, the payload, gravity down."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    from armdyn.experiments.plots import gravity_view_axes
    from armdyn.robot import Robot

    rb = robot if isinstance(robot, Robot) else Robot(robot)
    model = rb.model
    h1, h2, v, inverted = gravity_view_axes(np.asarray(model.gravity, dtype=float))
    order = [h1, h2, v]
    chains = [np.vstack([rb.link_poses(log.q[k])[:, :3, 3],
                         rb.forward_kinematics(log.q[k])[:3, 3]]) for k in indices]
    allp = np.vstack(chains + [log.position_ref, log.position])
    lo, hi = allp.min(axis=0), allp.max(axis=0)
    half = 0.55 * float(np.max(hi - lo)) or 0.1
    mid = 0.5 * (lo + hi)
    dpi = 100
    fig = Figure(figsize=(width / dpi, height / dpi), dpi=dpi)
    canvas = FigureCanvasAgg(fig)
    ax = fig.add_axes((0.0, 0.0, 1.0, 1.0), projection="3d")
    sel = lambda P: (P[:, order[0]], P[:, order[1]], P[:, order[2]])  # noqa: E731
    ax.plot(*sel(log.position_ref), color="tab:green", lw=1.2, ls="--")
    trace, = ax.plot([], [], [], color="tab:blue", lw=1.5)
    arm, = ax.plot([], [], [], "-o", color="0.35", lw=4, ms=5, mfc="tab:orange")
    load, = ax.plot([], [], [], "o", color="tab:blue", ms=9)
    ax.set_xlim(mid[h1] - half, mid[h1] + half)
    ax.set_ylim(mid[h2] - half, mid[h2] + half)
    zl = (mid[v] - half, mid[v] + half)
    ax.set_zlim(*(zl[::-1] if inverted else zl))
    ax.set_box_aspect((1, 1, 1))
    ax.set_xlabel(f"{'xyz'[h1]} [m]")
    ax.set_ylabel(f"{'xyz'[h2]} [m]")
    ax.set_zlabel(f"{'xyz'[v]} [m]")
    ax.view_init(elev=18, azim=-50)
    stamp = fig.text(0.02, 0.96, "", fontsize=11, va="top",
                     bbox=dict(facecolor="white", edgecolor="none"))
    for k, chain in zip(indices, chains):
        arm.set_data_3d(*sel(chain))
        tr = log.position[: k + 1]
        trace.set_data_3d(*sel(tr))
        if bool(log.payload_attached[k]) and log.plant.payload_kg > 0:
            load.set_data_3d(*sel(log.position[k: k + 1]))
        else:
            load.set_data_3d([], [], [])
        stamp.set_text(f"{label}t = {log.t[k]:6.2f} s")
        canvas.draw()
        yield np.asarray(canvas.buffer_rgba())[:, :, :3].copy()


def render_video(log: "SimLog", robot: "Robot | Model", path: str | Path, *, fps: float = 30.0,
                 width: int = 640, height: int = 480, speed: float = 1.0, label: str = "",
                 renderer: str = "auto", err: TextIO | None = None) -> VideoInfo:
    """Write the run in ``log`` as a video (``.mp4`` or ``.gif``) at ``path``.

    Args:
        log: the run (a :class:`~armdyn.sim.SimLog`, e.g. ``SimLog.load(".../log.npz")``).
        robot: the Robot or Model the run was made with.
        fps: frames per second; ``speed``: playback speed (1 = real time).
        width, height: frame size [px] (MP4: multiples of 16 keep every pixel).
        label: text put before the time stamp (e.g. the scenario's name).
        renderer: ``"auto"`` (MuJoCo, else matplotlib), ``"mujoco"`` or ``"matplotlib"``.
        err: where the one-line notice of a fallback goes (default stderr).

    Raises:
        ValueError: a bad suffix, size, fps, speed or renderer; a log with < 2 samples.
        VideoWriteError (an OSError): a target that is a directory or cannot be made, or a
            file that could not be written whole (an earlier file is kept, nothing is left
            behind; :mod:`armdyn.viz.video_file`).
        ImportError: imageio (``armdyn[video]``) is not installed; or ``renderer="mujoco"``
            without mujoco.
    """
    from armdyn.viz.video_file import check_target, write_frames

    out = Path(path)
    suffix = out.suffix.lower()
    if suffix not in SUFFIXES:
        raise ValueError(f"video: the file must end in {' or '.join(SUFFIXES)}, got {out.name!r}")
    if renderer not in ("auto", "mujoco", "matplotlib"):
        raise ValueError(f"renderer: must be auto, mujoco or matplotlib, got {renderer!r}")
    if width < 16 or height < 16:
        raise ValueError(f"video size: at least 16 x 16 px, got {width} x {height}")
    if log.t.size < 2:
        raise ValueError("log: fewer than 2 samples; nothing to show")
    check_target(out, "video")
    _imageio()
    if suffix == ".mp4":
        try:
            import imageio_ffmpeg  # noqa: F401
        except ImportError as exc:
            raise ImportError("writing an MP4 needs imageio-ffmpeg: pip install 'armdyn[video]'") \
                from exc
    idx = frame_indices(np.asarray(log.t), fps, speed)
    stream = sys.stderr if err is None else err
    frames: Iterator[NDArray[np.uint8]] | None = None
    used = "matplotlib"
    if renderer in ("auto", "mujoco"):
        prepare_gl()
        try:
            gen = mujoco_frames(log, robot, idx, width=width, height=height, label=label,
                                err=stream)
            first = next(gen)
            frames = _chain(first, gen)
            used = "mujoco"
        except ImportError as exc:  # mujoco absent, or its GL platform's library missing
            if renderer == "mujoco":
                raise ImportError(f"renderer mujoco: cannot import mujoco ({exc}): "
                                  "pip install 'armdyn[video]'") from None
            stream.write(f"armdyn: MuJoCo cannot render here ({' '.join(str(exc).split())[:120]});"
                         " drawing the video as a matplotlib stick figure\n")
        except Exception as exc:  # no GL context (mujoco.FatalError, RuntimeError, ...)
            if renderer == "mujoco":
                raise
            stream.write(f"armdyn: no OpenGL for MuJoCo ({' '.join(str(exc).split())[:120]}); "
                         "drawing the video as a matplotlib stick figure\n")
    if frames is None:
        frames = stick_frames(log, robot, idx, width=width, height=height, label=label)
    count = write_frames(frames, out, fps=fps, width=width, height=height)
    return VideoInfo(path=out, frames=count, fps=float(fps), width=width, height=height,
                     renderer=used, duration_s=float(log.t[idx[-1]] - log.t[0]))


def _chain(first: NDArray[np.uint8], rest: Iterator[NDArray[np.uint8]]) -> Iterator[NDArray[np.uint8]]:
    yield first
    yield from rest
