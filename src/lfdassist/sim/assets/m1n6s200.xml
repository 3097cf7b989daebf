<!--
  Kinova Mico m1n6s200 (6 DoF, curved 60-degree wrist, two-finger gripper), written for
  lfdassist from Kinova's published kinematics: the joint origins (xyz, rpy) of the
  m1n6s200 URDF of kinova-ros (kinova_description), the joint limits of joints 2 and 3,
  and Kinova's joint speed limits (enforced by lfdassist's inverse kinematics, not here).
  Joint angles are Kinova's physical angles. Collision geometry: one capsule per link.
  Masses are approximate (kinova_inertial.xacro, rounded); gravity is compensated in the
  arm's bodies, as the arm's own controller does.

  Collision bits: 1 = the scene (table, containers), 2 = arm links, 4 = the bottle,
  8 = hand and fingers. The hand does not collide with the bottle (the grasp is a weld).
-->
<mujoco model="m1n6s200">
  <compiler angle="radian" eulerseq="XYZ" autolimits="true"/>
  <option timestep="0.002" integrator="implicitfast"/>

  <default>
    <default class="mico">
      <joint type="hinge" axis="0 0 1" damping="1" armature="0.3"/>
      <geom type="capsule" contype="2" conaffinity="1" rgba="0.25 0.27 0.30 1" group="2"/>
      <default class="mico_small">
        <joint damping="0.3" armature="0.08"/>
        <geom size="0.025"/>
      </default>
      <default class="mico_hand">
        <geom contype="8" conaffinity="1" rgba="0.20 0.21 0.24 1"/>
      </default>
      <default class="mico_finger">
        <joint range="0 1.3" damping="0.15" armature="0.001"/>
        <geom size="0.009" contype="8" conaffinity="1" rgba="0.55 0.56 0.60 1" mass="0.01"/>
      </default>
    </default>
  </default>

  <worldbody>
    <body name="link_base" childclass="mico">
      <geom name="base" type="cylinder" size="0.042 0.078" pos="0 0 0.078" mass="0.47"/>
      <body name="link_1" pos="0 0 0.15675" euler="0 3.14159265358979 0" gravcomp="1">
        <joint name="joint_1"/>
        <geom name="shoulder" fromto="0 0 0 0 0 -0.105" size="0.038" mass="0.75"/>
        <body name="link_2" pos="0 0.0016 -0.11875" euler="-1.5707963267949 0 3.14159265358979" gravcomp="1">
          <joint name="joint_2" range="0.872664625997165 5.41052068118242"/>
          <geom name="arm" fromto="0 -0.02 0 0 -0.27 0" size="0.035" mass="0.85"/>
          <body name="link_3" pos="0 -0.29 0" euler="0 3.14159265358979 0" gravcomp="1">
            <joint name="joint_3" range="0.610865238198015 5.67232006898157"/>
            <geom name="forearm" fromto="0 0.03 -0.002 0 0.11 -0.0078" size="0.03" mass="0.45"/>
            <body name="link_4" pos="0 0.1231 -0.0086" euler="-1.5707963267949 0 3.14159265358979" childclass="mico_small" gravcomp="1">
              <joint name="joint_4"/>
              <geom name="wrist_1" fromto="0 0 0 0 -0.03703 -0.06414" mass="0.18"/>
              <body name="link_5" pos="0 -0.03703 -0.06414" euler="1.0471975511966 0 3.14159265358979" gravcomp="1">
                <joint name="joint_5"/>
                <geom name="wrist_2" fromto="0 0 0 0 -0.03703 -0.06414" mass="0.18"/>
                <body name="link_6" pos="0 -0.03703 -0.06414" euler="1.0471975511966 0 3.14159265358979" gravcomp="1">
                  <joint name="joint_6"/>
                  <geom name="hand" class="mico_hand" fromto="0 0 -0.01 0 0 -0.095" size="0.034" mass="0.58"/>
                  <site name="end_effector" pos="0 0 -0.16" euler="3.14159265358979 0 1.5707963267949" size="0.006" rgba="1 0 0 1" group="4"/>
                  <body name="finger_1" pos="-0.0025 0.03095 -0.11482" euler="-1.570796327 0.649262481663582 1.5707963267949" childclass="mico_finger" gravcomp="1">
                    <joint name="finger_1"/>
                    <geom name="finger_1_proximal" fromto="0 0 0 0.044 -0.003 0"/>
                    <geom name="finger_1_distal" fromto="0.044 -0.003 0 0.082 -0.003 0" size="0.008"/>
                  </body>
                  <body name="finger_2" pos="-0.0025 -0.03095 -0.11482" euler="-1.570796327 0.649262481663582 -1.5707963267949" childclass="mico_finger" gravcomp="1">
                    <joint name="finger_2"/>
                    <geom name="finger_2_proximal" fromto="0 0 0 0.044 -0.003 0"/>
                    <geom name="finger_2_distal" fromto="0.044 -0.003 0 0.082 -0.003 0" size="0.008"/>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <!-- Velocity interface: each joint's velocity command (rad/s) goes to two actuators:
         an integrated-velocity servo (the activation integrates the command into the
         joint's position reference, tracked with stiffness kp) and a velocity servo
         (damping kv on the velocity error, i.e. velocity feed-forward). -->
    <intvelocity name="joint_1" joint="joint_1" kp="2000"/>
    <intvelocity name="joint_2" joint="joint_2" kp="2000" actrange="0.872664625997165 5.41052068118242"/>
    <intvelocity name="joint_3" joint="joint_3" kp="2000" actrange="0.610865238198015 5.67232006898157"/>
    <intvelocity name="joint_4" joint="joint_4" kp="500"/>
    <intvelocity name="joint_5" joint="joint_5" kp="500"/>
    <intvelocity name="joint_6" joint="joint_6" kp="500"/>
    <velocity name="joint_1_velocity" joint="joint_1" kv="200"/>
    <velocity name="joint_2_velocity" joint="joint_2" kv="200"/>
    <velocity name="joint_3_velocity" joint="joint_3" kv="200"/>
    <velocity name="joint_4_velocity" joint="joint_4" kv="50"/>
    <velocity name="joint_5_velocity" joint="joint_5" kv="50"/>
    <velocity name="joint_6_velocity" joint="joint_6" kv="50"/>
    <position name="finger_1" joint="finger_1" kp="5" ctrlrange="0 1.3"/>
    <position name="finger_2" joint="finger_2" kp="5" ctrlrange="0 1.3"/>
  </actuator>
</mujoco>
