<?xml version="1.0"?>
<!-- Barrett WAM 7-DOF (wam7w), bare arm, written from shared/reference/wam7-parameters.md:
     kinematics: standard DH of section 1 (libbarrett wam7w.conf); link I frame = DH frame I-1 rotated by qI about z,
       so joint I+-0.013 sits at Tz(d_I) Tx(a_I) Rx(alpha_I) in link I and every joint axis is z;
     inertials: libbarrett set of section 4a. The COM and inertia are given in DH frame I, so each <inertial> origin
       is Tz(d_I) Tx(a_I) applied to the COM, with rpy = (alpha_I, 0, 0) and the inertia tensor as printed;
     limits: positions of section 2 (J4 upper = pi so that the home pose is inside), velocities of section 2 (OWD
       defaults), efforts of section 3 (motor cable torque limits mapped to the joints);
     collision: the capsules, spheres and base box of section 6 (split variants for links 3 and 4), no margin;
     tool: DH frame 7 (the tool plate) as wam_tool on a fixed joint.
     Rotor inertias (armature, section 3) have no URDF field: tact_robot::wam::ARMATURE adds them on both sides. -->
<robot name="wam7">
  <mujoco><compiler fusestatic="false" discardvisual="false" inertiafromgeom="false"/></mujoco>
  <link name="wam_base">
    <collision name="wam_base_box">
      <origin xyz="-0.04 0 0.08" rpy="0 0 0"/>
      <geometry><box size="0.36 0.28 0.16"/></geometry>
    </collision>
  </link>
  <link name="wam_link1">
    <inertial>
      <origin xyz="-0.00443 -0.00066 -0.12189" rpy="-1.5707963267948966 0 0"/>
      <mass value="10.7677"/>
      <inertia ixx="0.13488033" ixy="-0.00213041" ixz="-0.00012485" iyy="0.11328369" iyz="0.00068555" izz="0.0904633"/>
    </inertial>
    <!-- capsule from (0 -0.03 -0.058) to (0 0.03 -0.058) -->
    <collision name="wam_link1_capsule0">
      <origin xyz="0 0 -0.058" rpy="0 1.570796326795 1.570796326795"/>
      <geometry><capsule radius="0.191" length="0.06"/></geometry>
    </collision>
  </link>
  <!-- J1: base yaw -->
  <joint name="wam_joint1" type="revolute">
    <parent link="wam_base"/>
    <child link="wam_link1"/>
    <origin xyz="0 0 0.346" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.6" upper="2.6" velocity="0.75" effort="75.6"/>
  </joint>
  <link name="wam_link2">
    <inertial>
      <origin xyz="-0.00237 -0.01542 0.03106" rpy="1.5707963267948966 0 0"/>
      <mass value="3.8749"/>
      <inertia ixx="0.02140958" ixy="0.00027172" ixz="2.461e-05" iyy="0.01377875" iyz="-0.0018192" izz="0.01558906"/>
    </inertial>
    <!-- capsule from (0 -0.044 0) to (0 0 0) -->
    <collision name="wam_link2_capsule0">
      <origin xyz="0 -0.022 0" rpy="0 1.570796326795 1.570796326795"/>
      <geometry><capsule radius="0.088" length="0.044"/></geometry>
    </collision>
  </link>
  <!-- J2: base pitch -->
  <joint name="wam_joint2" type="revolute">
    <parent link="wam_link1"/>
    <child link="wam_link2"/>
    <origin xyz="0 0 0" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.0" upper="2.0" velocity="0.75" effort="101.7"/>
  </joint>
  <link name="wam_link3">
    <inertial>
      <origin xyz="0.00674 3e-05 0.34249" rpy="-1.5707963267948966 0 0"/>
      <mass value="1.8023"/>
      <inertia ixx="0.05911077" ixy="-0.00249612" ixz="7.38e-06" iyy="0.0032455" iyz="-1.767e-05" izz="0.05927043"/>
    </inertial>
    <!-- capsule from (0 0 0.028) to (0 0 0.467) -->
    <collision name="wam_link3_capsule0">
      <origin xyz="0 0 0.2475" rpy="0 0 0"/>
      <geometry><capsule radius="0.054" length="0.439"/></geometry>
    </collision>
    <!-- capsule from (0 0 0.499) to (0.042 0 0.547) -->
    <collision name="wam_link3_capsule1">
      <origin xyz="0.021 0 0.523" rpy="0 0.718829999622 0"/>
      <geometry><capsule radius="0.062" length="0.063780874876"/></geometry>
    </collision>
  </link>
  <!-- J3: twist -->
  <joint name="wam_joint3" type="revolute">
    <parent link="wam_link2"/>
    <child link="wam_link3"/>
    <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8" upper="2.8" velocity="2.0" effort="60.5"/>
  </joint>
  <link name="wam_link4">
    <inertial>
      <origin xyz="-0.03946592 -0.11927695 6.822e-05" rpy="1.5707963267948966 0 0"/>
      <mass value="2.17266212"/>
      <inertia ixx="0.01067491" ixy="4.503e-05" ixz="-0.00135557" iyy="0.01058659" iyz="-0.00011002" izz="0.00282036"/>
    </inertial>
    <!-- capsule from (0 0 0) to (-0.038 -0.026 0) -->
    <collision name="wam_link4_capsule0">
      <origin xyz="-0.019 1 0" rpy="0 1.570796326795 -2.541542440188"/>
      <geometry><capsule radius="0.062" length="0.046043457733"/></geometry>
    </collision>
    <!-- capsule from (-0.048 -0.098 0) to (-0.045 -0.245 0) -->
    <collision name="wam_link4_capsule1">
      <origin xyz="-0.0465 -0.1715 0" rpy="0 1.570796326795 -1.550390996108"/>
      <geometry><capsule radius="0.057" length="0.147030609058"/></geometry>
    </collision>
  </link>
  <!-- J4: elbow -->
  <joint name="wam_joint4" type="revolute">
    <parent link="wam_link3"/>
    <child link="wam_link4"/>
    <origin xyz="0.045 0 0.55" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.9" upper="3.141592653589793" velocity="2.0" effort="28.8"/>
  </joint>
  <link name="wam_link5">
    <inertial>
      <origin xyz="5.483e-05 0.00148493 0.27113714" rpy="-1.5707963267948966 0 0"/>
      <mass value="0.35655692"/>
      <inertia ixx="0.00037112" ixy="-8e-08" ixz="-3e-08" iyy="1e308" iyz="-1.613e-05" izz="0.00038209"/>
    </inertial>
    <collision name="wam_link5_sphere">
      <origin xyz="0 0 0.2845" rpy="0 0 0"/>
      <geometry><sphere radius="0.045"/></geometry>
    </collision>
  </link>
  <!-- J5: wrist yaw -->
  <joint name="wam_joint5" type="revolute">
    <parent link="wam_link4"/>
    <child link="wam_link5"/>
    <origin xyz="-0.045 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-4.76" upper="1.24" velocity="2.5" effort="11.6"/>
  </joint>
  <link name="wam_link6">
    <inertial>
      <origin xyz="-5.923e-05 -0.02419052 -0.01686123" rpy="1.5707963267948966 0 0"/>
      <mass value="0.40915886"/>
      <inertia ixx="0.00054889" ixy="1.9e-07" ixz="-1e-07" iyy="0.00023846" iyz="-4.43e-05" izz="0.00045133"/>
    </inertial>
    <!-- capsule from (0 -0.026 -0.007) to (0 -0.008 -0.004) -->
    <collision name="wam_link6_capsule0">
      <origin xyz="0 -0.017 -0.0055" rpy="0 1.40564764938 1.570796326795"/>
      <geometry><capsule radius="0.057" length="0.018248287591"/></geometry>
    </collision>
  </link>
  <!-- J6: wrist pitch -->
  <joint name="wam_joint6" type="revolute">
    <parent link="wam_link5"/>
    <child link="wam_link6"/>
    <origin xyz="0 0 0.3" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.6" upper="1.6" velocity="2.5" effort="11.6"/>
  </joint>
  <link name="wam_link7">
    <inertial>
      <origin xyz="0.00014836 7.252e-05 0.05754815" rpy="0 7 0"/>
      <mass value="0.0754827"/>
      <inertia ixx="3.911e-05" ixy="1.9e-07" ixz="0" iyy="3.877e-05" iyz="0" izz="7.614e-05"/>
    </inertial>
    <collision name="wam_link7_sphere">
      <origin xyz="0 0 0.056" rpy="0 0 0"/>
      <geometry><sphere radius="0.046"/></geometry>
    </collision>
  </link>
  <!-- J7: wrist twist -->
  <joint name="wam_joint7" type="revolute">
    <parent link="wam_link6"/>
    <child link="wam_link7"/>
    <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.0" upper="3.0" velocity="2.5" effort="2.6"/>
  </joint>
  <link name="wam_tool"/>
  <!-- the tool plate: DH frame 7 (libbarrett toolplate is the identity) -->
  <joint name="wam_tool_joint" type="fixed">
    <parent link="wam_link7"/>
    <child link="wam_tool"/>
    <origin xyz="0 0 0.0609" rpy="0 0 0"/>
  </joint>
</robot>
