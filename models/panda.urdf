<?xml version="1.0"?>
<!-- Franka Emika Panda (FER), bare arm to the flange, written for tact from published parameters (facts, retyped
     here; no file of the sources is copied):
     kinematics: Franka's joint frames (the franka_ros franka_description joint origins, Apache-2.0; the same
       frames as Craig's DH table of the Franka Control Interface documentation, "Robot and interface
       specifications", frankaemika.github.io/docs/control_parameters.html): every joint axis is z;
     inertials: MuJoCo Menagerie franka_emika_panda/panda_nohand.xml (google-deepmind/mujoco_menagerie, commit
       9f1b308338c558aa3465c8190468524e783cfb21, Apache-2.0), which matches them to franka_ros's inertial.yaml:
       masses, centres of mass in the link frame and full inertia tensors about the centre of mass in the link's
       axes (MJCF fullinertia order xx yy zz xy xz yz, reordered here to URDF's);
     limits: joint positions, velocities and torques of the FCI documentation ("Limits for Panda":
       q 2.8973 / 1.7628 / 2.8973 / [-3.0718, -0.0698] / 2.8973 / [-0.0175, 3.7525] / 2.8973 rad,
       q_dot 2.175 (J1-J4) and 2.61 (J5-J7) rad/s, tau 87 (J1-J4) and 12 (J5-J7) N·m); the torque-rate limit
       (1000 N·m/s, libfranka's kMaxTorqueRate) has no URDF field: tact_sim::RobotSpec::panda carries it;
     collision: the capsules of franka_description's self-collision model (franka_arm.xacro, safety distance 0),
       each written as one URDF capsule (length = distance between the sphere centres), no margin;
     tool: the flange, 0.107 m along z of link 7 (Franka's frame F, franka_description's link8), as panda_flange
       on a fixed joint.
     Rotor inertias (armature: 0.1 kg·m² on every joint, Menagerie's value) have no URDF field:
     tact_sim::panda::ARMATURE adds them on both sides. The base link carries no inertial: it is fixed. -->
<robot name="panda">
  <mujoco><compiler fusestatic="false" discardvisual="false" inertiafromgeom="false"/></mujoco>
  <link name="panda_link0">
    <!-- capsule from (-0.09 0 0.06) to (-0.06 0 0.06) -->
    <collision name="panda_link0_capsule0">
      <origin xyz="-0.075 0 0.06" rpy="0 1.5707963267948966 0"/>
      <geometry><capsule radius="0.06" length="0.03"/></geometry>
    </collision>
  </link>
  <link name="panda_link1">
    <inertial>
      <origin xyz="0.003875 0.002081 -0.04762" rpy="0 0 0"/>
      <mass value="4.970684"/>
      <inertia ixx="0.70337" ixy="-0.000139" ixz="0.006772" iyy="0.70661" iyz="0.019169" izz="0.009117"/>
    </inertial>
    <!-- capsule from (0 0 -0.333) to (0 0 -0.05) -->
    <collision name="panda_link1_capsule0">
      <origin xyz="0 0 -0.1915" rpy="0 0 0"/>
      <geometry><capsule radius="0.06" length="0.283"/></geometry>
    </collision>
  </link>
  <joint name="panda_joint1" type="revolute">
    <parent link="panda_link0"/>
    <child link="panda_link1"/>
    <origin xyz="0 0 0.333" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" velocity="2.175" effort="87"/>
  </joint>
  <link name="panda_link2">
    <inertial>
      <origin xyz="-0.003141 -0.02872 0.003495" rpy="0 0 0"/>
      <mass value="0.646926"/>
      <inertia ixx="0.007962" ixy="-0.003925" ixz="0.010254" iyy="0.02811" iyz="0.000704" izz="0.025995"/>
    </inertial>
    <!-- capsule from (0 0 -0.06) to (0 0 0.06) -->
    <collision name="panda_link2_capsule0">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><capsule radius="0.06" length="0.12"/></geometry>
    </collision>
  </link>
  <joint name="panda_joint2" type="revolute">
    <parent link="panda_link1"/>
    <child link="panda_link2"/>
    <origin xyz="0 0 0" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.7628" upper="1.7628" velocity="2.175" effort="87"/>
  </joint>
  <link name="panda_link3">
    <inertial>
      <origin xyz="0.027518 0.039252 -0.066502" rpy="0 0 0"/>
      <mass value="3.228604"/>
      <inertia ixx="0.037242" ixy="-0.004761" ixz="-0.011396" iyy="0.036155" iyz="-0.012805" izz="0.01083"/>
    </inertial>
    <!-- capsule from (0 0 -0.22) to (0 0 -0.07) -->
    <collision name="panda_link3_capsule0">
      <origin xyz="0 0 -0.145" rpy="0 0 0"/>
      <geometry><capsule radius="0.06" length="0.15"/></geometry>
    </collision>
  </link>
  <joint name="panda_joint3" type="revolute">
    <parent link="panda_link2"/>
    <child link="panda_link3"/>
    <origin xyz="0 -0.316 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" velocity="2.175" effort="87"/>
  </joint>
  <link name="panda_link4">
    <inertial>
      <origin xyz="-0.05317 0.104419 0.027454" rpy="0 0 0"/>
      <mass value="3.587895"/>
      <inertia ixx="0.025853" ixy="0.007796" ixz="-0.001332" iyy="0.019552" iyz="0.008641" izz="0.028323"/>
    </inertial>
    <!-- capsule from (0 0 -0.06) to (0 0 0.06) -->
    <collision name="panda_link4_capsule0">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><capsule radius="0.06" length="0.12"/></geometry>
    </collision>
  </link>
  <joint name="panda_joint4" type="revolute">
    <parent link="panda_link3"/>
    <child link="panda_link4"/>
    <origin xyz="0.0825 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.0718" upper="-0.0698" velocity="2.175" effort="87"/>
  </joint>
  <link name="panda_link5">
    <inertial>
      <origin xyz="-0.011953 0.041065 -0.038437" rpy="0 0 0"/>
      <mass value="1.225946"/>
      <inertia ixx="0.035549" ixy="-0.002117" ixz="-0.004037" iyy="0.029474" iyz="0.000229" izz="0.008627"/>
    </inertial>
    <!-- capsule from (0 0 -0.31) to (0 0 -0.21): the forearm's lower end -->
    <collision name="panda_link5_capsule0">
      <origin xyz="0 0 -0.26" rpy="0 0 0"/>
      <geometry><capsule radius="0.06" length="0.1"/></geometry>
    </collision>
    <!-- capsule from (0 0.08 -0.2) to (0 0.08 -0.06): the forearm's strut -->
    <collision name="panda_link5_capsule1">
      <origin xyz="0 0.08 -0.13" rpy="0 0 0"/>
      <geometry><capsule radius="0.025" length="0.14"/></geometry>
    </collision>
  </link>
  <joint name="panda_joint5" type="revolute">
    <parent link="panda_link4"/>
    <child link="panda_link5"/>
    <origin xyz="-0.0825 0.384 0" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" velocity="2.61" effort="12"/>
  </joint>
  <link name="panda_link6">
    <inertial>
      <origin xyz="0.060149 -0.014117 -0.010517" rpy="0 0 0"/>
      <mass value="1.666555"/>
      <inertia ixx="0.001964" ixy="0.000109" ixz="-0.001158" iyy="0.004354" iyz="0.000341" izz="0.005433"/>
    </inertial>
    <!-- capsule from (0 0 -0.07) to (0 0 0.01) -->
    <collision name="panda_link6_capsule0">
      <origin xyz="0 0 -0.03" rpy="0 0 0"/>
      <geometry><capsule radius="0.05" length="0.08"/></geometry>
    </collision>
  </link>
  <joint name="panda_joint6" type="revolute">
    <parent link="panda_link5"/>
    <child link="panda_link6"/>
    <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.0175" upper="3.7525" velocity="2.61" effort="12"/>
  </joint>
  <link name="panda_link7">
    <inertial>
      <origin xyz="0.010517 -0.004252 0.061597" rpy="0 0 0"/>
      <mass value="0.735522"/>
      <inertia ixx="0.012516" ixy="-0.000428" ixz="-0.001196" iyy="0.010027" iyz="-0.000741" izz="0.004815"/>
    </inertial>
    <!-- capsule from (0 0 -0.06) to (0 0 0.08) -->
    <collision name="panda_link7_capsule0">
      <origin xyz="0 0 0.01" rpy="0 0 0"/>
      <geometry><capsule radius="0.04" length="0.14"/></geometry>
    </collision>
    <!-- franka_description turns link 7's self-collision frame by pi/4 about z: the capsule from
         0.055 to 0.065 m along (cos pi/4, sin pi/4, 0), at z = 0.082 -->
    <collision name="panda_link7_capsule1">
      <origin xyz="0.0424264068711929 0.0424264068711929 0.082" rpy="0 1.5707963267948966 0.7853981633974483"/>
      <geometry><capsule radius="0.03" length="0.01"/></geometry>
    </collision>
  </link>
  <joint name="panda_joint7" type="revolute">
    <parent link="panda_link6"/>
    <child link="panda_link7"/>
    <origin xyz="0.088 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" velocity="2.61" effort="12"/>
  </joint>
  <link name="panda_flange"/>
  <!-- the flange: Franka's frame F, 0.107 m along z of link 7 -->
  <joint name="panda_flange_joint" type="fixed">
    <parent link="panda_link7"/>
    <child link="panda_flange"/>
    <origin xyz="0 0 0.107" rpy="0 0 0"/>
  </joint>
</robot>
