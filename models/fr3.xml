<!-- The Franka Research 3 for franka-sim ($FR3_MJCF, scripts/franka-sim-server): the numbers of models/fr3.urdf
     (whose header cites each source and its licence: Franka's franka_description kinematics, MuJoCo Menagerie's
     inertias and armature, Franka's documented limits), with no meshes: the capsules of the URDF's collision
     model stand in for the links, for the viewer only (contype 0: nothing collides, and franka-sim's
     self-collision reflex finds no fr3_linkN_collision geom, so it is off). No joint damping and no Coulomb
     friction: tact's model has neither, and the simulated robot is then the model tact controls with.
     franka-sim compiles it with actuation off, gravity compensation on every body (the robot's own), a
     1 ms step, and torques applied to qfrc_applied. -->
<mujoco model="fr3">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.001"/>
  <default>
    <geom contype="0" conaffinity="0" density="0" group="2" rgba="0.9 0.9 0.9 1"/>
  </default>
  <worldbody>
    <body name="fr3_link0">
      <geom name="fr3_link0_capsule0" type="capsule" size="0.06 0.015" pos="-0.075 0 0.06" quat="0.707106781187 0 0.707106781187 0"/>
      <body name="fr3_link1" pos="0 0 0.333" quat="1 0 0 0">
        <inertial pos="4.128e-07 -0.0181251 -0.0386036" mass="2.92747" fullinertia="0.0239273 0.0224821 0.0063501 1.33173e-05 -0.000114051 -0.00199503"/>
        <joint name="fr3_joint1" axis="0 0 1" range="-2.7437 2.7437" armature="0.195" actuatorfrcrange="-87 87"/>
        <geom name="fr3_link1_capsule0" type="capsule" size="0.06 0.1415" pos="0 0 -0.1915" quat="1 0 0 0"/>
        <body name="fr3_link2" pos="0 0 0" quat="0.707106781187 -0.707106781187 0 0">
          <inertial pos="0.00318289 -0.0743222 0.00881461" mass="2.93554" fullinertia="0.0419389 0.0251452 0.0617021 0.000202601 0.00407778 -0.00422523"/>
          <joint name="fr3_joint2" axis="0 0 1" range="-1.7837 1.7837" armature="0.195" actuatorfrcrange="-87 87"/>
          <geom name="fr3_link2_capsule0" type="capsule" size="0.06 0.06" pos="0 0 0" quat="1 0 0 0"/>
          <body name="fr3_link3" pos="0 -0.316 0" quat="0.707106781187 0.707106781187 0 0">
            <inertial pos="0.0407016 -0.00482006 -0.0289731" mass="2.2449" fullinertia="0.0241014 0.0197405 0.0190445 0.00240468 -0.00285627 -0.00210421"/>
            <joint name="fr3_joint3" axis="0 0 1" range="-2.9007 2.9007" armature="0.195" actuatorfrcrange="-87 87"/>
            <geom name="fr3_link3_capsule0" type="capsule" size="0.06 0.075" pos="0 0 -0.145" quat="1 0 0 0"/>
            <body name="fr3_link4" pos="0.0825 0 0" quat="0.707106781187 0.707106781187 0 0">
              <inertial pos="-0.0459101 0.0630493 -0.00851879" mass="2.6156" fullinertia="0.03453 0.0288817 0.0412547 0.0132255 0.0101514 -0.000976307"/>
              <joint name="fr3_joint4" axis="0 0 1" range="-3.0421 -0.1518" armature="0.195" actuatorfrcrange="-87 87"/>
              <geom name="fr3_link4_capsule0" type="capsule" size="0.06 0.06" pos="0 0 0" quat="1 0 0 0"/>
              <body name="fr3_link5" pos="-0.0825 0.384 0" quat="0.707106781187 -0.707106781187 0 0">
                <inertial pos="-0.00160396 0.0292536 -0.0972966" mass="2.32712" fullinertia="0.0516103 0.0478773 0.0164237 -0.00571518 -0.00356732 0.010674"/>
                <joint name="fr3_joint5" axis="0 0 1" range="-2.8065 2.8065" armature="0.074" actuatorfrcrange="-12 12"/>
                <geom name="fr3_link5_capsule0" type="capsule" size="0.06 0.05" pos="0 0 -0.26" quat="1 0 0 0"/>
                <geom name="fr3_link5_capsule1" type="capsule" size="0.025 0.07" pos="0 0.08 -0.13" quat="1 0 0 0"/>
                <body name="fr3_link6" pos="0 0 0" quat="0.707106781187 0.707106781187 0 0">
                  <inertial pos="0.0597131 -0.0410295 -0.0101693" mass="1.81704" fullinertia="0.00541232 0.0140583 0.0160808 0.00619345 0.00142192 -0.00131407"/>
                  <joint name="fr3_joint6" axis="0 0 1" range="0.5445 4.5169" armature="0.074" actuatorfrcrange="-12 12"/>
                  <geom name="fr3_link6_capsule0" type="capsule" size="0.05 0.04" pos="0 0 -0.03" quat="1 0 0 0"/>
                  <body name="fr3_link7" pos="0.088 0 0" quat="0.707106781187 0.707106781187 0 0">
                    <inertial pos="0.00452258 0.00862619 -0.0161633" mass="0.627143" fullinertia="0.000210924 0.000177186 5.9932e-05 -2.4333e-05 4.56448e-05 8.74408e-05"/>
                    <joint name="fr3_joint7" axis="0 0 1" range="-3.0159 3.0159" armature="0.074" actuatorfrcrange="-12 12"/>
                    <geom name="fr3_link7_capsule0" type="capsule" size="0.04 0.07" pos="0 0 0.01" quat="1 0 0 0"/>
                    <geom name="fr3_link7_capsule1" type="capsule" size="0.03 0.005" pos="0.0424264068712 0.0424264068712 0.082" quat="0.653281482438 -0.270598050073 0.653281482438 0.270598050073"/>
                    <body name="fr3_link8" pos="0 0 0.107"/>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
</mujoco>
