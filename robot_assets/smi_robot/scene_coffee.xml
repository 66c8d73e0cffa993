<mujoco model="smi_robot coffee">
  <!-- Make coffee (paper, section Demonstrations): pick the cup, place it at the centre of
       the coffee machine's spout, press the machine's small button.
       World frame = the robot's base frame at home: x forward, y left, z up, floor at z 0.
       The robot's home keyframe covers the robot only; MuJoCo fills the rest with qpos0,
       the objects as placed here (smi_console.sim.scene writes the key out in full). -->
  <include file="scene.xml"/>
  <include file="task_defaults.xml"/>

  <custom>
    <!-- Travel of button_joint from its rest stop (m) at which the button counts as pressed. -->
    <numeric name="button_press_travel" data="0.004"/>
    <!-- Horizontal distance (m) from the cup's centre to the spout site that counts as centred. -->
    <numeric name="spout_tolerance" data="0.01"/>
  </custom>

  <worldbody>
    <!-- Table: 0.60 x 0.90 m top at 0.62 m, near edge 0.42 m in front of the base. -->
    <body name="table" pos="0.72 0 0" childclass="task">
      <geom name="table_top" type="box" size="0.30 0.45 0.015" pos="0 0 0.605" rgba="0.62 0.47 0.33 1"/>
      <geom name="table_leg1" type="box" size="0.02 0.02 0.295" pos="0.26 0.41 0.295" rgba="0.3 0.3 0.3 1"/>
      <geom name="table_leg2" type="box" size="0.02 0.02 0.295" pos="0.26 -0.41 0.295" rgba="0.3 0.3 0.3 1"/>
      <geom name="table_leg3" type="box" size="0.02 0.02 0.295" pos="-0.26 0.41 0.295" rgba="0.3 0.3 0.3 1"/>
      <geom name="table_leg4" type="box" size="0.02 0.02 0.295" pos="-0.26 -0.41 0.295" rgba="0.3 0.3 0.3 1"/>
    </body>

    <!-- Coffee machine (fixed, on the table): drip tray in front, housing behind, the head
         with the spout above the tray, the button on top of the head (pressed down). -->
    <body name="coffee_machine" pos="0.66 0 0.62" childclass="task">
      <geom name="machine_tray" type="box" size="0.07 0.07 0.01" pos="-0.06 0 0.01" rgba="0.15 0.15 0.16 1"/>
      <geom name="machine_housing" type="box" size="0.06 0.09 0.17" pos="0.07 0 0.17" rgba="0.75 0.1 0.1 1"/>
      <geom name="machine_head" type="box" size="0.07 0.09 0.05" pos="-0.06 0 0.25" rgba="0.75 0.1 0.1 1"/>
      <geom name="machine_spout" type="cylinder" size="0.012 0.015" pos="-0.06 0 0.185" rgba="0.7 0.7 0.72 1"/>
      <geom class="task_decor" type="box" size="0.06 0.001 0.001" pos="-0.06 0 0.021" rgba="0.4 0.4 0.42 1"/>
      <geom class="task_decor" type="box" size="0.019 0.019 0.0015" pos="-0.09 0.05 0.3" rgba="0.1 0.1 0.1 1"/>
      <!-- Where the cup's centre has to go: on the tray, under the spout. -->
      <site name="spout" pos="-0.06 0 0.065" size="0.006" rgba="1 0.8 0 1" group="4"/>
      <!-- Push button: a 30 mm square cap on a sprung slide on top of the head (as on many
           capsule machines), pressed down; 6 mm travel. Spring 500 N/m preloaded 1 N
           against the rest stop (springref -2 mm): 3 N at the 4 mm "pressed" travel
           (button_press_travel), 4 N at the 6 mm end stop. -->
      <body name="button" pos="-0.09 0.05 0.30">
        <inertial pos="0 0 0" mass="0.005" diaginertia="2e-7 2e-7 2e-7"/>
        <joint name="button_joint" type="slide" axis="0 0 -1" range="0 0.006" stiffness="500"
               springref="-0.002" damping="4" armature="0.01" solreflimit="0.005 1"
               solimplimit="0.95 0.99 0.001"/>
        <geom name="button_cap" type="box" size="0.015 0.015 0.006" pos="0 0 0.002"
              friction="0.8 0.005 0.0001" rgba="0.1 0.8 0.2 1"/>
        <site name="button_top" pos="0 0 0.008" size="0.004" rgba="1 0.8 0 1" group="4"/>
      </body>
    </body>

    <!-- Cup: 65 mm diameter, 90 mm tall, 0.12 kg, on the table right of the machine. -->
    <body name="cup" pos="0.60 -0.24 0.665" childclass="task">
      <freejoint name="cup_free"/>
      <geom name="cup_body" class="grasped" type="cylinder" size="0.0325 0.045" mass="0.12"
            friction="0.6 0.005 0.0001" rgba="0.95 0.95 0.92 1"/>
      <geom class="task_decor" type="cylinder" size="0.028 0.0005" pos="0 0 0.045" rgba="0.25 0.15 0.08 1"/>
      <site name="cup_grasp" pos="0 0 0" size="0.005" rgba="1 0.8 0 1" group="4"/>
    </body>
  </worldbody>

  <contact>
    <exclude body1="coffee_machine" body2="button"/>
  </contact>
</mujoco>
