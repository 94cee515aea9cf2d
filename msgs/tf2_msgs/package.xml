<?xml version="1.0"?>
<package format="3">
  <name>tf2_msgs</name>
  <version>0.36.0</version>
  <description>tf2_msgs/TFMessage, generated from its definition by the rosidl generators on
    PyPI, for a ROS 2 from PyPI wheels (which do not carry tf2_msgs). With a ROS 2 install,
    its own tf2_msgs is used and this package is not built.</description>
  <maintainer email="maintainers@biped-stack.org">biped stack</maintainer>
  <license>BSD-3-Clause</license>
  <buildtool_depend>ament_cmake</buildtool_depend>
  <buildtool_depend>rosidl_default_generators</buildtool_depend>
  <depend>geometry_msgs</depend>
  <exec_depend>rosidl_default_runtime</exec_depend>
  <member_of_group>rosidl_interface_packages</member_of_group>
  <export><build_type>ament_cmake</build_type></export>
</package>
