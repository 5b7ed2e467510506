"""The thesis's figure set (Figures 5.1–5.9) as PNG files, from one run.

| file                              | thesis     | content                                          |
|-----------------------------------|------------|--------------------------------------------------|
| fig_5_1_path.png                  | Fig. 5.1   | end-effector path in its plane, vs the reference |
| fig_5_2_position.png              | Fig. 5.2   | x, y, z against the reference [m]                |
| fig_5_3_orientation.png           | Fig. 5.3   | Euler angles against the reference [deg]         |
| fig_5_4_position_error.png        | Fig. 5.4   | p_d − p per axis [mm]                            |
| fig_5_5_position_abs_error.png    | Fig. 5.5   | ‖p_d − p‖ [mm] (eq. 5.2)                         |
| fig_5_6_orientation_error.png     | Fig. 5.6   | Euler-angle errors, e_o (eq. 5.3), geodesic [deg]|
| fig_5_7_velocity.png              | Fig. 5.7   | Cartesian velocities against the reference [m/s] |
| fig_5_8_torques_a.png             | Fig. 5.8   | torques of joints 1–3 and their limits [N·m]     |
| fig_5_9_torques_b.png             | Fig. 5.9   | torques of joints 4–6 and their limits [N·m]     |

Matplotlib with the Agg backend (no display needed), 150 dpi, tight layout. Vertical grey lines
mark where the reference's segments start.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from armdyn.experiments.run import RunResult

__all__ = ["FIGURES", "plot_run"]

FIGURES = (
    "fig_5_1_path.png", "fig_5_2_position.png", "fig_5_3_orientation.png",
    "fig_5_4_position_error.png", "fig_5_5_position_abs_error.png",
    "fig_5_6_orientation_error.png", "fig_5_7_velocity.png", "fig_5_8_torques_a.png",
    "fig_5_9_torques_b.png",
)

_DPI = 150
_ACTUAL = dict(color="tab:blue", lw=1.3, label="actual")
_REF = dict(color="tab:orange", lw=1.1, ls="--", label="reference")


def _plane_axes(P: np.ndarray) -> tuple[int, int] | None:
    """The two base axes to draw a planar path in, or None for a path that is not planar."""
    X = P - P.mean(axis=0)
    if not np.any(X):
        return (0, 1)
    _, s, Vt = np.linalg.svd(X, full_matrices=False)
    if s[2] > 0.05 * s[0]:
        return None
    normal = np.abs(Vt[2])
    drop = int(np.argmax(normal))
    keep = [i for i in range(3) if i != drop]
    return keep[0], keep[1]


def plot_run(result: "RunResult", out_dir: str | Path) -> list[Path]:
    """Write the figure set of ``result`` into ``out_dir`` (created); returns the paths."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from armdyn.experiments.metrics import error_series

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    log = result.log
    es = result.errors if result.errors is not None else error_series(log, result.scenario.metrics_euler_sequence)
    s = result.scenario
    t = log.t
    deg = 180.0 / math.pi
    title = (f"{s.name}: {s.control_hz:g} Hz, KP={s.controller.kp_position:g}, "
             f"KD={s.controller.kd_position:g}"
             + (f", payload {s.payload.mass_kg:g} kg" if s.payload.mass_kg > 0 else "")
             + (f", delay {s.delay_s:g} s" if s.delay_s > 0 else "")
             + ("" if log.stable else " — UNSTABLE"))
    starts = [a for (a, _) in result.built.segment_times.values() if 0.0 < a < t[-1]]
    paths: list[Path] = []
    axis_names = ("x", "y", "z")

    def marks(ax) -> None:  # type: ignore[no-untyped-def]
        for a in starts:
            ax.axvline(a, color="0.8", lw=0.6, zorder=0)
        ax.grid(True, lw=0.3, alpha=0.6)

    def save(fig, name: str) -> None:  # type: ignore[no-untyped-def]
        fig.suptitle(title, fontsize=9)
        fig.tight_layout()
        p = out / name
        fig.savefig(p, dpi=_DPI)
        plt.close(fig)
        paths.append(p)

    # 5.1 path
    P, Pr = log.position, log.position_ref
    axes = _plane_axes(Pr)
    if axes is None:
        fig = plt.figure(figsize=(5.5, 5.0))
        ax = fig.add_subplot(projection="3d")
        ax.plot(P[:, 0], P[:, 1], P[:, 2], **_ACTUAL)
        ax.plot(Pr[:, 0], Pr[:, 1], Pr[:, 2], **_REF)
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
        ax.set_zlabel("z [m]")
        ax.legend(fontsize=8)
        ax.set_title("end-effector path (base frame)", fontsize=9)
    else:
        i, j = axes
        fig, ax = plt.subplots(figsize=(5.5, 5.0))
        ax.plot(P[:, i], P[:, j], **_ACTUAL)
        ax.plot(Pr[:, i], Pr[:, j], **_REF)
        ax.set_xlabel(f"{axis_names[i]} [m]")
        ax.set_ylabel(f"{axis_names[j]} [m]")
        ax.set_aspect("equal", adjustable="datalim")
        ax.grid(True, lw=0.3, alpha=0.6)
        ax.legend(fontsize=8)
        ax.set_title(f"end-effector path in the {axis_names[i]}-{axis_names[j]} plane (base frame)",
                     fontsize=9)
    save(fig, FIGURES[0])

    # 5.2 position
    fig, axs = plt.subplots(3, 1, figsize=(6.5, 6.0), sharex=True)
    for k, ax in enumerate(axs):
        ax.plot(t, P[:, k], **_ACTUAL)
        ax.plot(t, Pr[:, k], **_REF)
        ax.set_ylabel(f"{axis_names[k]} [m]")
        marks(ax)
    axs[0].legend(fontsize=8, loc="best")
    axs[-1].set_xlabel("time [s]")
    save(fig, FIGURES[1])

    # 5.3 orientation
    seq = es.sequence
    names = [f"{seq[0]} (φ)", f"{seq[1]} (θ)", f"{seq[2]} (ψ)"]
    fig, axs = plt.subplots(3, 1, figsize=(6.5, 6.0), sharex=True)
    for k, ax in enumerate(axs):
        ax.plot(t, deg * es.euler[:, k], **_ACTUAL)
        ax.plot(t, deg * es.euler_ref[:, k], **_REF)
        ax.set_ylabel(f"{names[k]} [deg]")
        marks(ax)
    axs[0].legend(fontsize=8, loc="best")
    axs[0].set_title(f"end-effector orientation, {seq} Euler angles", fontsize=9)
    axs[-1].set_xlabel("time [s]")
    save(fig, FIGURES[2])

    # 5.4 position error
    fig, ax = plt.subplots(figsize=(6.5, 3.8))
    for k in range(3):
        ax.plot(t, 1e3 * es.position[:, k], lw=1.1, label=f"{axis_names[k]}_d − {axis_names[k]}")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("position error [mm]")
    ax.legend(fontsize=8)
    marks(ax)
    save(fig, FIGURES[3])

    # 5.5 absolute position error
    fig, ax = plt.subplots(figsize=(6.5, 3.8))
    ax.plot(t, 1e3 * es.position_abs, color="tab:red", lw=1.2, label="‖p_d − p‖ (eq. 5.2)")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("absolute position error [mm]")
    ax.legend(fontsize=8)
    marks(ax)
    save(fig, FIGURES[4])

    # 5.6 orientation error
    fig, axs = plt.subplots(2, 1, figsize=(6.5, 5.5), sharex=True)
    for k in range(3):
        axs[0].plot(t, deg * es.euler_error[:, k], lw=1.1, label=f"{names[k]} error")
    axs[0].set_ylabel("Euler-angle error [deg]")
    axs[0].legend(fontsize=8)
    axs[1].plot(t, deg * es.orientation_abs, color="tab:red", lw=1.2,
                label="|φ̃| + |θ̃| + |ψ̃| (eq. 5.3)")
    axs[1].plot(t, deg * es.geodesic, color="tab:purple", lw=1.0, ls="--",
                label="geodesic angle of R_dᵀR")
    axs[1].set_ylabel("absolute orientation error [deg]")
    axs[1].set_xlabel("time [s]")
    axs[1].legend(fontsize=8)
    for ax in axs:
        marks(ax)
    save(fig, FIGURES[5])

    # 5.7 velocities
    V, Vr = log.linear_velocity, log.linear_velocity_ref
    fig, axs = plt.subplots(4, 1, figsize=(6.5, 7.0), sharex=True)
    for k in range(3):
        axs[k].plot(t, V[:, k], **_ACTUAL)
        axs[k].plot(t, Vr[:, k], **_REF)
        axs[k].set_ylabel(f"v_{axis_names[k]} [m/s]")
    axs[3].plot(t, np.linalg.norm(V, axis=1), **_ACTUAL)
    axs[3].plot(t, np.linalg.norm(Vr, axis=1), **_REF)
    axs[3].set_ylabel("‖v‖ [m/s]")
    axs[3].set_xlabel("time [s]")
    axs[0].legend(fontsize=8, loc="best")
    axs[0].set_title("end-effector Cartesian velocities (base frame)", fontsize=9)
    for ax in axs:
        marks(ax)
    save(fig, FIGURES[6])

    # 5.8, 5.9 torques
    n = log.dof
    limits = result.built.robot.model.effort_limit
    joint_names = result.built.robot.joint_names
    half = (n + 1) // 2
    for fig_name, joints in ((FIGURES[7], range(0, half)), (FIGURES[8], range(half, n))):
        joints = list(joints)
        fig, axs = plt.subplots(max(1, len(joints)), 1, figsize=(6.5, 2.1 * max(1, len(joints)) + 0.6),
                                sharex=True, squeeze=False)
        for ax, i in zip(axs[:, 0], joints):
            ax.plot(t, log.tau[:, i], color="tab:blue", lw=1.1, label=f"τ{i + 1} applied")
            if np.isfinite(limits[i]):
                ax.axhline(limits[i], color="tab:red", ls=":", lw=1.0, label="limit")
                ax.axhline(-limits[i], color="tab:red", ls=":", lw=1.0)
            ax.set_ylabel(f"τ{i + 1} [N·m]")
            ax.set_title(f"joint {i + 1} ({joint_names[i]})", fontsize=8)
            ax.legend(fontsize=7, loc="upper right")
            marks(ax)
        axs[-1, 0].set_xlabel("time [s]")
        save(fig, fig_name)
    return paths
