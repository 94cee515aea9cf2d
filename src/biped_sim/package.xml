<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>biped_sim</name>
  <version>0.1.0</version>
  <description>Simulation and experiments of the passive-foot biped, beside the control core:
    the MuJoCo plant, scenarios and disturbances, the core runner, sweeps, reports and the QP
    baseline. ROS-free.</description>
  <maintainer email="biped@example.org">biped maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>biped_core</exec_depend>
  <exec_depend>biped_wire</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>mujoco</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
