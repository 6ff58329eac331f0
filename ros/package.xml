<?xml version="1.0"?>
<package format="2">
  <name>openhand_node</name>
  <version>0.1.0</version>
  <description>
    ijpf's drop-in for the Yale OpenHand lab's openhand_node: the same services and service
    types on the Bullet twin or on the real Model O (through ijpf's HAL), and ijpf's topics (the
    tracked POM, joint states, the palm camera) and experiment service. See docs/ros.md.
  </description>
  <maintainer email="team@ijpf.dev">ijpf developers</maintainer>
  <license>MIT</license>

  <buildtool_depend>catkin</buildtool_depend>
  <build_depend>message_generation</build_depend>
  <depend>roscpp</depend>
  <depend>std_msgs</depend>
  <depend>geometry_msgs</depend>
  <depend>sensor_msgs</depend>
  <exec_depend>message_runtime</exec_depend>
  <test_depend>rostest</test_depend>
  <test_depend>rospy</test_depend>
  <test_depend>rosbag</test_depend>
</package>
