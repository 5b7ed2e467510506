"""The ``armdyn`` command line.

    armdyn run circle                                   # thesis §5.2 at 250 Hz, KP=1000, KD=50
    armdyn run circle --rate 100 --kp 900 --kd 50
    armdyn run circle --payload 2.0                     # 2 kg the controller does not know
    armdyn run pick-place
    armdyn run circle --backend mujoco
    armdyn run circle --rate 50 --kp 200 --kd 50 --delay 0.02
    armdyn run my_scenario.yaml --out results/ --json
    armdyn scenarios                                    # the bundled scenarios
    armdyn robots                                       # the bundled robots
    armdyn info itech                                   # a robot's model and its pose at q = 0
    armdyn run circle --video circle.mp4                # and a video of the run (armdyn[video])
    armdyn view results/circle                          # the run in a browser (armdyn[view])

Exit status: 0 on success (a run that diverges is a result: ``"stable": false``), 2 for bad
options or files, with one line on stderr.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import NoReturn, TextIO

__all__ = ["main"]

_PROG = "armdyn"


class UsageError(Exception):
    """Bad command-line usage: one line on stderr, exit status 2."""


class _Parser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are one line (no usage dump) and exit 2."""

    def error(self, message: str) -> NoReturn:
        raise UsageError(message)


def _number(kind: str):  # type: ignore[no-untyped-def]
    def parse(text: str) -> float:
        try:
            x = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
        if not math.isfinite(x):
            raise argparse.ArgumentTypeError(f"must be finite, got {text!r}")
        if kind == "positive" and x <= 0.0:
            raise argparse.ArgumentTypeError(f"must be > 0, got {text}")
        if kind == "nonnegative" and x < 0.0:
            raise argparse.ArgumentTypeError(f"must be >= 0, got {text}")
        return x
    parse.__name__ = f"{kind} number"
    return parse


def _seed(text: str) -> int:
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a non-negative integer, got {text!r}") from None
    if v < 0:
        raise argparse.ArgumentTypeError(f"expected a non-negative integer, got {text}")
    return v


def _build_parser() -> _Parser:
    from armdyn import __version__

    p = _Parser(prog=_PROG, description="Model, control and simulate serial robot arms.")
    p.add_argument("--version", action="version", version=f"armdyn {__version__}")
    sub = p.add_subparsers(dest="command", parser_class=_Parser, metavar="COMMAND")

    r = sub.add_parser("run", help="run a scenario (bundled name or YAML file) and report the "
                                   "thesis's criteria")
    r.add_argument("scenario", help="bundled scenario name (see `armdyn scenarios`) or a YAML file")
    r.add_argument("--rate", type=_number("positive"), metavar="HZ",
                   help="controller rate [Hz] (the physics rate must be a multiple of it)")
    r.add_argument("--kp", type=_number("nonnegative"), metavar="KP",
                   help="proportional gain [1/s²], position and orientation alike")
    r.add_argument("--kd", type=_number("nonnegative"), metavar="KD",
                   help="derivative gain [1/s], position and orientation alike")
    r.add_argument("--payload", type=_number("nonnegative"), metavar="KG",
                   help="point mass at the end frame [kg], unknown to the controller")
    r.add_argument("--backend", choices=("builtin", "mujoco"), help="physics backend")
    r.add_argument("--delay", type=_number("nonnegative"), metavar="S",
                   help="sensor-to-actuator latency [s]")
    r.add_argument("--jitter", type=_number("nonnegative"), metavar="S",
                   help="random extra latency scale [s]")
    r.add_argument("--duration", type=_number("positive"), metavar="S",
                   help="simulated time [s] (default: the trajectory plus the scenario's settle time)")
    r.add_argument("--seed", type=_seed, metavar="N", help="seed of the noise and jitter draws")
    r.add_argument("--out", metavar="DIR",
                   help="directory for the figures and the log (default: results/<scenario>)")
    r.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    r.add_argument("--no-plots", action="store_true", help="do not write the figures")
    r.add_argument("--no-save", action="store_true", help="write nothing (no figures, no log)")
    r.add_argument("--progress", action="store_true",
                   help="show progress on stderr even when it is not a terminal")

    from armdyn.viz.cli import add_video_argument, add_view_parser

    add_video_argument(r)
    add_view_parser(sub)
    sub.add_parser("scenarios", help="list the bundled scenarios")
    sub.add_parser("robots", help="list the bundled robots")
    i = sub.add_parser("info", help="print a robot's model and its end-frame pose at q = 0")
    i.add_argument("robot", nargs="?", default="itech", help="bundled name or robot file")
    return p


