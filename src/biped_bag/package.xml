<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>biped_bag</name>
  <version>0.1.0</version>
  <description>ROS-free rosbag2-compatible MCAP bags: writer (metadata version 9, ros2msg
    schemas, QoS metadata), reader for rosbag2 bags (single and multi-file, metadata
    versions 4-9), crash recovery (reindex) and bag summaries.</description>
  <maintainer email="biped@example.org">biped maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>biped_core</exec_depend>
  <exec_depend>python3-yaml</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
