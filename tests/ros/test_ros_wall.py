"""Wall-clock mode: real latency, and the circle still tracked."""

from __future__ import annotations

import json

import numpy as np

from armdyn.sim.log import SimLog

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
    assert wall["messages_lost"] + wall["messages_late"] < 0.1 * wall["ticks"]


def test_wall_clock_adds_the_scenario_delay_to_the_real_latency(tmp_path):
    code, out, err = cli("ros", "run", "circle", "--clock", "wall", "--delay", "0.004",
                         "--duration", "1.0", "--json", "--no-plots", "--out", str(tmp_path))
    assert code == 0, err
    log = SimLog.load(tmp_path / "log.npz")
    lat = log.tick_latency[log.tick_latency >= 0]          # -1: a tick whose command was lost
    assert lat.size > 0.9 * log.control_times.size
    # at least one physics step of real latency, then the scenario's 4 ms
    assert lat.min() >= 0.004 + 0.001 - 1e-12
    assert np.median(lat) <= 0.004 + 0.004                 # the answer comes within a period
