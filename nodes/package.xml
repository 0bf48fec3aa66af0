<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<!-- The suite's nodes as a ROS 2 package: `colcon build` in a workspace that holds this
     repository builds them with cargo (CMakeLists.txt) and installs them as
     scripts/install.sh does, so `ros2 run hsr_handover dmp_executor` and
     `ros2 launch hsr_handover handover.launch.xml` work. scripts/install.sh copies this file. -->
<package format="3">
  <name>hsr_handover</name>
  <version>0.1.0</version>
  <description>Context-aware robot-to-human hand-over for the Toyota HSR (Rust nodes)</description>
  <maintainer email="hsr-handover@example.org">hsr-handover</maintainer>
  <license>Apache-2.0</license>

  <buildtool_depend>ament_cmake</buildtool_depend>
  <exec_depend>hsr_handover_msgs</exec_depend>

  <export>
    <build_type>ament_cmake</build_type>
  </export>
</package>
