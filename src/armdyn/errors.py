"""Exceptions raised by armdyn.

Every error armdyn raises for bad input is a :class:`ValueError` or a subclass of it, so a
caller can catch one type. The subclasses say which stage of the pipeline refused the input.
"""

from __future__ import annotations


class ArmdynError(ValueError):
    """Base class of armdyn's own input errors."""


class ModelError(ArmdynError):
    """A robot description (YAML, DH table, URDF) is broken or inconsistent."""


class TrajectoryError(ArmdynError):
    """A trajectory was asked for with impossible or ill-formed parameters."""


class ControlError(ArmdynError):
    """A controller was configured with bad gains, options or a mismatched model.

    ``fix``: option values that would resolve it (e.g. ``{"inverse": "pinv"}``), for a caller
    that can say how to set them (a scenario file, the CLI's ``--set``); empty if none."""

    def __init__(self, *args: object, fix: dict[str, str] | None = None) -> None:
        super().__init__(*args)
        self.fix: dict[str, str] = dict(fix or {})


class ScenarioError(ArmdynError):
    """A scenario file or option is broken."""


class IKError(ArmdynError):
    """Inverse kinematics could not reach the target (see the solver's result for details)."""


class RecordError(ArmdynError):
    """A recording (npz log, MCAP, ROS 1 bag) cannot be read or written as asked: the message
    names the file, and the topic and joint where there is one."""
