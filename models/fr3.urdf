<?xml version="1.0"?>
<!-- Franka Research 3 (FR3), bare arm to the flange, written for tact from published parameters (facts, retyped
     here; no file of the sources is copied):
     kinematics: Franka's own description of the FR3, franka_description (frankaemika/franka_description,
       robots/fr3, Apache-2.0): the same joint frames as the Panda's (d1 = 0.333, d3 = 0.316, a4 = 0.0825,
       a5 = -0.0825, d5 = 0.384, a7 = 0.088, flange 0.107 m), every joint axis z;
     inertials: MuJoCo Menagerie franka_fr3/fr3.xml (google-deepmind/mujoco_menagerie, commit
       7618485a6b874a1526bf0619f56fd6a45e5efe01, Apache-2.0): masses and centres of mass in the link frame as
       given; Menagerie gives each inertia as principal moments (diaginertia) and the principal axes' quaternion,
       written here as the full tensor R diag(I) Rᵀ about the centre of mass in the link's axes (6 significant
       digits; franka_description's inertials.yaml gives the same tensors to those digits);
     limits: joint positions, velocities and torques of Franka's documentation ("Limits for Franka Research 3",
       frankaemika.github.io/docs/control_parameters.html):
       q 2.7437 / 1.7837 / 2.9007 / [-3.0421, -0.1518] / 2.8065 / [0.5445, 4.5169] / 3.0159 rad,
       q_dot 2.62 (J1-J4), 5.26 / 4.18 / 5.26 (J5-J7) rad/s, tau 87 (J1-J4) and 12 (J5-J7) N·m; the torque-rate
       limit (1000 N·m/s, the same documentation's tau_dot_max) has no URDF field: tact_robot::fr3 carries it;
       position-based velocity limits: franka_description's robots/fr3/joint_limits.yaml (deceleration limit and
       velocity offset of each joint), the element Franka's own FR3 URDF carries and libfranka (franka-rs) reads
       from the URDF the robot serves;
     collision: the capsules of franka_description's self-collision model (the arm macro shared by the FR3 and
       the Panda, safety distance 0), each written as one URDF capsule, as in models/panda.urdf;
     tool: the flange, 0.107 m along z of link 7 (Franka's frame F, franka_description's link8), as fr3_flange
       on a fixed joint.
     Rotor inertias (armature: 0.195 kg·m² on J1-J4 and 0.074 kg·m² on J5-J7, Menagerie's values) have no URDF
     field: tact_robot::fr3::ARMATURE adds them. Menagerie's joint damping and Coulomb friction are left out: tact's
     model has neither (models/fr3.xml, the simulator's MJCF, leaves them out too). The base link carries no
     inertial: it is fixed. -->
<robot name="fr3">
  <mujoco><compiler fusestatic="false" discardvisual="false" inertiafromgeom="false"/></mujoco>
  <link name="fr3_link0">
    <!-- capsule from (-0.09 0 0.06) to (-0.06 0 0.06) -->
    <collision name="fr3_link0_capsule0">
      <origin xyz="-0.075 0 0.06" rpy="0 1.5707963267948966 0"/>
      <geometry><capsule radius="0.06" length="0.03"/></geometry>
    </collision>
  </link>
  <link name="fr3_link1">
    <inertial>
      <origin xyz="4.128e-07 -0.0181251 -0.0386036" rpy="0 0 0"/>
      <mass value="2.92747"/>
      <inertia ixx="0.0239273" ixy="1.33173e-05" ixz="-0.000114051" iyy="0.0224821" iyz="-0.00199503" izz="0.0063501"/>
    </inertial>
    <!-- capsule from (0 0 -0.333) to (0 0 -0.05) -->
    <collision name="fr3_link1_capsule0">
      <origin xyz="0 0 -0.1915" rpy="0 0 0"/>
      <geometry><capsule radius="0.06" length="0.283"/></geometry>
    </collision>
  </link>
  <joint name="fr3_joint1" type="revolute">
    <parent link="fr3_link0"/>
    <child link="fr3_link1"/>
    <origin xyz="0 0 0.333" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.7437" upper="2.7437" velocity="2.62" effort="87"/>
    <position_based_velocity_limits deceleration_limit="6.0" velocity_offset="0.30"/>
  </joint>
  <link name="fr3_link2">
    <inertial>
      <origin xyz="0.00318289 -0.0743222 0.00881461" rpy="0 0 0"/>
      <mass value="2.93554"/>
      <inertia ixx="0.0419389" ixy="0.000202601" ixz="0.00407778" iyy="0.0251452" iyz="-0.00422523" izz="0.0617021"/>
    </inertial>
    <!-- capsule from (0 0 -0.06) to (0 0 0.06) -->
    <collision name="fr3_link2_capsule0">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><capsule radius="0.06" length="0.12"/></geometry>
    </collision>
  </link>
  <joint name="fr3_joint2" type="revolute">
    <parent link="fr3_link1"/>
    <child link="fr3_link2"/>
    <origin xyz="0 0 0" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.7837" upper="1.7837" velocity="2.62" effort="87"/>
    <position_based_velocity_limits deceleration_limit="2.585" velocity_offset="0.20"/>
  </joint>
  <link name="fr3_link3">
    <inertial>
      <origin xyz="0.0407016 -0.00482006 -0.0289731" rpy="0 0 0"/>
      <mass value="2.2449"/>
      <inertia ixx="0.0241014" ixy="0.00240468" ixz="-0.00285627" iyy="0.0197405" iyz="-0.00210421" izz="0.0190445"/>
    </inertial>
    <!-- capsule from (0 0 -0.22) to (0 0 -0.07) -->
    <collision name="fr3_link3_capsule0">
      <origin xyz="0 0 -0.145" rpy="0 0 0"/>
      <geometry><capsule radius="0.06" length="0.15"/></geometry>
    </collision>
  </link>
  <joint name="fr3_joint3" type="revolute">
    <parent link="fr3_link2"/>
    <child link="fr3_link3"/>
    <origin xyz="0 -0.316 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9007" upper="2.9007" velocity="2.62" effort="87"/>
    <position_based_velocity_limits deceleration_limit="3.50" velocity_offset="0.20"/>
  </joint>
  <link name="fr3_link4">
    <inertial>
      <origin xyz="-0.0459101 0.0630493 -0.00851879" rpy="0 0 0"/>
      <mass value="2.6156"/>
      <inertia ixx="0.03453" ixy="0.0132255" ixz="0.0101514" iyy="0.0288817" iyz="-0.000976307" izz="0.0412547"/>
    </inertial>
    <!-- capsule from (0 0 -0.06) to (0 0 0.06) -->
    <collision name="fr3_link4_capsule0">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><capsule radius="0.06" length="0.12"/></geometry>
    </collision>
  </link>
  <joint name="fr3_joint4" type="revolute">
    <parent link="fr3_link3"/>
    <child link="fr3_link4"/>
    <origin xyz="0.0825 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.0421" upper="-0.1518" velocity="2.62" effort="87"/>
    <position_based_velocity_limits deceleration_limit="4.00" velocity_offset="0.30"/>
  </joint>
  <link name="fr3_link5">
    <inertial>
      <origin xyz="-0.00160396 0.0292536 -0.0972966" rpy="0 0 0"/>
      <mass value="2.32712"/>
      <inertia ixx="0.0516103" ixy="-0.00571518" ixz="-0.00356732" iyy="0.0478773" iyz="0.010674" izz="0.0164237"/>
    </inertial>
    <!-- capsule from (0 0 -0.31) to (0 0 -0.21): the forearm's lower end -->
    <collision name="fr3_link5_capsule0">
      <origin xyz="0 0 -0.26" rpy="0 0 0"/>
      <geometry><capsule radius="0.06" length="0.1"/></geometry>
    </collision>
    <!-- capsule from (0 0.08 -0.2) to (0 0.08 -0.06): the forearm's strut -->
    <collision name="fr3_link5_capsule1">
      <origin xyz="0 0.08 -0.13" rpy="0 0 0"/>
      <geometry><capsule radius="0.025" length="0.14"/></geometry>
    </collision>
  </link>
  <joint name="fr3_joint5" type="revolute">
    <parent link="fr3_link4"/>
    <child link="fr3_link5"/>
    <origin xyz="-0.0825 0.384 0" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8065" upper="2.8065" velocity="5.26" effort="12"/>
    <position_based_velocity_limits deceleration_limit="17.0" velocity_offset="0.35"/>
  </joint>
  <link name="fr3_link6">
    <inertial>
      <origin xyz="0.0597131 -0.0410295 -0.0101693" rpy="0 0 0"/>
      <mass value="1.81704"/>
      <inertia ixx="0.00541232" ixy="0.00619345" ixz="0.00142192" iyy="0.0140583" iyz="-0.00131407" izz="0.0160808"/>
    </inertial>
    <!-- capsule from (0 0 -0.07) to (0 0 0.01) -->
    <collision name="fr3_link6_capsule0">
      <origin xyz="0 0 -0.03" rpy="0 0 0"/>
      <geometry><capsule radius="0.05" length="0.08"/></geometry>
    </collision>
  </link>
  <joint name="fr3_joint6" type="revolute">
    <parent link="fr3_link5"/>
    <child link="fr3_link6"/>
    <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="0.5445" upper="4.5169" velocity="4.18" effort="12"/>
    <position_based_velocity_limits deceleration_limit="5.5" velocity_offset="0.35"/>
  </joint>
  <link name="fr3_link7">
    <inertial>
      <origin xyz="0.00452258 0.00862619 -0.0161633" rpy="0 0 0"/>
      <mass value="0.627143"/>
      <inertia ixx="0.000210924" ixy="-2.4333e-05" ixz="4.56448e-05" iyy="0.000177186" iyz="8.74408e-05" izz="5.9932e-05"/>
    </inertial>
    <!-- capsule from (0 0 -0.06) to (0 0 0.08) -->
    <collision name="fr3_link7_capsule0">
      <origin xyz="0 0 0.01" rpy="0 0 0"/>
      <geometry><capsule radius="0.04" length="0.14"/></geometry>
    </collision>
    <!-- franka_description turns link 7's self-collision frame by pi/4 about z: the capsule from
         0.055 to 0.065 m along (cos pi/4, sin pi/4, 0), at z = 0.082 -->
    <collision name="fr3_link7_capsule1">
      <origin xyz="0.0424264068711929 0.0424264068711929 0.082" rpy="0 1.5707963267948966 0.7853981633974483"/>
      <geometry><capsule radius="0.03" length="0.01"/></geometry>
    </collision>
  </link>
  <joint name="fr3_joint7" type="revolute">
    <parent link="fr3_link6"/>
    <child link="fr3_link7"/>
    <origin xyz="0.088 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.0159" upper="3.0159" velocity="5.26" effort="12"/>
    <position_based_velocity_limits deceleration_limit="17.0" velocity_offset="0.35"/>
  </joint>
  <link name="fr3_flange"/>
  <!-- the flange: Franka's frame F, 0.107 m along z of link 7 -->
  <joint name="fr3_flange_joint" type="fixed">
    <parent link="fr3_link7"/>
    <child link="fr3_flange"/>
    <origin xyz="0 0 0.107" rpy="0 0 0"/>
  </joint>
</robot>
