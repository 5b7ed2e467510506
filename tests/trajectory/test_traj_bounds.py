"""Degenerate sizes get one TrajectoryError naming the field, never an arithmetic error."""

from __future__ import annotations

import pytest

from armdyn.errors import TrajectoryError
from armdyn.trajectory import Circle, JointSegment, LineSegment, timing_law
from armdyn.trajectory.timing import MAX_DURATION, MIN_DURATION
import numpy as np


@pytest.mark.parametrize("kw, field", [
    (dict(radius=1e-300, peak_speed=0.5), "radius, arc"),
    (dict(radius=0.1, arc=1e-300, peak_speed=0.5), "radius, arc"),
    (dict(radius=0.1, peak_speed=1e-300), "peak_speed"),
    (dict(radius=0.1, peak_speed=1e300), "peak_speed"),
    (dict(radius=0.1, duration=1e-300), "duration"),
    (dict(radius=0.1, duration=1e300), "duration"),
])
def test_circle_sizes(kw, field):
    with pytest.raises(TrajectoryError) as exc:
        Circle([0.0, 0.0, 0.0], law="trapezoidal" if "peak_speed" in kw else "quintic", **kw)
    assert str(exc.value).startswith(f"{field}:"), exc.value


@pytest.mark.parametrize("name", ["linear", "cubic", "quintic", "trapezoidal"])
def test_law_durations_are_bounded(name):
    for bad in (1e-300, 1e-10, 2e9, 1e300):
        with pytest.raises(TrajectoryError, match="^duration:"):
            timing_law(name, bad)
    for ok in (MIN_DURATION, 1.0, MAX_DURATION):
        law = timing_law(name, ok)
        r, rd, rdd = law.evaluate(0.5 * ok)
        assert np.isfinite([r, rd, rdd]).all()


def test_tiny_limits_name_a_duration_not_an_overflow():
    R = np.eye(3)
    with pytest.raises(TrajectoryError, match="duration"):
        LineSegment([0, 0, 0], R, [0.1, 0, 0], R, v_max=1e-300, a_max=1e-300)
    with pytest.raises(TrajectoryError, match="duration"):
        JointSegment([0.0], [1.0], "quintic", 1e-320)
