"""ROS 1 nodes: armdyn's controller and armdyn's (or MuJoCo's) physics over real topics — the
thesis's architecture (a controller node talking to the simulator through ros_control effort
controllers, §3.3, Figure 3.1). ``docs/ros.md`` has the contract and the details.

- :mod:`armdyn.ros.sim_node` — the simulator node: the plant at the physics rate, publishes
  ``/joint_states`` and ``/clock``, takes effort commands on both ros_control forms, holds
  them (zero-order hold), saturates them, writes the run's log;
- :mod:`armdyn.ros.wall_loop` — the simulator's wall-clock loop (physics paced to the wall
  clock); :mod:`armdyn.ros.timing` — real-time priority, the garbage-collector guard, and the
  pairing of ticks with their answers (round trip, late, lost);
- :mod:`armdyn.ros.controller_node` — the controller node: a registered armdyn controller and
  the scenario's reference, ticking on each ``/joint_states`` message, publishing efforts;
- :mod:`armdyn.ros.session` — a rosmaster on 127.0.0.1 and the node processes, cleaned up on
  exit, Ctrl-C or a node crash;
- :mod:`armdyn.ros.cli` — ``armdyn ros run SCENARIO``.

Importing :mod:`armdyn` never needs ROS, nor does importing this package: ``rospy`` is imported
only by the nodes, with an error naming the install script when it is missing. The ROS package
(``package.xml``, ``launch/``, ``nodes/``) is :func:`package_path` / ``armdyn``, so that
``ROS_PACKAGE_PATH=$(dirname $(python3 -m armdyn.ros.package)) roslaunch armdyn circle.launch``
runs a bundled scenario from a ROS installation.
"""

from __future__ import annotations

from pathlib import Path

__all__ = ["INSTALL_HINT", "package_path", "require_rospy"]

#: what to do when rospy is missing (the message of every "ROS is not installed" error)
INSTALL_HINT = ("ROS 1 (rospy) is not installed for this Python; install it with: "
                "PYTHON=$(command -v python3) bash scripts/install_ros.sh as root (Debian's "
                "python3-rospy, python3-roslaunch, python3-sensor-msgs, python3-std-msgs, linked "
                "onto the end of this Python's sys.path)")


def package_path() -> Path:
    """The directory of the ``armdyn`` ROS package (holds ``package.xml``, ``launch/``,
    ``nodes/``); its parent goes on ``ROS_PACKAGE_PATH``."""
    return Path(__file__).resolve().parent / "share" / "armdyn"


def require_rospy():  # type: ignore[no-untyped-def]
    """``rospy``, or an ImportError naming the install script."""
    try:
        import rospy
    except ImportError as exc:
        raise ImportError(INSTALL_HINT) from exc
    return rospy