# ---------------------------------------------------------------------------------------------
# Progress
# ---------------------------------------------------------------------------------------------


class _Progress:
    """A one-line progress indication on stderr, shown once a run has taken more than 1 s."""

    def __init__(self, label: str, stream: TextIO, enabled: bool, delay_s: float = 1.0) -> None:
        self.label = label
        self.stream = stream
        self.enabled = enabled
        self.delay_s = delay_s
        self.t0 = time.monotonic()
        self.shown = False
        self.last = -1

    def __call__(self, fraction: float) -> None:
        if not self.enabled:
            return
        if not self.shown and time.monotonic() - self.t0 < self.delay_s:
            return
        pct = int(round(100 * min(max(fraction, 0.0), 1.0)))
        if pct == self.last:
            return
        self.last = pct
        self.shown = True
        self.stream.write(f"\r{self.label}: {pct:3d} %")
        self.stream.flush()

    def note(self, text: str) -> None:
        if self.enabled and (self.shown or time.monotonic() - self.t0 >= self.delay_s):
            self.shown = True
            self.stream.write(f"\r{self.label}: {text}" + " " * 8)
            self.stream.flush()

    def close(self) -> None:
        if self.shown:
            self.stream.write(f"\r{self.label}: done" + " " * 24 + "\n")
            self.stream.flush()


# ---------------------------------------------------------------------------------------------
# Commands
# ---------------------------------------------------------------------------------------------


#: `armdyn run` option -> the scenario field it overrides
_OVERRIDES = (("rate", "rates.control_hz"), ("kp", "controller.kp"), ("kd", "controller.kd"),
              ("payload", "payload.mass_kg"), ("backend", "backend"),
              ("delay", "latency.delay_s"), ("jitter", "latency.jitter_s"),
              ("duration", "duration.total_s"), ("seed", "seed"))


def _overrides(args: argparse.Namespace) -> dict[str, object]:
    return {field: getattr(args, option) for option, field in _OVERRIDES
            if getattr(args, option) is not None}


def _cmd_run(args: argparse.Namespace, out: TextIO, err: TextIO) -> int:
    from armdyn.experiments.build import build
    from armdyn.experiments.report import format_report
    from armdyn.experiments.run import run_scenario
    from armdyn.experiments.scenario import load_scenario

    from armdyn.viz.cli import check_video, write_run_video

    check_video(args)
    scenario = load_scenario(args.scenario, _overrides(args))
    built = build(scenario)
    show = bool(args.progress) or bool(getattr(err, "isatty", lambda: False)())
    progress = _Progress(f"armdyn run {scenario.name}", err, show)
    try:
        result = run_scenario(scenario, progress=progress, built=built)
        written: list[Path] = []
        if not args.no_save:
            out_dir = Path(args.out) if args.out else Path("results") / scenario.name
            progress.note("writing the log")
            written += result.save_log(out_dir)
            if not args.no_plots:
                from armdyn.experiments.plots import plot_run

                progress.note("writing the figures")
                written += plot_run(result, out_dir)
    finally:
        progress.close()
    if args.video:  # says where it went, on stderr
        write_run_video(result, args.video, err, fps=args.video_fps)
    summary = result.summary()
    if args.json:
        out.write(json.dumps(summary) + "\n")
        if written:
            err.write(f"wrote {len(written)} files to {written[0].parent}\n")
    else:
        out.write(format_report(summary))
        if written:
            out.write(f"\nwrote {', '.join(p.name for p in written)} to {written[0].parent}/\n")
    return 0


def _cmd_scenarios(out: TextIO) -> int:
    from armdyn.experiments.scenario import bundled_scenarios, load_scenario

    for name in bundled_scenarios():
        s = load_scenario(name)
        first = " ".join(s.description.split())
        out.write(f"{name:<12} {first}\n")
    return 0


def _cmd_robots(out: TextIO) -> int:
    import armdyn

    for name in armdyn.bundled_robots():
        out.write(f"{name}\n")
    return 0


