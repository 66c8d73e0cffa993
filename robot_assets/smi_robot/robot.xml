<mujoco model="smi_robot">
  <!-- SMI dual-arm mobile manipulator: two 6-DOF arms (modular-actuator style) with 1-DOF
       two-finger grippers, a torso without DOF carrying the two shoulder skin patches, and a
       two-wheel differential-drive base with two passive ball casters.
       Frames: x forward, y left, z up. Angles in radians. -->
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.001" integrator="discrete"/>

  <include file="patch_defaults.xml"/>

  <default>
    <default class="smi">
      <joint damping="1" armature="0.01"/>
      <default class="visual">
        <geom contype="0" conaffinity="0" group="2" density="0"/>
      </default>
      <default class="collision">
        <geom contype="1" conaffinity="1" group="3" condim="3" density="0"/>
      </default>
      <!-- Modular actuators: big (shoulder, ~38 N m peak), medium (~20 N m), small wrist (~8 N m). -->
      <default class="arm_big">
        <joint damping="8" armature="0.06" frictionloss="0.2"/>
        <position kp="400" forcerange="-38 38"/>
      </default>
      <default class="arm_medium">
        <joint damping="6" armature="0.04" frictionloss="0.15"/>
        <position kp="300" forcerange="-20 20"/>
      </default>
      <default class="arm_small">
        <joint damping="1.5" armature="0.015" frictionloss="0.05"/>
        <position kp="80" forcerange="-8 8"/>
      </default>
      <default class="finger">
        <joint type="slide" range="0 0.04" damping="5" armature="0.01"/>
        <position kp="300" forcerange="-40 40" ctrlrange="0 0.04"/>
      </default>
      <default class="wheel">
        <joint damping="0.05" armature="0.01"/>
        <velocity kv="4" ctrlrange="-8 8" forcerange="-20 20"/>
      </default>
    </default>
  </default>

  <worldbody>
    <body name="base" pos="0 0 0.08" childclass="smi">
      <freejoint name="base_free"/>
      <inertial pos="0 0 0.03" mass="18" diaginertia="0.32 0.42 0.66"/>
      <geom name="chassis" class="visual" type="box" size="0.25 0.19 0.06" pos="0 0 0.04" rgba="0.25 0.27 0.3 1"/>
      <geom name="bumper" class="visual" type="box" size="0.255 0.195 0.01" pos="0 0 -0.015" rgba="0.1 0.1 0.1 1"/>

      <body name="left_wheel" pos="0 0.23 0">
        <inertial pos="0 0 0" mass="1.0" diaginertia="0.0018 0.0032 0.0018"/>
        <joint name="left_wheel_joint" axis="0 1 0" class="wheel"/>
        <geom name="left_wheel_tyre" class="collision" type="cylinder" size="0.08 0.02" zaxis="0 1 0" friction="1.2 0.005 0.0001"/>
        <geom class="visual" type="cylinder" size="0.05 0.021" zaxis="0 1 0" rgba="0.6 0.6 0.6 1"/>
      </body>
      <body name="right_wheel" pos="0 -0.23 0">
        <inertial pos="0 0 0" mass="1.0" diaginertia="0.0018 0.0032 0.0018"/>
        <joint name="right_wheel_joint" axis="0 1 0" class="wheel"/>
        <geom name="right_wheel_tyre" class="collision" type="cylinder" size="0.08 0.02" zaxis="0 1 0" friction="1.2 0.005 0.0001"/>
        <geom class="visual" type="cylinder" size="0.05 0.021" zaxis="0 1 0" rgba="0.6 0.6 0.6 1"/>
      </body>
      <!-- Passive casters as ball-transfer units: frictionless spheres (condim 1; priority 1 so
           their condim wins over the floor's, else MuJoCo takes the larger and they drag). -->
      <geom name="front_caster" class="collision" type="sphere" size="0.03" pos="0.2 0 -0.05" condim="1" priority="1" rgba="0.4 0.4 0.4 1"/>
      <geom name="rear_caster" class="collision" type="sphere" size="0.03" pos="-0.2 0 -0.05" condim="1" priority="1" rgba="0.4 0.4 0.4 1"/>

      <body name="torso" pos="0 0 0.1">
        <inertial pos="0 0 0.4" mass="8" diaginertia="0.45 0.44 0.08"/>
        <geom name="torso_shell" class="visual" type="box" size="0.1 0.15 0.4" pos="0 0 0.4" rgba="0.85 0.86 0.88 1"/>
        <geom name="shoulder_bar" class="visual" type="box" size="0.08 0.2 0.025" pos="0.08 0 0.765" rgba="0.3 0.3 0.32 1"/>
        <geom name="head" class="visual" type="box" size="0.06 0.08 0.06" pos="0 0 0.86" rgba="0.2 0.2 0.22 1"/>

        <!-- Shoulder skin patches: the mount frame is the patch frame at rest (z outward). -->
        <body name="right_patch_mount" pos="0 -0.15 0.58" xyaxes="1 0 0 0 0 1">
          <include file="patch_right.xml"/>
        </body>
        <body name="left_patch_mount" pos="0 0.15 0.58" xyaxes="-1 0 0 0 0 1">
          <include file="patch_left.xml"/>
        </body>

        <!-- Arms: mounted in front of the shoulders, J1 vertical. Zero pose = arm straight forward. -->
        <body name="right_arm_base" pos="0.15 -0.16 0.79">
          <body name="right_link1" gravcomp="1">
            <inertial pos="0 0 0.03" mass="0.55" diaginertia="0.0008 0.0008 0.0006"/>
            <joint name="right_joint1" axis="0 0 1" range="-2.8 2.8" class="arm_medium"/>
            <geom class="visual" type="cylinder" size="0.045 0.03" pos="0 0 0.03" rgba="0.8 0.15 0.1 1"/>
            <body name="right_link2" pos="0 0 0.07" gravcomp="1">
              <inertial pos="0.11 0 0" mass="1.05" diaginertia="0.001 0.009 0.009"/>
              <joint name="right_joint2" axis="0 1 0" range="-2.0 2.0" class="arm_big"/>
              <geom class="visual" type="cylinder" size="0.045 0.035" zaxis="0 1 0" rgba="0.8 0.15 0.1 1"/>
              <geom class="visual" type="capsule" size="0.025" fromto="0.04 0 0 0.25 0 0" rgba="0.75 0.75 0.78 1"/>
              <body name="right_link3" pos="0.25 0 0" gravcomp="1">
                <inertial pos="0.10 0 0" mass="0.75" diaginertia="0.0006 0.006 0.006"/>
                <joint name="right_joint3" axis="0 1 0" range="-2.6 2.6" class="arm_medium"/>
                <geom class="visual" type="cylinder" size="0.04 0.03" zaxis="0 1 0" rgba="0.8 0.15 0.1 1"/>
                <geom class="visual" type="capsule" size="0.022" fromto="0.035 0 0 0.23 0 0" rgba="0.75 0.75 0.78 1"/>
                <body name="right_link4" pos="0.23 0 0" gravcomp="1">
                  <inertial pos="0.03 0 0" mass="0.35" diaginertia="0.0003 0.0003 0.0003"/>
                  <joint name="right_joint4" axis="0 1 0" range="-2.0 2.0" class="arm_small"/>
                  <geom class="visual" type="cylinder" size="0.032 0.025" zaxis="0 1 0" rgba="0.8 0.15 0.1 1"/>
                  <body name="right_link5" pos="0.05 0 0" gravcomp="1">
                    <inertial pos="0.02 0 0" mass="0.35" diaginertia="0.0003 0.0003 0.0003"/>
                    <joint name="right_joint5" axis="0 0 1" range="-2.8 2.8" class="arm_small"/>
                    <geom class="visual" type="cylinder" size="0.032 0.025" rgba="0.8 0.15 0.1 1"/>
                    <body name="right_link6" pos="0.05 0 0" gravcomp="1">
                      <inertial pos="0.04 0 0" mass="0.45" diaginertia="0.0004 0.0005 0.0005"/>
                      <joint name="right_joint6" axis="1 0 0" range="-3.0 3.0" class="arm_small"/>
                      <geom class="visual" type="cylinder" size="0.032 0.02" zaxis="1 0 0" pos="0.01 0 0" rgba="0.8 0.15 0.1 1"/>
                      <geom class="visual" type="box" size="0.02 0.055 0.025" pos="0.05 0 0" rgba="0.2 0.2 0.22 1"/>
                      <site name="right_ee" pos="0.13 0 0" size="0.01" rgba="0 0.8 1 1" group="4"/>
                      <body name="right_finger_a" pos="0.1 0 0" gravcomp="1">
                        <inertial pos="0.02 0.005 0" mass="0.05" diaginertia="1e-5 1e-5 1e-5"/>
                        <joint name="right_gripper_joint" axis="0 1 0" class="finger"/>
                        <geom class="collision" type="box" size="0.035 0.005 0.015" pos="0.02 0.005 0" friction="1.0 0.005 0.0001" rgba="0.3 0.3 0.3 1"/>
                      </body>
                      <body name="right_finger_b" pos="0.1 0 0" gravcomp="1">
                        <inertial pos="0.02 -0.005 0" mass="0.05" diaginertia="1e-5 1e-5 1e-5"/>
                        <joint name="right_finger_b_joint" axis="0 -1 0" class="finger"/>
                        <geom class="collision" type="box" size="0.035 0.005 0.015" pos="0.02 -0.005 0" friction="1.0 0.005 0.0001" rgba="0.3 0.3 0.3 1"/>
                      </body>
                    </body>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
        <body name="left_arm_base" pos="0.15 0.16 0.79">
          <body name="left_link1" gravcomp="1">
            <inertial pos="0 0 0.03" mass="0.55" diaginertia="0.0008 0.0008 0.0006"/>
            <joint name="left_joint1" axis="0 0 1" range="-2.8 2.8" class="arm_medium"/>
            <geom class="visual" type="cylinder" size="0.045 0.03" pos="0 0 0.03" rgba="0.8 0.15 0.1 1"/>
            <body name="left_link2" pos="0 0 0.07" gravcomp="1">
              <inertial pos="0.11 0 0" mass="1.05" diaginertia="0.001 0.009 0.009"/>
              <joint name="left_joint2" axis="0 1 0" range="-2.0 2.0" class="arm_big"/>
              <geom class="visual" type="cylinder" size="0.045 0.035" zaxis="0 1 0" rgba="0.8 0.15 0.1 1"/>
              <geom class="visual" type="capsule" size="0.025" fromto="0.04 0 0 0.25 0 0" rgba="0.75 0.75 0.78 1"/>
              <body name="left_link3" pos="0.25 0 0" gravcomp="1">
                <inertial pos="0.10 0 0" mass="0.75" diaginertia="0.0006 0.006 0.006"/>
                <joint name="left_joint3" axis="0 1 0" range="-2.6 2.6" class="arm_medium"/>
                <geom class="visual" type="cylinder" size="0.04 0.03" zaxis="0 1 0" rgba="0.8 0.15 0.1 1"/>
                <geom class="visual" type="capsule" size="0.022" fromto="0.035 0 0 0.23 0 0" rgba="0.75 0.75 0.78 1"/>
                <body name="left_link4" pos="0.23 0 0" gravcomp="1">
                  <inertial pos="0.03 0 0" mass="0.35" diaginertia="0.0003 0.0003 0.0003"/>
                  <joint name="left_joint4" axis="0 1 0" range="-2.0 2.0" class="arm_small"/>
                  <geom class="visual" type="cylinder" size="0.032 0.025" zaxis="0 1 0" rgba="0.8 0.15 0.1 1"/>
                  <body name="left_link5" pos="0.05 0 0" gravcomp="1">
                    <inertial pos="0.02 0 0" mass="0.35" diaginertia="0.0003 0.0003 0.0003"/>
                    <joint name="left_joint5" axis="0 0 1" range="-2.8 2.8" class="arm_small"/>
                    <geom class="visual" type="cylinder" size="0.032 0.025" rgba="0.8 0.15 0.1 1"/>
                    <body name="left_link6" pos="0.05 0 0" gravcomp="1">
                      <inertial pos="0.04 0 0" mass="0.45" diaginertia="0.0004 0.0005 0.0005"/>
                      <joint name="left_joint6" axis="1 0 0" range="-3.0 3.0" class="arm_small"/>
                      <geom class="visual" type="cylinder" size="0.032 0.02" zaxis="1 0 0" pos="0.01 0 0" rgba="0.8 0.15 0.1 1"/>
                      <geom class="visual" type="box" size="0.02 0.055 0.025" pos="0.05 0 0" rgba="0.2 0.2 0.22 1"/>
                      <site name="left_ee" pos="0.13 0 0" size="0.01" rgba="0 0.8 1 1" group="4"/>
                      <body name="left_finger_a" pos="0.1 0 0" gravcomp="1">
                        <inertial pos="0.02 0.005 0" mass="0.05" diaginertia="1e-5 1e-5 1e-5"/>
                        <joint name="left_gripper_joint" axis="0 1 0" class="finger"/>
                        <geom class="collision" type="box" size="0.035 0.005 0.015" pos="0.02 0.005 0" friction="1.0 0.005 0.0001" rgba="0.3 0.3 0.3 1"/>
                      </body>
                      <body name="left_finger_b" pos="0.1 0 0" gravcomp="1">
                        <inertial pos="0.02 -0.005 0" mass="0.05" diaginertia="1e-5 1e-5 1e-5"/>
                        <joint name="left_finger_b_joint" axis="0 -1 0" class="finger"/>
                        <geom class="collision" type="box" size="0.035 0.005 0.015" pos="0.02 -0.005 0" friction="1.0 0.005 0.0001" rgba="0.3 0.3 0.3 1"/>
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

  <equality>
    <joint name="right_finger_coupling" joint1="right_finger_b_joint" joint2="right_gripper_joint" polycoef="0 1 0 0 0" solref="0.005 1"/>
    <joint name="left_finger_coupling" joint1="left_finger_b_joint" joint2="left_gripper_joint" polycoef="0 1 0 0 0" solref="0.005 1"/>
  </equality>

  <contact>
    <exclude body1="right_finger_a" body2="right_finger_b"/>
    <exclude body1="left_finger_a" body2="left_finger_b"/>
  </contact>

  <actuator>
    <position name="left_act1" joint="left_joint1" class="arm_medium" ctrlrange="-2.8 2.8"/>
    <position name="left_act2" joint="left_joint2" class="arm_big" ctrlrange="-2.0 2.0"/>
    <position name="left_act3" joint="left_joint3" class="arm_medium" ctrlrange="-2.6 2.6"/>
    <position name="left_act4" joint="left_joint4" class="arm_small" ctrlrange="-2.0 2.0"/>
    <position name="left_act5" joint="left_joint5" class="arm_small" ctrlrange="-2.8 2.8"/>
    <position name="left_act6" joint="left_joint6" class="arm_small" ctrlrange="-3.0 3.0"/>
    <position name="left_gripper" joint="left_gripper_joint" class="finger"/>
    <position name="right_act1" joint="right_joint1" class="arm_medium" ctrlrange="-2.8 2.8"/>
    <position name="right_act2" joint="right_joint2" class="arm_big" ctrlrange="-2.0 2.0"/>
    <position name="right_act3" joint="right_joint3" class="arm_medium" ctrlrange="-2.6 2.6"/>
    <position name="right_act4" joint="right_joint4" class="arm_small" ctrlrange="-2.0 2.0"/>
    <position name="right_act5" joint="right_joint5" class="arm_small" ctrlrange="-2.8 2.8"/>
    <position name="right_act6" joint="right_joint6" class="arm_small" ctrlrange="-3.0 3.0"/>
    <position name="right_gripper" joint="right_gripper_joint" class="finger"/>
    <velocity name="left_wheel" joint="left_wheel_joint" class="wheel"/>
    <velocity name="right_wheel" joint="right_wheel_joint" class="wheel"/>
  </actuator>

  <keyframe>
    <!-- Arms forward, elbows bent, grippers half open; base settled on its wheels (z), patches at rest. -->
    <key name="home"
         qpos="0 0 0.079862 1 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0.9 -0.9 0.4 0 0 0.02 0.02 0 0.9 -0.9 0.4 0 0 0.02 0.02"
         ctrl="0 0.9 -0.9 0.4 0 0 0.02 0 0.9 -0.9 0.4 0 0 0.02 0 0"/>
  </keyframe>

  <sensor>
    <accelerometer name="left_patch_accel" site="left_patch"/>
    <gyro name="left_patch_gyro" site="left_patch"/>
    <frameangacc name="left_patch_angacc" objtype="site" objname="left_patch"/>
    <accelerometer name="right_patch_accel" site="right_patch"/>
    <gyro name="right_patch_gyro" site="right_patch"/>
    <frameangacc name="right_patch_angacc" objtype="site" objname="right_patch"/>
  </sensor>
</mujoco>
