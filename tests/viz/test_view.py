"""`armdyn view`: a run, a sweep or a robot served on 127.0.0.1 and rendered by a real browser."""

from __future__ import annotations

import io
import re
import shutil
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from viz_helpers import env_with_src, stderr_lines

pytest.importorskip("viser", reason="the view extra is absent: pip install 'armdyn[view]'")

from armdyn.viz.browser import find_chromium  # noqa: E402
from armdyn.viz.view import open_view  # noqa: E402

needs_chromium = pytest.mark.skipif(find_chromium() is None,
                                    reason="no chromium: run scripts/install_gl_chromium.sh")


def _listening(port: int) -> list[str]:
    """Local addresses (hex, as /proc/net/tcp{,6} gives them) listening on ``port``."""
    out = []
    for table in ("/proc/net/tcp", "/proc/net/tcp6"):
        try:
            rows = Path(table).read_text().splitlines()[1:]
        except OSError:
            continue
        for row in rows:
            cols = row.split()
            addr, p = cols[1].rsplit(":", 1)
            if int(p, 16) == port and cols[3] == "0A":   # 0A: LISTEN
                out.append(addr)
    return out


def test_run_view_binds_only_loopback_and_stops_cleanly(run_dir):
    if not Path("/proc/net/tcp").exists():
        pytest.skip("no /proc/net/tcp to read the listening sockets from")
    before = {t.name for t in threading.enumerate()}
    view = open_view(run_dir)
    try:
        assert view.url == f"http://127.0.0.1:{view.port}"
        addrs = _listening(view.port)
        assert addrs == ["0100007F"]                  # 127.0.0.1 only, no IPv6, no 0.0.0.0
    finally:
        view.stop()
    time.sleep(0.5)
    assert _listening(view.port) == []
    assert "armdyn-view-player" not in {t.name for t in threading.enumerate()} - before


def test_the_page_is_served_locally_and_nothing_is_shared(run_dir):
    import urllib.request

    view = open_view(run_dir)
    try:
        with urllib.request.urlopen(view.url, timeout=30) as r:
            page = r.read().decode("utf-8", "replace")
        # the client is one self-contained page: no script, style or font from another host
        refs = set(re.findall(r"(?:src|href)=[\"'](https?://[^\"']+)", page))
        assert refs == set(), refs
        assert view.server.request_share_url() is None          # no tunnel to a public relay
    finally:
        view.stop()


def test_the_time_slider_moves_the_arm(run_dir, short_run):
    view = open_view(run_dir)
    try:
        assert view.kind == "run" and view.time_slider is not None
        assert view.time_slider.max == pytest.approx(short_run.log.duration)
        view.time_slider.value = 0.0
        time.sleep(0.3)
        tip0 = np.array(view.arm.joints[-1].position)
        view.time_slider.value = 1.5          # as a user dragging the slider: on_update runs
        deadline = time.monotonic() + 5.0
        while time.monotonic() < deadline and np.allclose(view.arm.joints[-1].position, tip0):
            time.sleep(0.05)
        tip1 = np.array(view.arm.joints[-1].position)
        k = int(np.searchsorted(short_run.log.t, 1.5))
        assert np.linalg.norm(tip1 - tip0) > 0.02
        assert np.allclose(tip1, short_run.log.position[k], atol=1e-9)   # the logged end frame
    finally:
        view.stop()


def test_robot_view_joint_sliders_move_the_end_frame():
    import armdyn

    view = open_view("ur5")
    try:
        assert view.kind == "robot" and len(view.joint_sliders) == 6
        view.joint_sliders[1].value = 0.7
        q = np.zeros(6)
        q[1] = 0.7
        want = armdyn.load_robot("ur5").forward_kinematics(q)[:3, 3]
        deadline = time.monotonic() + 5.0
        while time.monotonic() < deadline and not np.allclose(view.arm.end.position, want):
            time.sleep(0.05)
        assert np.allclose(view.arm.end.position, want, atol=1e-9)
    finally:
        view.stop()


def test_sweep_folder_lets_one_pick_a_run(run_dir, tmp_path):
    sweep = tmp_path / "sweep"
    for name in ("run_a", "run_b"):
        shutil.copytree(run_dir, sweep / name)
    (sweep / "results.csv").write_text("run_id\nrun_a\nrun_b\n")
    view = open_view(sweep)
    try:
        assert view.kind == "sweep" and view.time_slider is not None
    finally:
        view.stop()
    empty = tmp_path / "empty"
    empty.mkdir()
    with pytest.raises(ValueError, match="no log.npz"):
        open_view(empty)


