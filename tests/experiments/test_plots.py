"""The figure set: readable axes, units that fit, thesis numbering, Figures without pyplot."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from armdyn.experiments import load_scenario, run_scenario
from armdyn.experiments.plots import (ERROR_SUFFIXES, FIGURES, figure_kind, figure_names,
                                      plot_run, run_figures, write_figures)
from armdyn.sim import SimLog

SRC = Path(__file__).resolve().parents[2] / "src"


@pytest.fixture(scope="module")
def circle():
    # the approach and part of the circle
    return run_scenario(load_scenario("circle", {"duration.total_s": 1.6}))


@pytest.fixture(scope="module")
def figs(circle):
    return run_figures(circle)


@pytest.fixture(scope="module")
def pick():
    # up to the middle of the carry: the object is attached from the end of the grasp
    return run_scenario(load_scenario("pick-place", {"duration.total_s": 5.0}))


@pytest.fixture(scope="module")
def unstable():
    r = run_scenario(load_scenario("circle", {"rates.control_hz": 50, "controller.kp": 200,
                                              "controller.kd": 50, "latency.delay_s": 0.02}))
    assert not r.stable
    return r


def _drawn(fig):
    fig.canvas.draw()
    return fig


def test_figures_are_matplotlib_figures_in_thesis_order(figs):
    from matplotlib.figure import Figure

    assert list(figs) == list(figure_names("circle"))
    assert [f"{n}.png" for n in figs] == list(FIGURES)
    assert all(isinstance(f, Figure) for f in figs.values())


def test_no_offset_or_multiplier_in_any_tick_label(figs):
    for name, fig in figs.items():
        _drawn(fig)
        for ax in fig.axes:
            for axis in (ax.xaxis, ax.yaxis):
                assert axis.get_offset_text().get_text() == "", (name, ax.get_ylabel())
            labels = [t.get_text() for t in ax.get_yticklabels()]
            assert not any("e+" in s or "e-" in s or "×" in s for s in labels), (name, labels)


def test_torques_in_newton_metres_each_joint_on_its_own_scale(circle, figs):
    limits = circle.built.robot.model.effort_limit
    tau = circle.log.tau
    panels = [ax for n in ("fig_5_8_torques_a", "fig_5_9_torques_b")
              for ax in figs[n].axes if ax.get_ylabel()]
    assert len(panels) == 6
    for i, ax in enumerate(panels):
        assert ax.get_ylabel() == f"τ{i + 1} [N·m]"
        # the limits are drawn (horizontal lines at ±limit)
        levels = sorted(float(line.get_ydata()[0]) for line in ax.get_lines()
                        if len(set(np.asarray(line.get_ydata(), dtype=float))) == 1
                        and line.get_linestyle() == ":")
        assert levels == pytest.approx([-limits[i], limits[i]])
        lo, hi = ax.get_ylim()
        assert lo <= tau[:, i].min() and hi >= tau[:, i].max()
        peak = np.abs(tau[:, i]).max()
        if peak >= 0.4 * limits[i]:
            assert hi >= limits[i] and lo <= -limits[i]
        else:
            # a small torque fills its panel: not drawn on a ±limit scale as a flat line
            assert hi - lo < 1.3 * np.ptp(tau[:, i]) + 0.1 and hi - lo < limits[i]
            assert "off scale" in ax.get_title(loc="right")


def test_errors_are_drawn_in_a_unit_that_fits_their_size(circle, figs):
    ax = next(a for a in figs["fig_5_5_position_abs_error"].axes if a.get_ylabel())
    unit = ax.get_ylabel().split("[")[1].rstrip("]")
    peak_m = circle.errors.position_abs.max()
    scale = {"µm": 1e6, "mm": 1e3, "m": 1.0}[unit]
    assert 1.0 <= scale * peak_m < 1000.0
    line = ax.get_lines()[-1]
    assert np.max(line.get_ydata()) == pytest.approx(scale * peak_m)
    ax6 = [a for a in figs["fig_5_6_orientation_error"].axes if a.get_ylabel()]
    assert all("[deg]" in a.get_ylabel() for a in ax6)


def test_segments_are_named_on_every_time_figure(figs, pick):
    texts = {t.get_text() for ax in figs["fig_5_2_position"].axes for t in ax.texts}
    assert {"approach", "settle", "circle"} <= texts
    pf = run_figures(pick)
    for name, fig in pf.items():
        if name.endswith("_path"):
            continue
        texts = {t.get_text() for ax in fig.axes for t in ax.texts}
        assert {"start", "approach", "descend", "grasp", "lift", "carry"} <= texts, name
        assert "payload attached" in texts, name


def test_figure_numbering_per_scenario_kind(pick):
    assert figure_names("payload")[0] == "fig_5_12_path"
    assert figure_names("payload")[-1] == "fig_5_20_torques_b"
    assert figure_names("pick-place")[0] == "fig_5_22_path"
    assert figure_names("pick-place")[-1] == "fig_5_30_torques_b"
    assert figure_kind("circle") == "circle"
    assert figure_kind("circle", 2.0) == "payload"
    assert figure_kind("pick-place", 0.5, ((3.0, 7.0),)) == "pick-place"
    assert list(run_figures(pick)) == list(figure_names("pick-place"))
    with pytest.raises(ValueError, match="kind"):
        figure_names("spiral")


def test_payload_circle_gets_figures_5_12_to_5_20(tmp_path):
    r = run_scenario(load_scenario("circle", {"duration.total_s": 0.3, "payload.mass_kg": 2.0}))
    paths = plot_run(r, tmp_path)
    assert [p.name for p in paths] == [f"{n}.png" for n in figure_names("payload")]


def test_path_is_drawn_with_gravity_down(pick, circle):
    # ITECH: gravity is +x0, so x0 is the vertical axis, increasing downwards
    fig = run_figures(pick)["fig_5_22_path"]
    (ax,) = fig.axes
    assert ax.name == "3d"
    assert ax.get_zlabel().startswith("x [m]")
    lo, hi = ax.get_zlim()
    assert lo > hi                                   # inverted: larger x is lower
    # a robot with gravity along -z: z up, not inverted
    from armdyn.experiments.plots import gravity_view_axes

    assert gravity_view_axes(np.array([0.0, 0.0, -9.81])) == (0, 1, 2, False)
    h1, h2, v, inv = gravity_view_axes(np.array([9.81, 0.0, 0.0]))
    assert (v, inv) == (0, True)
    e = np.eye(3)
    assert np.allclose(np.cross(e[h1], e[h2]), -e[0])  # right-handed, up = −x0


def test_a_simlog_is_accepted(circle, tmp_path):
    circle.log.save(tmp_path / "log.npz")
    log = SimLog.load(tmp_path / "log.npz")
    figs = run_figures(log, segment_times=circle.built.segment_times)
    assert list(figs) == list(figure_names("circle"))
    # the robot is found from the log's name: torque limits drawn
    ax = next(a for a in figs["fig_5_8_torques_a"].axes if a.get_ylabel() == "τ1 [N·m]")
    assert "71.3" in ax.get_title(loc="right")
    paths = write_figures(figs, tmp_path / "figs")
    assert [p.name for p in paths] == list(FIGURES)
    assert all(p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" for p in paths)


def test_an_unstable_run_writes_no_error_figures_and_says_so(unstable, tmp_path):
    paths = plot_run(unstable, tmp_path)
    names = [p.stem for p in paths]
    assert names and not any(n.endswith(s) for n in names for s in ERROR_SUFFIXES)
    assert {p.name for p in tmp_path.iterdir()} == {p.name for p in paths}
    fig = run_figures(unstable)["fig_5_2_position"]
    assert "no error figures" in fig.get_suptitle() and "UNSTABLE" in fig.get_suptitle()
    # drawn up to the divergence, which is marked
    ax = next(a for a in fig.axes if a.get_ylabel() == "x [m]")
    assert ax.get_xlim()[1] == pytest.approx(unstable.log.duration)


def test_pyplot_and_the_global_backend_are_left_alone(tmp_path):
    code = textwrap.dedent(f"""
        import sys, matplotlib
        matplotlib.use("svg")
        from armdyn.experiments import load_scenario, run_scenario
        from armdyn.experiments.plots import plot_run
        r = run_scenario(load_scenario("circle", {{"duration.total_s": 0.3}}))
        plot_run(r, {str(tmp_path)!r})
        assert matplotlib.get_backend() == "svg", matplotlib.get_backend()
        assert "matplotlib.pyplot" not in sys.modules
        print("ok")
    """)
    env = dict(os.environ, PYTHONPATH=str(SRC) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    env.pop("MPLBACKEND", None)
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env,
                          timeout=600)
    assert done.returncode == 0 and done.stdout.strip() == "ok", done.stderr[-2000:]


def test_titles_name_the_robot(figs, circle):
    for name, fig in figs.items():
        assert "circle on itech:" in fig.get_suptitle(), name
    log_figs = run_figures(circle.log, name="circle")    # a SimLog: the robot from its info
    assert all("circle on itech: builtin" in f.get_suptitle() for f in log_figs.values())


def test_the_segment_strip_reaches_the_end_of_the_run(circle):
    # segments that end before the run does: the rest is the strip's last band
    fig = run_figures(circle.log, segment_times={"a": (0.0, 0.5), "b": (0.5, 1.0)})["fig_5_2_position"]
    strip = fig.axes[0]
    t_end = float(circle.log.t[-1])
    # axvspan's patch is a Rectangle (matplotlib >= 3.9) or a Polygon (3.8): its own vertices
    right = max(float(p.get_patch_transform().transform(p.get_path().vertices)[:, 0].max())
                for p in strip.patches)
    assert right == pytest.approx(t_end)
    assert strip.get_xlim() == pytest.approx((0.0, t_end))
    assert [t.get_text() for t in strip.texts] == ["a", "b", "end hold"]
    # segments that cover the run get no extra band
    fig = run_figures(circle.log, segment_times={"a": (0.0, 0.5), "b": (0.5, 9.0)})["fig_5_2_position"]
    assert [t.get_text() for t in fig.axes[0].texts] == ["a", "b"]


def test_a_3d_path_has_equal_axes(pick):
    (ax,) = _drawn(run_figures(pick)["fig_5_22_path"]).axes
    assert ax.name == "3d" and ax.get_aspect() == "equal"
    spans = np.array([abs(b - a) for a, b in (ax.get_xlim(), ax.get_ylim(), ax.get_zlim())])
    box = np.asarray(ax.get_box_aspect())
    assert np.allclose(box / box.max(), spans / spans.max(), rtol=1e-6)   # a metre is a metre
    steps = {round(float(np.diff(t)[0]), 9) for t in (ax.get_xticks(), ax.get_yticks(), ax.get_zticks())}
    assert len(steps) == 1                                   # one tick step on the three axes
