"""Recorded data in and out: a run's log as a ROS 2 bag in MCAP or a ROS 1 bag, and any of
npz logs, MCAP files and ROS 1 bags read back as joint-space arrays.

    from armdyn.records import load, write_bag
    write_bag(result.log, "log.mcap", joint_names=robot.joint_names, robot_name=robot.name,
              robot_description=urdf)
    rec = load("log.mcap")                          # Recording: t, q, qd, tau, joint_names, ...
    rec = load("robot.bag", joint_names=robot.joint_names, topic="/joint_states")

The bags hold standard messages (:mod:`armdyn.records.messages`), so PlotJuggler, Foxglove,
RViz and ``ros2 bag play`` read them. Writing and reading the bags needs the pure-Python
``rosbags`` package (``pip install "armdyn[records]"``); no ROS install is needed. npz logs
read without it.
"""

from __future__ import annotations

from armdyn.records.messages import TOPICS, command_topic, require_rosbags, topics
from armdyn.records.read import MAX_BYTES, MAX_MESSAGES, Recording, load
from armdyn.records.write import write_bag

__all__ = ["MAX_BYTES", "MAX_MESSAGES", "Recording", "TOPICS", "command_topic", "load",
           "require_rosbags", "topics", "write_bag"]