def test_bad_target_is_one_clear_error(tmp_path):
    with pytest.raises(ValueError, match="not a run folder and not a robot"):
        open_view("no-such-robot")
    done = subprocess.run([sys.executable, "-m", "armdyn", "view", str(tmp_path / "missing")],
                          capture_output=True, text=True, env=env_with_src(), timeout=300)
    assert done.returncode == 2 and len(stderr_lines(done.stderr)) == 1, done.stderr


def test_cli_prints_the_address_and_stops(run_dir):
    done = subprocess.run([sys.executable, "-m", "armdyn", "view", str(run_dir), "--seconds", "1"],
                          capture_output=True, text=True, env=env_with_src(), timeout=300)
    assert done.returncode == 0, done.stderr[-2000:]
    line, = [x for x in done.stdout.splitlines() if x.strip()]
    assert "http://127.0.0.1:" in line and "run" in line


@needs_chromium
def test_headless_chromium_renders_the_run_and_the_slider_changes_it(run_dir):
    from armdyn.viz.browser import Chromium

    view = open_view(run_dir)
    try:
        with Chromium(960, 640) as browser:
            browser.open(view.url)     # outside hosts are unresolvable: the page needs none
            deadline = time.monotonic() + 90.0
            while not view.server.get_clients() and time.monotonic() < deadline:
                time.sleep(0.2)
            clients = list(view.server.get_clients().values())
            assert clients, "the browser's viser client never connected"
            client = clients[0]
            time.sleep(2.0)
            view.set_time(0.0)
            time.sleep(0.5)
            img0 = client.get_render(240, 320, transport_format="png", timeout=60)[..., :3]
            view.set_time(1.5)
            time.sleep(0.5)
            img1 = client.get_render(240, 320, transport_format="png", timeout=60)[..., :3]
            shot = browser.screenshot()
    finally:
        view.stop()
    for img in (img0, img1):
        flat = img.reshape(-1, 3).astype(int)
        assert flat.std(axis=0).max() > 8.0                       # not a blank canvas
        dark = (flat.sum(axis=1) < 600).mean()                    # the arm, paths, grid
        assert dark > 0.005
    changed = np.abs(img0.astype(int) - img1.astype(int)).sum(axis=-1) > 30
    assert changed.mean() > 0.002                                 # the arm moved on screen
    from PIL import Image

    page = np.asarray(Image.open(io.BytesIO(shot)).convert("RGB")).reshape(-1, 3)
    assert page.std(axis=0).max() > 8.0 and len(np.unique(page[::11], axis=0)) > 30


def test_a_run_with_another_robot_name_takes_robot(run_dir, tmp_path):
    import armdyn
    from armdyn.sim import SimLog

    log = SimLog.load(run_dir / "log.npz")
    log.info["robot"] = "my-arm"                       # e.g. a URDF robot: not a bundled name
    d = tmp_path / "mine"
    d.mkdir()
    log.save(d / "log.npz")
    with pytest.raises(ValueError, match="--robot"):
        open_view(d)
    path = tmp_path / "itech.yaml"
    path.write_text(Path(armdyn.__file__).with_name("model").joinpath("robots", "itech.yaml").read_text())
    view = open_view(d, robot=str(path))
    try:
        assert view.kind == "run"
    finally:
        view.stop()


def test_a_urdf_without_inertials_is_viewed_for_its_kinematics(tmp_path):
    path = tmp_path / "bare.urdf"
    path.write_text(
        '<robot name="bare"><link name="base"/><link name="l1"/><link name="l2"/>'
        '<joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>'
        '<axis xyz="0 0 1"/><limit lower="-2" upper="2" effort="1" velocity="1"/></joint>'
        '<joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/>'
        '<origin xyz="0.3 0 0"/><axis xyz="0 1 0"/>'
        '<limit lower="-2" upper="2" effort="1" velocity="1"/></joint></robot>')
    view = open_view(str(path))
    try:
        assert view.kind == "robot" and len(view.joint_sliders) == 2
    finally:
        view.stop()