def _cmd_info(args: argparse.Namespace, out: TextIO) -> int:
    import numpy as np

    import armdyn
    from armdyn.kinematics import rotations as rot

    robot = armdyn.load_robot(args.robot)
    m = robot.model
    out.write(f"robot {robot.name}: {robot.dof} joints, gravity {np.round(m.gravity, 4).tolist()} m/s² "
              f"(base frame), total mass {float(np.sum(m.mass)):.4f} kg\n")
    head = (f"{'joint':<10} {'type':<10} {'lower [rad]':>11} {'upper [rad]':>11} "
            f"{'vel [rad/s]':>11} {'effort [N·m]':>12} {'mass [kg]':>9}")
    out.write(head + "\n" + "-" * len(head) + "\n")
    for i, name in enumerate(robot.joint_names):
        kind = "revolute" if m.joint_types[i] == 0 else "prismatic"
        out.write(f"{name:<10} {kind:<10} {m.lower[i]:>11.4f} {m.upper[i]:>11.4f} "
                  f"{m.velocity_limit[i]:>11.3f} {m.effort_limit[i]:>12.2f} {m.mass[i]:>9.4f}\n")
    q = np.zeros(robot.dof)
    T = robot.forward_kinematics(q)
    eul = np.degrees(rot.rotation_to_euler(T[:3, :3], "ZYZ"))
    with np.printoptions(precision=5, suppress=True):
        out.write(f"\nend frame at q = 0 (base frame):\n{T}\n")
    out.write(f"position [m]: {np.round(T[:3, 3], 5).tolist()}; ZYZ Euler angles [deg]: "
              f"{np.round(eul, 3).tolist()}\n")
    g = robot.gravity_torques(q)
    out.write(f"gravity torques at q = 0 [N·m]: {np.round(g, 4).tolist()}\n")
    return 0


def _overview(out: TextIO) -> int:
    import armdyn
    from armdyn.experiments.scenario import bundled_scenarios

    out.write(f"armdyn {armdyn.__version__}: model, control and simulate serial robot arms.\n\n"
              "commands:\n"
              "  armdyn run SCENARIO [--rate HZ] [--kp KP] [--kd KD] [--payload KG]\n"
              "             [--backend builtin|mujoco] [--delay S] [--out DIR] [--json]\n"
              "  armdyn scenarios      bundled scenarios\n"
              "  armdyn robots         bundled robots\n"
              "  armdyn info [ROBOT]   a robot's model and its pose at q = 0\n"
              "  armdyn view DIR|ROBOT a run, a sweep or a robot in a browser (armdyn[view])\n\n"
              f"bundled scenarios: {', '.join(bundled_scenarios())}\n"
              f"bundled robots: {', '.join(armdyn.bundled_robots())}\n"
              "try: armdyn run circle\n")
    return 0


def _one_line(text: str) -> str:
    return " ".join(str(text).split()) or "error"


def main(argv: Sequence[str] | None = None, *, stdout: TextIO | None = None,
         stderr: TextIO | None = None) -> int:
    """Run the command line with ``argv`` (default ``sys.argv[1:]``); returns the exit status."""
    out = sys.stdout if stdout is None else stdout
    err = sys.stderr if stderr is None else stderr
    args_list = list(sys.argv[1:] if argv is None else argv)
    try:
        parser = _build_parser()
        try:
            args = parser.parse_args(args_list)
        except SystemExit as exc:  # --help / --version print and exit 0
            return int(exc.code or 0)
        if args.command is None:
            return _overview(out)
        if args.command == "run":
            return _cmd_run(args, out, err)
        if args.command == "scenarios":
            return _cmd_scenarios(out)
        if args.command == "robots":
            return _cmd_robots(out)
        if args.command == "info":
            return _cmd_info(args, out)
        if args.command == "view":
            from armdyn.viz.cli import cmd_view

            return cmd_view(args, out, err)
        raise UsageError(f"unknown command {args.command!r}")
    except UsageError as exc:
        err.write(f"{_PROG}: error: {_one_line(str(exc))}\n")
        return 2
    except ValueError as exc:  # every armdyn input error is a ValueError
        err.write(f"{_PROG}: error: {_one_line(str(exc))}\n")
        return 2
    except OSError as exc:  # e.g. an --out directory that cannot be written
        err.write(f"{_PROG}: error: {_one_line(str(exc))}\n")
        return 2
    except KeyboardInterrupt:
        err.write(f"{_PROG}: interrupted\n")
        return 130


if __name__ == "__main__":
    raise SystemExit(main())
