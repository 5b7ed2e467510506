"""armdyn.ros.timing without ROS: pairing states with their answers (late vs lost), the
inbox's arrival record, the garbage-collector guard and the scheduling fallback."""

from __future__ import annotations

import gc
import types

import numpy as np

from armdyn.ros import timing, wire


def test_a_late_answer_is_late_not_lost_and_not_taken_for_the_next_tick():
    # ticks published at 0, 1, 2, 3 ms, each due when the next begins (the last at 4 ms)
    published = np.array([0.0, 1.0, 2.0, 3.0]) * 1e-3
    due = np.array([1.0, 2.0, 3.0, 4.0]) * 1e-3
    # tick 0 answered at 0.3 ms; tick 1's answer at 2.2 ms (after tick 2 was published, so
    # the first command after tick 2's publication is tick 1's); tick 2's at 2.4 ms; tick 3
    # never answered
    arrivals = [0.3e-3, 2.2e-3, 2.4e-3]
    a = timing.match_answers(published, due, arrivals)
    np.testing.assert_array_equal(a.late, [False, True, False, False])
    np.testing.assert_array_equal(a.lost, [False, False, False, True])
    np.testing.assert_allclose(a.round_trip[:3], [0.3e-3, 1.2e-3, 0.4e-3])
    assert np.isnan(a.round_trip[3])


def test_a_command_before_any_state_answers_nothing():
    published = np.array([1.0, 2.0])
    due = np.array([2.0, 3.0])
    a = timing.match_answers(published, due, [0.5, 1.5, 2.5])
    np.testing.assert_allclose(a.arrival, [1.5, 2.5])
    assert not a.late.any() and not a.lost.any()


def test_answers_come_in_order_even_when_recorded_out_of_order():
    a = timing.match_answers(np.array([0.0, 1.0]), np.array([1.0, 2.0]), [1.5, 0.5])
    np.testing.assert_allclose(a.arrival, [0.5, 1.5])


def test_inbox_records_the_arrival_of_every_complete_command_per_form():
    box = wire.CommandInbox(2)
    box.on_array(types.SimpleNamespace(data=[1.0, 2.0]))
    box.on_joint(0, types.SimpleNamespace(data=1.0))
    assert box.arrivals["joint"] == []                 # joint 1 has not come yet
    box.on_joint(0, types.SimpleNamespace(data=2.0))
    box.on_joint(1, types.SimpleNamespace(data=3.0))  # now both joints have a new value
    box.on_array(types.SimpleNamespace(data=[float("nan"), 2.0]))   # refused: not recorded
    assert len(box.arrivals["array"]) == 1 and len(box.arrivals["joint"]) == 1


def test_quiet_gc_stops_automatic_collection_inside_and_restores_it():
    assert gc.isenabled()
    with timing.quiet_gc():
        assert not gc.isenabled()
    assert gc.isenabled()
    gc.unfreeze()


def test_priority_zero_leaves_the_scheduling_alone():
    assert timing.raise_priority(0, "test") == "normal"
    timing.drop_priority()                               # no error, whatever the policy
