"""Re-run the gain sets of the thesis's Tables 5.1-5.6 on armdyn's builtin simulator.

    python examples/thesis_tables.py            # about 15 s
    python examples/thesis_tables.py --delay    # with one controller period of latency

Each row is one `armdyn run circle` with --rate/--kp/--kd/--payload; "Unstable" where the run
diverges. The thesis ran Gazebo through ROS, whose non-real-time loop adds latency; --delay adds
one controller period of sensor-to-actuator delay, which is what makes the gain sets the thesis
reports unstable at 50 Hz unstable here.
"""

from __future__ import annotations

import argparse

from armdyn.experiments import load_scenario, run_scenario

ROWS = [  # (table, rate [Hz], KP, KD, payload [kg])
    ("5.1", 250, 600, 50, 0.0), ("5.1", 250, 900, 50, 0.0), ("5.1", 250, 1000, 50, 0.0),
    ("5.1", 250, 1200, 50, 0.0), ("5.1", 250, 2000, 50, 0.0),
    ("5.2", 100, 600, 50, 0.0), ("5.2", 100, 900, 50, 0.0), ("5.2", 100, 2000, 50, 0.0),
    ("5.3", 50, 100, 10, 0.0), ("5.3", 50, 200, 10, 0.0), ("5.3", 50, 200, 25, 0.0),
    ("5.3", 50, 200, 50, 0.0), ("5.3", 50, 300, 10, 0.0),
    ("5.4", 250, 900, 50, 2.0), ("5.4", 250, 1200, 50, 2.0),
    ("5.5", 100, 900, 50, 2.0),
    ("5.6", 50, 200, 25, 2.0), ("5.6", 50, 200, 25, 1.0),
]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--delay", action="store_true", help="one controller period of latency")
    args = ap.parse_args()
    print(f"{'table':<6}{'rate':>6}{'KP':>7}{'KD':>5}{'load':>6}  "
          f"{'IAE pos [mm·s]':>15}{'max pos [mm]':>13}{'IAE ori [deg·s]':>16}{'max ori [deg]':>14}")
    for table, rate, kp, kd, payload in ROWS:
        ov = {"rates.control_hz": rate, "controller.kp": kp, "controller.kd": kd,
              "payload.mass_kg": payload, "latency.delay_s": (1.0 / rate) if args.delay else 0.0}
        s = run_scenario(load_scenario("circle", ov)).summary()
        head = f"{table:<6}{rate:>6}{kp:>7}{kd:>5}{payload:>6g}  "
        if not s["stable"]:
            print(head + f"{'Unstable':>15}")
            continue
        print(head + f"{s['iae_position_mm_s']:>15.3f}{s['max_position_error_mm']:>13.3f}"
              f"{s['iae_orientation_deg_s']:>16.3f}{s['max_orientation_error_deg']:>14.3f}")


if __name__ == "__main__":
    main()
