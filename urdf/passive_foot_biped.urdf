<?xml version="1.0"?>
<!--
  Passive-foot 3D biped of the paper (section II, masses from section V.B):
  torso 15.1 kg, hip links 2.3 kg, thighs 3.5 kg, shanks 1.1 kg, small feet 0.1 kg.
  Per leg: actuated hip roll (x), hip pitch (y), knee pitch (y); passive ankle pitch (y).
  Frames follow REP 103/120: x forward, y left, z up; base_link is the torso; l_sole/r_sole
  are the bottom of the feet under the ankle axis.
  The MuJoCo model is generated from this file (biped_core.sim_model); it is the one source.
-->
<robot name="passive_foot_biped">
  <mujoco>
    <compiler angle="radian" discardvisual="false" fusestatic="false" balanceinertia="false"/>
  </mujoco>

  <link name="base_link">
    <inertial>
      <origin xyz="0 0 0.1" rpy="0 0 0"/>
      <mass value="15.1"/>
      <inertia ixx="0.315" ixy="0" ixz="0" iyy="0.300" iyz="0" izz="0.2265"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.15" rpy="0 0 0"/>
      <geometry><box size="0.2 0.3 0.35"/></geometry>
    </visual>
  </link>

  <!-- left leg -->
  <joint name="l_hip_roll" type="revolute">
    <parent link="base_link"/>
    <child link="l_hip"/>
    <origin xyz="0 0.1 -0.05" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.6" upper="0.6" effort="150" velocity="20"/>
    <dynamics damping="0.0" friction="0.0"/>
  </joint>
  <link name="l_hip">
    <inertial>
      <origin xyz="0 0 -0.02" rpy="0 0 0"/>
      <mass value="2.3"/>
      <inertia ixx="0.0045" ixy="0" ixz="0" iyy="0.0045" iyz="0" izz="0.0040"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.02" rpy="0 0 0"/>
      <geometry><box size="0.1 0.08 0.08"/></geometry>
    </visual>
  </link>
  <joint name="l_hip_pitch" type="revolute">
    <parent link="l_hip"/>
    <child link="l_thigh"/>
    <origin xyz="0 0 -0.05" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.6" upper="1.0" effort="150" velocity="20"/>
    <dynamics damping="0.0" friction="0.0"/>
  </joint>
  <link name="l_thigh">
    <inertial>
      <origin xyz="0 0 -0.2" rpy="0 0 0"/>
      <mass value="3.5"/>
      <inertia ixx="0.0600" ixy="0" ixz="0" iyy="0.0600" iyz="0" izz="0.0060"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.225" rpy="0 0 0"/>
      <geometry><cylinder radius="0.04" length="0.45"/></geometry>
    </visual>
  </link>
  <joint name="l_knee" type="revolute">
    <parent link="l_thigh"/>
    <child link="l_shank"/>
    <origin xyz="0 0 -0.45" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0.05" upper="2.4" effort="200" velocity="20"/>
    <dynamics damping="0.0" friction="0.0"/>
  </joint>
  <link name="l_shank">
    <inertial>
      <origin xyz="0 0 -0.18" rpy="0 0 0"/>
      <mass value="1.1"/>
      <inertia ixx="0.0180" ixy="0" ixz="0" iyy="0.0180" iyz="0" izz="0.0010"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.225" rpy="0 0 0"/>
      <geometry><cylinder radius="0.025" length="0.45"/></geometry>
    </visual>
  </link>
  <joint name="l_ankle" type="revolute">
    <parent link="l_shank"/>
    <child link="l_foot"/>
    <origin xyz="0 0 -0.45" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.8" upper="0.8" effort="0" velocity="30"/>
    <dynamics damping="0.02" friction="0.0"/>
  </joint>
  <link name="l_foot">
    <inertial>
      <origin xyz="0 0 -0.025" rpy="0 0 0"/>
      <mass value="0.1"/>
      <inertia ixx="0.00005" ixy="0" ixz="0" iyy="0.00010" iyz="0" izz="0.00008"/>
    </inertial>
    <collision>
      <origin xyz="0 0 -0.03" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.015" length="0.08"/></geometry>
    </collision>
  </link>
  <joint name="l_sole_fixed" type="fixed">
    <parent link="l_foot"/>
    <child link="l_sole"/>
    <origin xyz="0 0 -0.045" rpy="0 0 0"/>
  </joint>
  <link name="l_sole"/>

  <!-- right leg: the left leg mirrored in the x-z plane -->
  <joint name="r_hip_roll" type="revolute">
    <parent link="base_link"/>
    <child link="r_hip"/>
    <origin xyz="0 -0.1 -0.05" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.6" upper="0.6" effort="150" velocity="20"/>
    <dynamics damping="0.0" friction="0.0"/>
  </joint>
  <link name="r_hip">
    <inertial>
      <origin xyz="0 0 -0.02" rpy="0 0 0"/>
      <mass value="2.3"/>
      <inertia ixx="0.0045" ixy="0" ixz="0" iyy="0.0045" iyz="0" izz="0.0040"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.02" rpy="0 0 0"/>
      <geometry><box size="0.1 0.08 0.08"/></geometry>
    </visual>
  </link>
  <joint name="r_hip_pitch" type="revolute">
    <parent link="r_hip"/>
    <child link="r_thigh"/>
    <origin xyz="0 0 -0.05" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.6" upper="1.0" effort="150" velocity="20"/>
    <dynamics damping="0.0" friction="0.0"/>
  </joint>
  <link name="r_thigh">
    <inertial>
      <origin xyz="0 0 -0.2" rpy="0 0 0"/>
      <mass value="3.5"/>
      <inertia ixx="0.0600" ixy="0" ixz="0" iyy="0.0600" iyz="0" izz="0.0060"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.225" rpy="0 0 0"/>
      <geometry><cylinder radius="0.04" length="0.45"/></geometry>
    </visual>
  </link>
  <joint name="r_knee" type="revolute">
    <parent link="r_thigh"/>
    <child link="r_shank"/>
    <origin xyz="0 0 -0.45" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0.05" upper="2.4" effort="200" velocity="20"/>
    <dynamics damping="0.0" friction="0.0"/>
  </joint>
  <link name="r_shank">
    <inertial>
      <origin xyz="0 0 -0.18" rpy="0 0 0"/>
      <mass value="1.1"/>
      <inertia ixx="0.0180" ixy="0" ixz="0" iyy="0.0180" iyz="0" izz="0.0010"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.225" rpy="0 0 0"/>
      <geometry><cylinder radius="0.025" length="0.45"/></geometry>
    </visual>
  </link>
  <joint name="r_ankle" type="revolute">
    <parent link="r_shank"/>
    <child link="r_foot"/>
    <origin xyz="0 0 -0.45" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.8" upper="0.8" effort="0" velocity="30"/>
    <dynamics damping="0.02" friction="0.0"/>
  </joint>
  <link name="r_foot">
    <inertial>
      <origin xyz="0 0 -0.025" rpy="0 0 0"/>
      <mass value="0.1"/>
      <inertia ixx="0.00005" ixy="0" ixz="0" iyy="0.00010" iyz="0" izz="0.00008"/>
    </inertial>
    <collision>
      <origin xyz="0 0 -0.03" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.015" length="0.08"/></geometry>
    </collision>
  </link>
  <joint name="r_sole_fixed" type="fixed">
    <parent link="r_foot"/>
    <child link="r_sole"/>
    <origin xyz="0 0 -0.045" rpy="0 0 0"/>
  </joint>
  <link name="r_sole"/>
</robot>
