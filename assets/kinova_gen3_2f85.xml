<!--
  Kinova Gen3 7-DoF arm with a Robotiq 2F-85 gripper, primitive geometry.

  Written for husls_lib (our own model). Numbers carried over from published figures:
  * link frames, joint ranges, link masses / CoMs / principal inertias: Kinova Gen3
    kinematic and inertial parameters as listed in MuJoCo Menagerie `kinova_gen3`
    (arm total 8.19 kg);
  * joint torque limits: Kinova Gen3 user guide continuous torques (large actuators
    joints 1-4: 32 N m, small actuators joints 5-7: 13 N m), used only when real
    torque limits are switched on;
  * 2F-85 gripper: base 0.777 kg (Menagerie `robotiq_2f85`), fingers lumped to 2 x 0.06 kg
    (total ~0.9 kg); the fingers are rigid (the thesis never actuates them).
  * armature: reflected rotor inertia estimate J_rotor * N^2 with harmonic-drive ratio
    N = 100 (large: J ~ 1.0e-5 kg m^2 -> 0.10 kg m^2, small: J ~ 4e-6 kg m^2 -> 0.04 kg m^2).
    It is physical and is what keeps the light wrist links stable at the 4 ms timestep.

  This file describes the RIGHT arm. The left arm is its mirror image, made by
  husls_lib.robot (reflection through the sagittal plane), so both arms are exactly
  symmetric for the same joint angles.
  Geoms use group 2 (visible); contacts are configured by husls_lib.robot.
