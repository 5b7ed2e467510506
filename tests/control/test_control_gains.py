"""Gain parsing and torque saturation."""

from __future__ import annotations

import numpy as np
import pytest

from armdyn.control import gain_diagonal, gain_matrix, saturate
from armdyn.control.saturation import effort_limits
from armdyn.errors import ControlError


def test_gain_forms():
    np.testing.assert_array_equal(gain_diagonal(5, 3, "k"), [5, 5, 5])
    np.testing.assert_array_equal(gain_diagonal([1, 2, 3], 3, "k"), [1, 2, 3])
    np.testing.assert_array_equal(gain_diagonal(np.diag([1.0, 2, 3]), 3, "k"), [1, 2, 3])
    np.testing.assert_array_equal(gain_diagonal(np.arange(7.0), 7, "k"), np.arange(7.0))
    np.testing.assert_array_equal(gain_matrix(2.0, 3, "k"), 2 * np.eye(3))
    assert not gain_diagonal(1.0, 3, "k").flags.writeable


@pytest.mark.parametrize("value, match", [
    (-1.0, "kp_position: gains must be >= 0"),
    ([1.0, -2.0, 3.0], ">= 0"),
    ([1.0, 2.0], r"shape \(2,\)"),
    (np.ones((3, 3)), "must be diagonal"),
    (np.ones((2, 2)), r"shape \(2, 2\)"),
    ([1.0, np.nan, 2.0], "finite"),
    ("stiff", "expected a number"),
    (True, "expected a number"),
])
def test_gain_errors_name_the_gain(value, match):
    with pytest.raises(ControlError, match=match):
        gain_diagonal(value, 3, "kp_position")


def test_positive_gains():
    with pytest.raises(ControlError, match="> 0"):
        gain_diagonal([1.0, 0.0, 1.0], 3, "k", positive=True)


def test_saturate():
    tau = np.array([10.0, -80.0, 35.0, -1.0])
    lim = np.array([71.3, 71.3, 34.8, np.inf])
    out, sat = saturate(tau, lim)
    np.testing.assert_array_equal(out, [10.0, -71.3, 34.8, -1.0])
    np.testing.assert_array_equal(sat, [False, True, True, False])
    assert tau[1] == -80.0                            # input untouched


def test_effort_limits():
    np.testing.assert_array_equal(effort_limits(None, [1.0, 2.0], 2), [1.0, 2.0])
    np.testing.assert_array_equal(effort_limits(5.0, [1.0, 2.0], 2), [5.0, 5.0])
    with pytest.raises(ControlError, match=r"shape \(2,\)"):
        effort_limits([1.0, 2.0, 3.0], [1.0, 2.0], 2)
    with pytest.raises(ControlError, match="> 0"):
        effort_limits([1.0, 0.0], [1.0, 2.0], 2)
