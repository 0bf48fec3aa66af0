<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>hri_msgs</name>
  <version>2.0.0</version>
  <description>The subset of ROS4HRI's (REP 155) hri_msgs the hand-over suite reads: IdsList and BodyPosture, with the definitions of ros4hri/hri_msgs, so that rclpy peers in the tests can publish them (no hri_msgs wheel on PyPI). On the robot, use the ros4hri package itself.</description>
  <maintainer email="hsr-handover@example.org">hsr_handover maintainers</maintainer>
  <license>Apache-2.0</license>

  <buildtool_depend>ament_cmake</buildtool_depend>
  <buildtool_depend>rosidl_default_generators</buildtool_depend>

  <depend>std_msgs</depend>

  <exec_depend>rosidl_default_runtime</exec_depend>

  <member_of_group>rosidl_interface_packages</member_of_group>

  <export>
    <build_type>ament_cmake</build_type>
  </export>
</package>
