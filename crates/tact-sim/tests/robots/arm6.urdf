<?xml version="1.0"?>
<robot name="arm6">
  <mujoco><compiler fusestatic="false" discardvisual="false" inertiafromgeom="false"/></mujoco>
  <link name="a6_base">
    <collision name="a6_base_box">
      <origin xyz="0 0 0.075" rpy="0 0 0"/>
      <geometry><box size="0.2 0.2 0.15"/></geometry>
    </collision>
  </link>
  <link name="a6_link1">
    <inertial>
      <origin xyz="0 0.003 0.1" rpy="0 0 0"/>
      <mass value="4.0"/>
      <inertia ixx="0.0169333" ixy="0.0001" ixz="0" iyy="0.0169333" iyz="0.0002" izz="0.0072"/>
    </inertial>
    <collision name="a6_link1_cylinder">
      <origin xyz="0 0 0.1" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.2"/></geometry>
    </collision>
  </link>
  <joint name="a6_joint1" type="revolute">
    <parent link="a6_base"/>
    <child link="a6_link1"/>
    <origin xyz="0 0 0.15" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9" upper="2.9" velocity="2.0" effort="150"/>
  </joint>
  <link name="a6_link2">
    <inertial>
      <origin xyz="0.004 0 0.225" rpy="0 0.05 0"/>
      <mass value="3.5"/>
      <inertia ixx="0.06125" ixy="-0.0003" ixz="0.0004" iyy="0.06125" iyz="0" izz="0.004375"/>
    </inertial>
    <collision name="a6_link2_cylinder">
      <origin xyz="0 0 0.225" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.45"/></geometry>
    </collision>
  </link>
  <joint name="a6_joint2" type="revolute">
    <parent link="a6_link1"/>
    <child link="a6_link2"/>
    <origin xyz="0 0 0.2" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.0" upper="2.0" velocity="2.0" effort="150"/>
  </joint>
  <link name="a6_link3">
    <inertial>
      <origin xyz="0 -0.002 0.2" rpy="0 0 0"/>
      <mass value="2.0"/>
      <inertia ixx="0.0274667" ixy="0" ixz="-0.0001" iyy="0.0274667" iyz="0.0001" izz="0.0016"/>
    </inertial>
    <collision name="a6_link3_cylinder">
      <origin xyz="0 0 0.2" rpy="0 0 0"/>
      <geometry><cylinder radius="0.04" length="0.4"/></geometry>
    </collision>
  </link>
  <joint name="a6_joint3" type="revolute">
    <parent link="a6_link2"/>
    <child link="a6_link3"/>
    <origin xyz="0 0 0.45" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.6" upper="2.6" velocity="2.5" effort="80"/>
  </joint>
  <link name="a6_link4">
    <inertial>
      <origin xyz="0 0 0.04" rpy="0 0 0"/>
      <mass value="0.8"/>
      <inertia ixx="0.000648" ixy="0" ixz="0" iyy="0.000648" iyz="0" izz="0.000648"/>
    </inertial>
    <collision name="a6_link4_sphere">
      <origin xyz="0 0 0.04" rpy="0 0 0"/>
      <geometry><sphere radius="0.045"/></geometry>
    </collision>
  </link>
  <joint name="a6_joint4" type="revolute">
    <parent link="a6_link3"/>
    <child link="a6_link4"/>
    <origin xyz="0 0 0.4" rpy="0 0 1.5707963267948966"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9" upper="2.9" velocity="3.0" effort="28"/>
  </joint>
  <link name="a6_link5">
    <inertial>
      <origin xyz="0.001 0 0.04" rpy="0 0 0"/>
      <mass value="0.6"/>
      <inertia ixx="0.0005" ixy="0.00001" ixz="0" iyy="0.0005" iyz="0" izz="0.00036"/>
    </inertial>
    <collision name="a6_link5_box">
      <origin xyz="0 0 0.04" rpy="0 0 0"/>
      <geometry><box size="0.06 0.06 0.08"/></geometry>
    </collision>
  </link>
  <joint name="a6_joint5" type="revolute">
    <parent link="a6_link4"/>
    <child link="a6_link5"/>
    <origin xyz="0 0 0.08" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-2.0" upper="2.0" velocity="3.0" effort="28"/>
  </joint>
  <link name="a6_link6">
    <inertial>
      <origin xyz="0 0 0.015" rpy="0 0 0"/>
      <mass value="0.2"/>
      <inertia ixx="7.625e-05" ixy="0" ixz="0" iyy="7.625e-05" iyz="0" izz="0.0001225"/>
    </inertial>
    <collision name="a6_link6_cylinder">
      <origin xyz="0 0 0.015" rpy="0 0 0"/>
      <geometry><cylinder radius="0.035" length="0.03"/></geometry>
    </collision>
  </link>
  <joint name="a6_joint6" type="revolute">
    <parent link="a6_link5"/>
    <child link="a6_link6"/>
    <origin xyz="0 0 0.08" rpy="0 0 0"/>
    <axis xyz="0 0 -1"/>
    <limit lower="-3.0" upper="3.0" velocity="3.0" effort="10"/>
  </joint>
  <link name="a6_flange"/>
  <joint name="a6_flange_joint" type="fixed">
    <parent link="a6_link6"/>
    <child link="a6_flange"/>
    <origin xyz="0 0 0.03" rpy="0 0 0"/>
  </joint>
</robot>