def test_a_broken_run_in_a_sweep_is_said_on_the_page(run_dir, tmp_path):
    from viser import _gui_api

    sweep = tmp_path / "sweep"
    shutil.copytree(run_dir, sweep / "run_a")
    (sweep / "run_b").mkdir()
    (sweep / "run_b" / "log.npz").write_bytes(b"PK\x03\x04 not a zip")
    view = open_view(sweep)
    try:
        seen: list[str] = []
        real = _gui_api.GuiApi.add_markdown
        _gui_api.GuiApi.add_markdown = lambda self, content, *a, **k: (  # type: ignore[method-assign]
            seen.append(content), real(self, content, *a, **k))[1]
        try:
            view.run_picker.value = "run_b"      # as a user picking it: on_update runs
            deadline = time.monotonic() + 5.0
            while time.monotonic() < deadline and not seen:
                time.sleep(0.05)
        finally:
            _gui_api.GuiApi.add_markdown = real  # type: ignore[method-assign]
        assert len(seen) == 1 and "cannot show this run" in seen[0], seen
        from armdyn.viz.view import md_text

        shown = md_text(f"{sweep / 'run_b' / 'log.npz'}: not a log.npz")
        assert shown in seen[0], seen
    finally:
        view.stop()


def _ur5_urdf() -> Path:
    try:  # example-robot-data's URDFs, installed by pip with pinocchio (cmeel)
        import cmeel  # type: ignore[import-untyped]
    except ImportError:
        pytest.skip("example-robot-data (test extra) is not installed")
    path = (Path(cmeel.__file__).resolve().parent.parent / "cmeel.prefix" / "share"
            / "example-robot-data" / "robots" / "ur_description" / "urdf" / "ur5_robot.urdf")
    if not path.is_file():
        pytest.skip(f"example-robot-data's UR5 is not at {path}")
    return path


def test_a_urdf_robot_is_drawn_with_its_meshes_posed_with_the_links():
    import armdyn
    from armdyn.model.mjcf import mesh_plan

    urdf = _ur5_urdf()
    robot = armdyn.load_robot(str(urdf), tip_link="tool0")
    plan, _ = mesh_plan(robot.model)
    view = open_view(str(urdf), tip_link="tool0")
    try:
        meshes = view.arm.meshes
        assert meshes is not None and len(meshes.items) == sum(len(v) for v in plan.values()) == 7
        view.joint_sliders[1].value = -0.9
        q = np.zeros(6)
        q[1] = -0.9
        poses = robot.link_poses(q)
        deadline = time.monotonic() + 5.0
        i, pose, handle = meshes.items[3]                     # the forearm: moved by joint 2
        want = (poses[i] @ pose)[:3, 3]
        while time.monotonic() < deadline and not np.allclose(handle.position, want):
            time.sleep(0.05)
        assert np.allclose(handle.position, want, atol=1e-9)
        assert np.linalg.norm(want - (robot.link_poses(np.zeros(6))[i] @ pose)[:3, 3]) > 0.05
    finally:
        view.stop()


def test_a_run_on_a_robot_file_is_shown_with_that_robot(run_dir, tmp_path):
    import json

    from armdyn.experiments import load_scenario, run_scenario

    urdf = _ur5_urdf()
    d = tmp_path / "ur5run"
    shutil.copytree(run_dir, d)                       # a 6-joint log; the summary names UR5
    summary = json.loads((d / "summary.json").read_text())
    summary["robot_file"] = {"path": str(urdf), "base_link": None, "tip_link": "tool0",
                             "locked": None}
    (d / "summary.json").write_text(json.dumps(summary))
    view = open_view(d)
    try:
        assert view.arm.robot.model.metadata.get("format") == "urdf"
        assert view.arm.meshes is not None and len(view.arm.meshes.items) == 7
    finally:
        view.stop()
    # a run on a robot file says which file (and chain) in its summary
    import armdyn

    yaml = tmp_path / "itech.yaml"
    yaml.write_text(Path(armdyn.__file__).with_name("model").joinpath("robots", "itech.yaml")
                    .read_text())
    r = run_scenario(load_scenario("circle", {"duration.total_s": 0.05,
                                              "robot": {"file": str(yaml)}}))
    assert r.summary()["robot_file"]["path"] == str(yaml)
    assert "robot_file" not in run_scenario(load_scenario("circle", {"duration.total_s": 0.05})) \
        .summary()
