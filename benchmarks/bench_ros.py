"""The ROS transport: round-trip time /joint_states -> command at 250, 500 and 1000 Hz per
command form, messages lost, and the lockstep real-time factor of the circle.

    python benchmarks/bench_ros.py             # writes benchmarks/results/ros.json
    python benchmarks/bench_ros.py --quick     # shorter runs, fewer repeats

Round trip: in wall-clock mode the simulator node stamps each /joint_states message when it
publishes it and each complete command when its last part arrives (time.perf_counter in the
simulator's process); the difference is the round trip through the controller node (its
deserialisation, controller tick and publication included). A tick whose command did not come
back before the next tick is a lost message. Each (rate, form) is one run of the circle
(``--duration`` simulated seconds, the controller at that rate, physics at 1 kHz or the rate if
higher).

Lockstep: real-time factor = simulated time / wall time of the simulator's loop (first tick to
last step), median of repeats; beside it the same figure for the in-process `simulate()`.

Targets (issue 13): p99 under 1 ms at 1 kHz with Float64MultiArray and no message lost;
lockstep at >= 5x real time. The machine may be shared: its load average is recorded.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import time
from pathlib import Path

import numpy as np

from armdyn.experiments.build import build
from armdyn.experiments.scenario import load_scenario
from armdyn.ros.cli import run_over_ros
from armdyn.sim import simulate

HERE = Path(__file__).resolve().parent


def transport(rate: float, form: str, duration: float) -> dict:
    physics = max(1000.0, rate)
    run = run_over_ros("circle", {"rates.control_hz": rate, "rates.physics_hz": physics,
                                  "duration.total_s": duration},
                       clock="wall", command_form=form)
    st = run.sim["stats"]
    rtt = np.array(st["round_trip_s"]) * 1e3
    return {
        "rate_hz": rate, "command_form": form, "physics_hz": physics,
        "ticks": st["ticks"], "answered": int(rtt.size), "lost": st["lost_ticks"],
        "refused": st["refused"],
        "round_trip_median_ms": round(float(np.median(rtt)), 4) if rtt.size else None,
        "round_trip_p90_ms": round(float(np.percentile(rtt, 90)), 4) if rtt.size else None,
        "round_trip_p99_ms": round(float(np.percentile(rtt, 99)), 4) if rtt.size else None,
        "round_trip_max_ms": round(float(rtt.max()), 4) if rtt.size else None,
        "physics_overruns": st["overruns"],
        "real_time_factor": round(st["real_time_factor"], 4),
        "stable": bool(run.result.stable),
        "max_position_error_mm": run.summary()["max_position_error_mm"],
    }


def lockstep(repeats: int) -> dict:
    rtfs, walls, rtts = [], [], []
    for _ in range(repeats):
        run = run_over_ros("circle", clock="sim")
        st = run.sim["stats"]
        rtfs.append(st["real_time_factor"])
        walls.append(run.sim["wall_time_s"])
        rtts.append(st["round_trip_median_s"] * 1e3)
        simulated = float(run.result.log.duration)
    b = build(load_scenario("circle"))
    simulate(b.robot, b.controller, b.reference, b.settings, b.plant, q0=b.q0)  # warm-up
    inproc = []
    for _ in range(repeats):
        b = build(load_scenario("circle"))
        t0 = time.perf_counter()
        log = simulate(b.robot, b.controller, b.reference, b.settings, b.plant, q0=b.q0)
        inproc.append(float(log.duration) / (time.perf_counter() - t0))
    return {
        "scenario": "circle", "simulated_s": simulated, "repeats": repeats,
        "real_time_factor_median": round(statistics.median(rtfs), 3),
        "real_time_factor_all": [round(x, 3) for x in rtfs],
        "wall_time_s_median": round(statistics.median(walls), 4),
        "round_trip_median_ms": round(statistics.median(rtts), 4),
        "in_process_real_time_factor_median": round(statistics.median(inproc), 3),
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--duration", type=float, default=None, help="simulated s per wall run")
    ap.add_argument("--out", default=str(HERE / "results" / "ros.json"))
    args = ap.parse_args()
    duration = args.duration or (2.0 if args.quick else 5.0)
    repeats = 2 if args.quick else 3
    load0 = os.getloadavg()
    rows = []
    for rate in (250.0, 500.0, 1000.0):
        for form in ("array", "joint"):
            r = transport(rate, form, duration)
            rows.append(r)
            print(f"{rate:6.0f} Hz {form:5s}: round trip median {r['round_trip_median_ms']} ms,"
                  f" p99 {r['round_trip_p99_ms']} ms, lost {r['lost']}/{r['ticks']}", flush=True)
    ls = lockstep(repeats)
    print(f"lockstep circle: {ls['real_time_factor_median']}x real time "
          f"(in-process {ls['in_process_real_time_factor_median']}x)", flush=True)
    at1k = next(r for r in rows if r["rate_hz"] == 1000.0 and r["command_form"] == "array")
    doc = {
        "benchmark": "ros",
        "machine": {"python": platform.python_version(), "cpus": os.cpu_count(),
                    "load_average_before": [round(x, 2) for x in load0],
                    "load_average_after": [round(x, 2) for x in os.getloadavg()]},
        "wall_clock_duration_s": duration,
        "transport": rows,
        "lockstep": ls,
        "targets": {
            "p99_under_1ms_at_1khz_array": bool(at1k["round_trip_p99_ms"] is not None
                                                and at1k["round_trip_p99_ms"] < 1.0),
            "no_message_lost_at_1khz_array": at1k["lost"] == 0,
            "lockstep_at_least_5x": ls["real_time_factor_median"] >= 5.0,
        },
    }
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(doc, indent=2) + "\n")
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