-->
<mujoco model="kinova_gen3_2f85">
  <compiler angle="radian" autolimits="true"/>
  <default>
    <default class="gen3">
      <joint damping="0.5"/>
      <geom contype="0" conaffinity="0" group="2" rgba="0.75 0.75 0.77 1" mass="0"/>
      <default class="large">
        <joint armature="0.10"/>
        <position kp="500" kv="50" forcerange="-32 32" forcelimited="false"/>
      </default>
      <default class="small">
        <joint armature="0.04"/>
        <position kp="100" kv="10" forcerange="-13 13" forcelimited="false"/>
      </default>
      <default class="gripper">
        <geom rgba="0.15 0.15 0.15 1"/>
      </default>
    </default>
  </default>

  <worldbody>
    <body name="base_link" childclass="gen3">
      <inertial pos="-0.000648 -0.000166 0.084487" quat="0.999294 0.00139618 -0.0118387 0.035636"
        mass="1.697" diaginertia="0.00462407 0.00449437 0.00207755"/>
      <geom name="base" type="cylinder" size="0.045 0.075" pos="0 0 0.075"/>
      <body name="shoulder_link" pos="0 0 0.15643" quat="0 1 0 0">
        <inertial pos="-2.3e-05 -0.010364 -0.07336" quat="0.707051 0.0451246 -0.0453544 0.704263"
          mass="1.3773" diaginertia="0.00488868 0.00457 0.00135132"/>
        <joint name="joint_1" class="large"/>
        <geom name="shoulder" type="capsule" size="0.045" fromto="0 0 0 0 0.005375 -0.12838"/>
        <body name="half_arm_1_link" pos="0 0.005375 -0.12838" quat="1 1 0 0">
          <inertial pos="-4.4e-05 -0.09958 -0.013278" quat="0.482348 0.516286 -0.516862 0.483366"
            mass="1.1636" diaginertia="0.0113017 0.011088 0.00102532"/>
          <joint name="joint_2" class="large" range="-2.24 2.24"/>
          <geom name="half_arm_1" type="capsule" size="0.045" fromto="0 0 0 0 -0.21038 -0.006375"/>
          <body name="half_arm_2_link" pos="0 -0.21038 -0.006375" quat="1 -1 0 0">
            <inertial pos="-4.4e-05 -0.006641 -0.117892" quat="0.706144 0.0213722 -0.0209128 0.707437"
              mass="1.1636" diaginertia="0.0111633 0.010932 0.00100671"/>
            <joint name="joint_3" class="large"/>
            <geom name="half_arm_2" type="capsule" size="0.042" fromto="0 0 0 0 0.006375 -0.21038"/>
            <body name="forearm_link" pos="0 0.006375 -0.21038" quat="1 1 0 0">
              <inertial pos="-1.8e-05 -0.075478 -0.015006" quat="0.483678 0.515961 -0.515859 0.483455"
                mass="0.9302" diaginertia="0.00834839 0.008147 0.000598606"/>
              <joint name="joint_4" class="large" range="-2.57 2.57"/>
              <geom name="forearm" type="capsule" size="0.04" fromto="0 0 0 0 -0.20843 -0.006375"/>
              <body name="spherical_wrist_1_link" pos="0 -0.20843 -0.006375" quat="1 -1 0 0">
                <inertial pos="1e-06 -0.009432 -0.063883" quat="0.703558 0.0707492 -0.0707492 0.703558"
                  mass="0.6781" diaginertia="0.00165901 0.001596 0.000346988"/>
                <joint name="joint_5" class="small"/>
                <geom name="wrist_1" type="capsule" size="0.035" fromto="0 0 0 0 0.00017505 -0.10593"/>
                <body name="spherical_wrist_2_link" pos="0 0.00017505 -0.10593" quat="1 1 0 0">
                  <inertial pos="1e-06 -0.045483 -0.00965" quat="0.44426 0.550121 -0.550121 0.44426"
                    mass="0.6781" diaginertia="0.00170087 0.001641 0.00035013"/>
                  <joint name="joint_6" class="small" range="-2.09 2.09"/>
                  <geom name="wrist_2" type="capsule" size="0.035" fromto="0 0 0 0 -0.10593 -0.00017505"/>
                  <body name="bracelet_link" pos="0 -0.10593 -0.00017505" quat="1 -1 0 0">
                    <inertial pos="0.000281 0.011402 -0.029798" quat="0.394358 0.596779 -0.577293 0.393789"
                      mass="0.5" diaginertia="0.000657336 0.000587019 0.000320645"/>
                    <joint name="joint_7" class="small"/>
                    <geom name="bracelet" type="cylinder" size="0.035 0.03" pos="0 0 -0.03"/>
                    <!-- 2F-85 gripper: tool z axis points away from the arm. -->
                    <body name="gripper" pos="0 0 -0.061525" quat="0 1 0 0" childclass="gripper">
                      <inertial pos="0 0 0.0355" mass="0.777" diaginertia="0.00026 0.000225 0.000153"/>
                      <geom name="gripper_base" type="cylinder" size="0.04 0.045" pos="0 0 0.045"/>
                      <body name="finger_left" pos="0 0.03 0.12">
                        <inertial pos="0 0 0" mass="0.06" diaginertia="2e-5 2e-5 5e-6"/>
                        <geom name="finger_left" type="box" size="0.011 0.006 0.03"/>
                      </body>
                      <body name="finger_right" pos="0 -0.03 0.12">
                        <inertial pos="0 0 0" mass="0.06" diaginertia="2e-5 2e-5 5e-6"/>
                        <geom name="finger_right" type="box" size="0.011 0.006 0.03"/>
                      </body>
                      <site name="grip" pos="0 0 0.13" size="0.01" group="4"/>
                      <!-- Held load: a point-like mass between the fingers. Its mass is set by
                           husls_lib.robot (SL mass above the bare system mass). -->
                      <body name="load" pos="0 0 0.13">
                        <geom name="load" type="sphere" size="0.035" rgba="0.9 0.5 0.1 0.6"/>
                      </body>
                    </body>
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
    <position name="joint_1" joint="joint_1" class="large"/>
    <position name="joint_2" joint="joint_2" class="large"/>
    <position name="joint_3" joint="joint_3" class="large"/>
    <position name="joint_4" joint="joint_4" class="large"/>
    <position name="joint_5" joint="joint_5" class="small"/>
    <position name="joint_6" joint="joint_6" class="small"/>
    <position name="joint_7" joint="joint_7" class="small"/>
  </actuator>
</mujoco>
