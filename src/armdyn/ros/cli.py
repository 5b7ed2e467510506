"""``armdyn ros run SCENARIO [run options]``: the scenario over ROS topics.

    armdyn ros run circle --json                 # lockstep on /clock (default --clock sim)
    armdyn ros run circle --clock wall           # wall-clock loop, real latency and jitter
    armdyn ros run circle --command-form joint   # one Float64 per joint instead of the array

It starts a rosmaster on 127.0.0.1 at a free port (unless ``ROS_MASTER_URI`` names a running
master), the simulator node and the controller node (:mod:`armdyn.ros.session`), waits for the
run, stops every process it started (also on Ctrl-C, SIGTERM or a node crash), and reports the
run as ``armdyn run`` does: the same table, the same JSON keys plus ``"transport": "ros"`` and
the ROS figures (clock, command form, messages lost, round-trip times, real-time factor,
watchdog events), the same ``log.npz``/``log.csv`` and figures in ``--out``.
"""

from __future__ import annotations

import argparse
import json
import shutil
import signal
import tempfile
from pathlib import Path
from typing import Any, TextIO

from armdyn.ros import INSTALL_HINT

__all__ = ["add_ros_parser", "cmd_ros", "run_over_ros", "RosRun", "WALL_NICE"]

#: the nodes' scheduling priority in wall-clock mode (a control loop on a shared machine runs
#: before batch work where the user may raise priorities; ignored where not allowed)
WALL_NICE = -10


def add_ros_parser(sub: Any) -> None:
    """Add ``ros`` (with its ``run`` subcommand) to the ``armdyn`` subparsers ``sub``."""
    from armdyn.cli import _number, _seed

    r = sub.add_parser("ros", help="run a scenario over ROS 1 topics (controller node and "
                                   "simulator node)")
    rsub = r.add_subparsers(dest="ros_command", parser_class=type(r), metavar="ROS_COMMAND")
    p = rsub.add_parser("run", help="run a scenario with the controller and the simulator as "
                                    "ROS nodes, report as `armdyn run`")
    p.add_argument("scenario", help="bundled scenario name or a YAML file")
    p.add_argument("--clock", choices=("sim", "wall"), default="sim",
                   help="sim: lockstep on simulated time (deterministic, default); wall: real "
                        "time, real latency")
    p.add_argument("--command-form", choices=("array", "joint"), default="array",
                   help="array: /<robot>/effort_command (Float64MultiArray, default); joint: "
                        "/<robot>/<joint>_effort_controller/command (Float64 each)")
    p.add_argument("--rate", type=_number("positive"), metavar="HZ", help="controller rate [Hz]")
    p.add_argument("--kp", type=_number("nonnegative"), metavar="KP", help="proportional gain")
    p.add_argument("--kd", type=_number("nonnegative"), metavar="KD", help="derivative gain")
    p.add_argument("--payload", type=_number("nonnegative"), metavar="KG",
                   help="point mass at the end frame [kg], unknown to the controller")
    p.add_argument("--backend", choices=("builtin", "mujoco"), help="physics backend")
    p.add_argument("--delay", type=_number("nonnegative"), metavar="S",
                   help="sensor-to-actuator latency [s] on top of the transport's")
    p.add_argument("--jitter", type=_number("nonnegative"), metavar="S",
                   help="random extra latency scale [s]")
    p.add_argument("--duration", type=_number("positive"), metavar="S", help="simulated time [s]")
    p.add_argument("--seed", type=_seed, metavar="N", help="seed of the noise and jitter draws")
    p.add_argument("--out", metavar="DIR",
                   help="directory for the figures and the log (default: results/<scenario>-ros)")
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    p.add_argument("--no-plots", action="store_true", help="do not write the figures")
    p.add_argument("--no-save", action="store_true", help="write nothing (no figures, no log)")
    p.add_argument("--timeout", type=_number("positive"), metavar="S",
                   help="give up after this many wall seconds (default: 60 + 20 x the "
                        "simulated time)")


class RosRun:
    """One finished run over ROS: the :class:`armdyn.experiments.run.RunResult`, the
    simulator's ``result.json`` and the controller's report."""

    def __init__(self, result: Any, sim: dict[str, Any], controller: dict[str, Any],
                 clock: str, command_form: str) -> None:
        self.result = result
        self.sim = sim
        self.controller = controller
        self.clock = clock
        self.command_form = command_form

    def summary(self) -> dict[str, Any]:
        """``armdyn run``'s summary plus ``transport`` and the ROS figures."""
        s = self.result.summary()
        st = self.sim.get("stats", {})
        med, p99 = st.get("round_trip_median_s"), st.get("round_trip_p99_s")
        events = list(self.sim.get("events", [])) + list(self.controller.get("events", []))
        events.sort(key=lambda e: (e.get("t", 0.0), e.get("wall", 0.0)))
        s.update({
            "transport": "ros",
            "clock": self.clock,
            "command_form": self.command_form,
            "ticks": st.get("ticks"),
            "messages_lost": st.get("lost_ticks"),
            "commands_refused": st.get("refused"),
            "round_trip_median_ms": None if med is None else round(med * 1e3, 4),
            "round_trip_p99_ms": None if p99 is None else round(p99 * 1e3, 4),
            "real_time_factor": round(float(st.get("real_time_factor", 0.0)), 3),
            "ros_events": events,
        })
        return s


