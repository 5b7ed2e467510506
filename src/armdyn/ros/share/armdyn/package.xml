<?xml version="1.0"?>
<package format="2">
  <name>armdyn</name>
  <version>0.1.0</version>
  <description>
    armdyn's controller node and simulator node (builtin or MuJoCo physics) over ROS 1 topics:
    /joint_states in, ros_control-style effort commands out, /clock for simulated time. The
    nodes are Python (the armdyn package); this directory holds their launchers and one launch
    file per bundled scenario.
  </description>
  <maintainer email="armdyn@localhost">armdyn</maintainer>
  <license>BSD-3-Clause</license>
  <buildtool_depend>catkin</buildtool_depend>
  <exec_depend>rospy</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
</package>
