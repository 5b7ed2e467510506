"""The topics and standard messages of armdyn's bags, for ROS 2 (CDR, in MCAP) and ROS 1.

=============================  ==============================  ================================
topic                          message                         content
=============================  ==============================  ================================
``/joint_states``              sensor_msgs/JointState          q [rad], qd [rad/s], tau [N·m]
                                                               (the torque applied)
``/effort_command``            std_msgs/Float64MultiArray      the controller's command [N·m]
                                                               (layout: one dimension "joints")
``/end_frame/pose``            geometry_msgs/PoseStamped       the end frame in the base frame
``/end_frame/reference_pose``  geometry_msgs/PoseStamped       its reference
``/robot_description``         std_msgs/String                 the robot as URDF (once, at t=0)
=============================  ==============================  ================================

Each sample is stamped with the run's time (t = 0 at the start; header stamps and the bag's
receive times alike).
"""

from __future__ import annotations

from typing import Any

__all__ = ["BASE_FRAME", "TOPICS", "require_rosbags", "typestore"]

#: topic -> message type (ROS 2 names; ROS 1 bags use the same types)
TOPICS = {
    "/joint_states": "sensor_msgs/msg/JointState",
    "/effort_command": "std_msgs/msg/Float64MultiArray",
    "/end_frame/pose": "geometry_msgs/msg/PoseStamped",
    "/end_frame/reference_pose": "geometry_msgs/msg/PoseStamped",
    "/robot_description": "std_msgs/msg/String",
}
#: the frame_id of the poses
BASE_FRAME = "base"

_HINT = 'rosbags is not installed; bags and MCAP files need it: pip install "armdyn[records]"'


def require_rosbags() -> None:
    """Raise ImportError (naming ``pip install "armdyn[records]"``) if rosbags is missing."""
    try:
        import rosbags.typesys  # noqa: F401
    except ImportError as exc:
        raise ImportError(_HINT, name="rosbags") from exc


def typestore(ros1: bool) -> Any:
    """The rosbags type store of ROS 1 (Noetic) or ROS 2 (Humble) standard messages."""
    require_rosbags()
    from rosbags.typesys import Stores, get_typestore

    return get_typestore(Stores.ROS1_NOETIC if ros1 else Stores.ROS2_HUMBLE)
