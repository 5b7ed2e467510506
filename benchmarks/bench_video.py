"""Seconds of video per second of wall time: the circle's video at 640x480, 30 fps.

    MUJOCO_GL=egl python benchmarks/bench_video.py     # writes benchmarks/results/video.json

Three ways of making the same MP4 from the same log, in this process, medians of repeats after
one warm-up: armdyn's MuJoCo replay (`render_video`, arm + reference path + trace + time stamp),
its matplotlib stick-figure fallback, and the peer floor: MuJoCo's own `Renderer` drawing the
bare exported model at the same states and imageio writing it (what any replay must at least
cost). CPU time (this process, all threads) is reported beside the wall time: on a shared
machine it shows what the work costs when the wall time is stretched by other load.
Target: the circle's video (6.6 s, 200 frames) in under 10 s of wall time on 2 cores.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import tempfile
import time
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")

HERE = Path(__file__).resolve().parent


def _cpu() -> float:
    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime


def _median_wall(fn, repeats: int) -> tuple[float, float]:  # type: ignore[no-untyped-def]
    """Median wall time [s] and median CPU time of this process (all its threads) [s]."""
    fn()
    walls, cpus = [], []
    for _ in range(repeats):
        t0, c0 = time.perf_counter(), _cpu()
        fn()
        walls.append(time.perf_counter() - t0)
        cpus.append(_cpu() - c0)
    return statistics.median(walls), statistics.median(cpus)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--out", default=str(HERE / "results" / "video.json"))
    a = ap.parse_args()

    import imageio.v2 as imageio
    import mujoco
    import numpy as np

    from armdyn.experiments import load_scenario, run_scenario
    from armdyn.model.mjcf import mujoco_model
    from armdyn.viz.video import frame_indices, render_video

    result = run_scenario(load_scenario("circle"))
    log, robot = result.log, result.built.robot
    fps, w, h = 30.0, 640, 480
    idx = frame_indices(log.t, fps)
    video_s = float(log.t[idx[-1]])
    res: dict = {"scenario": "circle", "width": w, "height": h, "fps": fps,
                 "frames": int(idx.size), "video_s": video_s, "repeats": a.repeats,
                 "MUJOCO_GL": os.environ.get("MUJOCO_GL"), "cpus": os.cpu_count()}

    with tempfile.TemporaryDirectory() as tmp:
        for renderer in ("mujoco", "matplotlib"):
            path = Path(tmp) / f"{renderer}.mp4"
            wall, cpu = _median_wall(lambda: render_video(log, robot, path, fps=fps, width=w,
                                                          height=h, renderer=renderer), a.repeats)
            res[renderer] = {"wall_s": wall, "cpu_s": cpu, "video_s_per_wall_s": video_s / wall}

        def peer() -> None:
            m = mujoco_model(robot.model)
            d = mujoco.MjData(m)
            r = mujoco.Renderer(m, height=h, width=w)
            writer = imageio.get_writer(Path(tmp) / "peer.mp4", format="FFMPEG", mode="I",
                                        fps=fps, codec="libx264", quality=7, macro_block_size=16)
            try:
                for k in idx:
                    d.qpos[:] = log.q[k]
                    mujoco.mj_kinematics(m, d)
                    r.update_scene(d)
                    writer.append_data(np.asarray(r.render()))
            finally:
                writer.close()
                r.close()

        wall, cpu = _median_wall(peer, a.repeats)
        res["peer_mujoco_renderer"] = {"wall_s": wall, "cpu_s": cpu, "video_s_per_wall_s": video_s / wall}
    res["ratio_armdyn_to_peer_wall"] = res["mujoco"]["wall_s"] / res["peer_mujoco_renderer"]["wall_s"]
    res["load_average_1min"] = os.getloadavg()[0]
    res["target_wall_s"] = 10.0
    res["target_met"] = bool(res["mujoco"]["wall_s"] < 10.0)
    for k in ("mujoco", "matplotlib", "peer_mujoco_renderer"):
        r = res[k]
        print(f"{k:22s}: {video_s:.2f} s of video ({idx.size} frames) in {r['wall_s']:.2f} s "
              f"-> {r['video_s_per_wall_s']:.2f} s video / s wall (CPU {r['cpu_s']:.2f} s)")
    print(f"armdyn / peer wall: {res['ratio_armdyn_to_peer_wall']:.2f}; target < 10 s: "
          f"{'met' if res['target_met'] else 'MISSED'}")
    Path(a.out).parent.mkdir(parents=True, exist_ok=True)
    Path(a.out).write_text(json.dumps(res, indent=2))
    print(f"wrote {a.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
