<?xml version="1.0"?>
<robot name="chain3">
  <mujoco><compiler fusestatic="false" discardvisual="false" inertiafromgeom="false"/></mujoco>
  <link name="c3_base">
    <collision name="c3_base_box">
      <origin xyz="0 0 0.05" rpy="0 0 0"/>
      <geometry><box size="0.16 0.16 0.1"/></geometry>
    </collision>
  </link>
  <link name="c3_link1">
    <inertial>
      <origin xyz="0.002 -0.001 0.05" rpy="0 0 0"/>
      <mass value="1.5"/>
      <inertia ixx="0.00185" ixy="0.00002" ixz="-0.00001" iyy="0.00185" iyz="0.00003" izz="0.0012"/>
    </inertial>
    <collision name="c3_link1_cylinder">
      <origin xyz="0 0 0.05" rpy="0 0 0"/>
      <geometry><cylinder radius="0.04" length="0.1"/></geometry>
    </collision>
  </link>
  <joint name="c3_joint1" type="revolute">
    <parent link="c3_base"/>
    <child link="c3_link1"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8" upper="2.8" velocity="2.0" effort="40"/>
  </joint>
  <link name="c3_link2">
    <inertial>
      <origin xyz="0.003 0 0.175" rpy="0.1 -0.2 0.3"/>
      <mass value="1.2"/>
      <inertia ixx="0.0126175" ixy="0.0001" ixz="0.00005" iyy="0.0126175" iyz="-0.0002" izz="0.000735"/>
    </inertial>
    <collision name="c3_link2_cylinder">
      <origin xyz="0 0 0.175" rpy="0 0 0"/>
      <geometry><cylinder radius="0.035" length="0.35"/></geometry>
    </collision>
  </link>
  <joint name="c3_joint2" type="revolute">
    <parent link="c3_link1"/>
    <child link="c3_link2"/>
    <origin xyz="0 0 0.1" rpy="0.3 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.0" upper="2.0" velocity="2.0" effort="30"/>
  </joint>
  <link name="c3_link3">
    <inertial>
      <origin xyz="0 0.002 0.15" rpy="0 0 0"/>
      <mass value="0.8"/>
      <inertia ixx="0.00610667" ixy="0" ixz="0.00002" iyy="0.00610667" iyz="0" izz="0.000213333"/>
    </inertial>
    <collision name="c3_link3_box">
      <origin xyz="0 0 0.15" rpy="0 0 0"/>
      <geometry><box size="0.04 0.04 0.3"/></geometry>
    </collision>
    <collision name="c3_link3_tip">
      <origin xyz="0 0 0.3" rpy="0 0 0"/>
      <geometry><sphere radius="0.03"/></geometry>
    </collision>
  </link>
  <joint name="c3_joint3" type="revolute">
    <parent link="c3_link2"/>
    <child link="c3_link3"/>
    <origin xyz="0 0 0.35" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-2.4" upper="2.4" velocity="3.0" effort="12"/>
  </joint>
  <link name="c3_tip"/>
  <joint name="c3_tip_joint" type="fixed">
    <parent link="c3_link3"/>
    <child link="c3_tip"/>
    <origin xyz="0 0 0.3" rpy="0 0 0"/>
  </joint>
</robot>