def _result_from_log(built: Any, log: Any, wall: float) -> Any:
    from armdyn.experiments.metrics import compute_metrics, error_series
    from armdyn.experiments.run import RunResult

    sc = built.scenario
    errors = metrics = None
    if log.t.size >= 2:
        errors = error_series(log, sc.metrics_euler_sequence)
        if log.stable:
            metrics = compute_metrics(log, sc.metrics_euler_sequence,
                                      effort_limits=built.robot.model.effort_limit, errors=errors)
    return RunResult(built=built, log=log, errors=errors, metrics=metrics, wall_time_s=wall)


def run_over_ros(scenario: str, overrides: dict[str, object] | None = None, *,
                 clock: str = "sim", command_form: str = "array",
                 work_dir: str | Path | None = None, timeout_s: float | None = None,
                 sim_args: list[str] | None = None,
                 controller_args: list[str] | None = None,
                 nice: int | None = None) -> RosRun:
    """Run ``scenario`` (bundled name or YAML file, with ``overrides`` as ``armdyn run``'s
    options give them) with both nodes over ROS; every process started is stopped on return.

    Raises:
        ScenarioError: a scenario that cannot be built (before anything is started).
        ImportError: ROS is not installed (naming the install script).
        armdyn.ros.session.NodeFailed / TimeoutError: the simulator failed or did not finish.
    """
    from armdyn.experiments.build import build
    from armdyn.experiments.scenario import load_scenario
    from armdyn.ros import require_rospy
    from armdyn.ros.session import NodeFailed, RosSession
    from armdyn.sim.log import SimLog

    require_rospy()
    if nice is None:
        nice = WALL_NICE if clock == "wall" else 0
    overrides = dict(overrides or {})
    built = build(load_scenario(scenario, overrides))
    own_dir = work_dir is None
    work = Path(tempfile.mkdtemp(prefix="armdyn-ros-") if own_dir else work_dir)
    res_dir = work / "sim"
    report = work / "controller.json"
    limit = timeout_s if timeout_s is not None else 60.0 + 20.0 * built.settings.duration_s
    with RosSession(work, use_sim_time=(clock == "sim"), nice=nice) as ros:
        ros.start_controller(scenario, overrides=overrides, clock=clock,
                             command_form=command_form, report=report,
                             extra=list(controller_args or []))
        ros.start_simulator(scenario, overrides=overrides, clock=clock, result=res_dir,
                            extra=list(sim_args or []))
        code = ros.wait("sim", limit)
        if code != 0 or not (res_dir / "result.json").exists():
            tail = " ".join(ros.output("sim")[-600:].split())
            raise NodeFailed(f"the simulator node exited with status {code}: {tail}")
        ros.stop("controller")
    sim = json.loads((res_dir / "result.json").read_text())
    ctl = json.loads(report.read_text()) if report.exists() else {}
    log = SimLog.load(res_dir / "log.npz")
    result = _result_from_log(built, log, float(sim.get("wall_time_s", 0.0)))
    if own_dir:
        shutil.rmtree(work, ignore_errors=True)
    return RosRun(result, sim, ctl, clock, command_form)


def _interrupt(signum: int, frame: object) -> None:
    raise KeyboardInterrupt


def cmd_ros(args: argparse.Namespace, out: TextIO, err: TextIO) -> int:
    """``armdyn ros ...``; returns the exit status (2: bad options or no ROS, 1: a node
    failed)."""
    from armdyn.cli import _overrides

    if getattr(args, "ros_command", None) != "run":
        err.write("armdyn: error: usage: armdyn ros run SCENARIO [options]\n")
        return 2
    try:
        from armdyn.ros import require_rospy

        require_rospy()
    except ImportError:
        err.write(f"armdyn: error: {INSTALL_HINT}\n")
        return 2
    from armdyn.ros.session import NodeFailed

    previous = signal.signal(signal.SIGTERM, _interrupt)
    try:
        run = run_over_ros(args.scenario, _overrides(args), clock=args.clock,
                           command_form=args.command_form, timeout_s=args.timeout)
    except (NodeFailed, TimeoutError) as exc:
        err.write(f"armdyn: error: {' '.join(str(exc).split())}\n")
        return 1
    finally:
        signal.signal(signal.SIGTERM, previous)
    result = run.result
    summary = run.summary()
    written: list[Path] = []
    if not args.no_save:
        out_dir = Path(args.out) if args.out else Path("results") / f"{result.scenario.name}-ros"
        written += result.save_log(out_dir)
        if not args.no_plots:
            from armdyn.experiments.plots import plot_run

            written += plot_run(result, out_dir)
    for e in summary["ros_events"]:
        err.write(f"[{e['node']}] t={e['t']:.3f} s: {e['event']}\n")
    if args.json:
        out.write(json.dumps(summary) + "\n")
        if written:
            err.write(f"wrote {len(written)} files to {written[0].parent}\n")
    else:
        from armdyn.experiments.report import format_report

        out.write(format_report(summary))
        rt = summary
        out.write(f"\nROS: clock {rt['clock']}, commands {rt['command_form']}, "
                  f"{rt['ticks']} ticks, {rt['messages_lost']} lost, round trip median "
                  f"{rt['round_trip_median_ms']} ms / p99 {rt['round_trip_p99_ms']} ms, "
                  f"{rt['real_time_factor']:g}x real time\n")
        if written:
            out.write(f"\nwrote {', '.join(p.name for p in written)} to {written[0].parent}/\n")
    return 0
