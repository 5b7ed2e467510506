"""The scenario both nodes build, from the same command-line words: ``SCENARIO`` (bundled name
or YAML file) and ``--overrides JSON`` (scenario field -> value, as ``armdyn run``'s options
give them: ``{"rates.control_hz": 500, "backend": "mujoco"}``)."""

from __future__ import annotations

import argparse
import json

from armdyn.errors import ScenarioError
from armdyn.experiments.build import Built, build
from armdyn.experiments.scenario import load_scenario

__all__ = ["add_scenario_arguments", "built_from_args", "strip_ros_arguments"]


def add_scenario_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("scenario", help="bundled scenario name or YAML file")
    p.add_argument("--overrides", default="{}", metavar="JSON",
                   help="scenario fields to override, as a JSON object")


def built_from_args(args: argparse.Namespace) -> Built:
    """Load and build the scenario named by ``args``.

    Raises:
        ScenarioError: bad overrides JSON, or a scenario that cannot be built.
    """
    try:
        overrides = json.loads(args.overrides or "{}")
    except json.JSONDecodeError as exc:
        raise ScenarioError(f"--overrides: not JSON ({exc})") from exc
    if not isinstance(overrides, dict):
        raise ScenarioError("--overrides: must be a JSON object (field -> value)")
    return build(load_scenario(args.scenario, overrides))


def strip_ros_arguments(argv: list[str]) -> list[str]:
    """``argv`` without the ``name:=value`` remappings roslaunch appends (``__name:=``,
    ``__log:=``)."""
    return [a for a in argv if ":=" not in a]
