"""Wall-clock mode: real latency, and the circle still tracked."""

from __future__ import annotations

import json

from _ros_helpers import cli, needs_ros

pytestmark = needs_ros


def test_wall_clock_at_250_hz_tracks_the_circle_within_twice_one_period_of_delay():
    code, out, err = cli("run", "circle", "--delay", "0.004", "--json", "--no-save")
    assert code == 0, err
    delayed = json.loads(out)
    code, out, err = cli("ros", "run", "circle", "--clock", "wall", "--json", "--no-save")
    assert code == 0, err
    wall = json.loads(out)
    assert wall["clock"] == "wall" and wall["rate_hz"] == 250.0
    assert wall["stable"], wall["reason"]
    assert delayed["stable"]
    assert wall["max_position_error_mm"] <= 2.0 * delayed["max_position_error_mm"], (
        wall["max_position_error_mm"], delayed["max_position_error_mm"])
    # a real loop: the simulator ran at about the wall clock, and commands came back
    assert 0.5 < wall["real_time_factor"] < 1.2
    assert wall["round_trip_median_ms"] is not None and wall["round_trip_median_ms"] > 0
    assert wall["messages_lost"] < 0.1 * wall["ticks"]
