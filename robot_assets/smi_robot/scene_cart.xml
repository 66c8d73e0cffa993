<mujoco model="smi_robot cart">
  <!-- Push cart (paper, section Demonstrations): pick the item from the side table, place it
       on the cart, grasp the cart's two handle grips with both grippers and push the cart
       past the goal line. World frame = the robot's base frame at home: x forward, y left,
       z up, floor at z 0. The robot's home keyframe covers the robot only; MuJoCo fills the
       rest with qpos0, the objects as placed here (smi_console.sim.scene writes the key
       out in full). -->
  <include file="scene.xml"/>
  <include file="task_defaults.xml"/>

  <default>
    <!-- Cart wheels (bit 1 like the task objects): rolling resistance as bearing friction,
         0.016 N m on r = 0.04 m is 0.4 N a wheel, 1.6 N for the 8 kg cart (rolling
         coefficient 0.02); the friction constraint is stiff so that a push below 1.6 N
         creeps < 0.3 mm/s. -->
    <default class="cart_wheel">
      <joint type="hinge" axis="0 1 0" frictionloss="0.016" damping="0.0001" armature="0.0001"
             solreffriction="0.002 1" solimpfriction="0.99 0.999 0.001"/>
      <geom type="sphere" size="0.04" mass="0.1" contype="1" conaffinity="1" condim="3"
            friction="1.0 0.005 0.0001" group="3" rgba="0.1 0.1 0.1 1"/>
    </default>
  </default>

  <worldbody>
    <!-- Side table to the right with the item; top at 0.65 m. -->
    <body name="side_table" pos="0.45 -0.45 0" childclass="task">
      <geom name="side_table_top" type="box" size="0.15 0.15 0.015" pos="0 0 0.635" rgba="0.62 0.47 0.33 1"/>
      <geom name="side_table_leg1" type="box" size="0.02 0.02 0.31" pos="0.11 0.11 0.31" rgba="0.3 0.3 0.3 1"/>
      <geom name="side_table_leg2" type="box" size="0.02 0.02 0.31" pos="0.11 -0.11 0.31" rgba="0.3 0.3 0.3 1"/>
      <geom name="side_table_leg3" type="box" size="0.02 0.02 0.31" pos="-0.11 0.11 0.31" rgba="0.3 0.3 0.3 1"/>
      <geom name="side_table_leg4" type="box" size="0.02 0.02 0.31" pos="-0.11 -0.11 0.31" rgba="0.3 0.3 0.3 1"/>
    </body>

    <!-- Item: 0.05 x 0.05 x 0.08 m, 0.2 kg (a small packet). -->
    <body name="item" pos="0.45 -0.40 0.69" childclass="task">
      <freejoint name="item_free"/>
      <geom name="item_body" class="grasped" type="box" size="0.025 0.025 0.04" mass="0.2"
            friction="0.8 0.005 0.0001" rgba="0.2 0.45 0.85 1"/>
      <site name="item_grasp" pos="0 0 0" size="0.005" rgba="1 0.8 0 1" group="4"/>
    </body>

    <!-- Goal line 1.20 m ahead of the cart's front edge (visual only). -->
    <site name="goal_line" pos="2.2 0 0" size="0.01" rgba="1 0.85 0 1" group="4"/>
    <geom name="goal_line_marker" class="task_decor" type="box" size="0.01 1.0 0.0005" pos="2.2 0 0.0005"
          group="0" rgba="1 0.85 0 0.8"/>

    <!-- Cart: 0.50 x 0.40 m bed with its top at 0.65 m on four wheels (r 0.04 m), 8.0 kg in
         all; two vertical handle grips (25 mm) at its rear edge, 0.32 m apart like the
         grippers, joined by a crossbar at 0.87 m. Origin: the footprint's centre on the floor. -->
    <body name="cart" pos="0.82 0 0" childclass="task">
      <freejoint name="cart_free"/>
      <inertial pos="-0.02 0 0.45" mass="7.6" diaginertia="0.33 0.39 0.26"/>
      <geom name="cart_bed" type="box" size="0.25 0.20 0.01" pos="0 0 0.64" density="0" rgba="0.55 0.57 0.6 1"/>
      <geom name="cart_grip_left" class="grasped" type="cylinder" size="0.0125" fromto="-0.23 0.16 0.65 -0.23 0.16 0.87" density="0" friction="0.8 0.005 0.0001" rgba="0.15 0.15 0.15 1"/>
      <geom name="cart_grip_right" class="grasped" type="cylinder" size="0.0125" fromto="-0.23 -0.16 0.65 -0.23 -0.16 0.87" density="0" friction="0.8 0.005 0.0001" rgba="0.15 0.15 0.15 1"/>
      <geom name="cart_crossbar" type="cylinder" size="0.0125" fromto="-0.23 -0.1725 0.87 -0.23 0.1725 0.87" density="0" rgba="0.15 0.15 0.15 1"/>
      <geom class="task_decor" type="box" size="0.015 0.015 0.29" pos="0.22 0.17 0.34" rgba="0.4 0.4 0.42 1"/>
      <geom class="task_decor" type="box" size="0.015 0.015 0.29" pos="0.22 -0.17 0.34" rgba="0.4 0.4 0.42 1"/>
      <geom class="task_decor" type="box" size="0.015 0.015 0.29" pos="-0.22 0.17 0.34" rgba="0.4 0.4 0.42 1"/>
      <geom class="task_decor" type="box" size="0.015 0.015 0.29" pos="-0.22 -0.17 0.34" rgba="0.4 0.4 0.42 1"/>
      <geom class="task_decor" type="box" size="0.24 0.19 0.005" pos="0 0 0.16" rgba="0.55 0.57 0.6 1"/>
      <site name="cart_handle_left" pos="-0.23 0.16 0.754" size="0.006" rgba="1 0.8 0 1" group="4"/>
      <site name="cart_handle_right" pos="-0.23 -0.16 0.754" size="0.006" rgba="1 0.8 0 1" group="4"/>
      <site name="cart_bed" pos="-0.08 0 0.65" size="0.006" rgba="1 0.8 0 1" group="4"/>
      <site name="cart_front" pos="0.25 0 0.65" size="0.006" rgba="1 0.8 0 1" group="4"/>
      <body name="cart_wheel_fl" pos="0.20 0.16 0.04">
        <joint name="cart_wheel_fl_joint" class="cart_wheel"/>
        <geom name="cart_wheel_fl_tyre" class="cart_wheel"/>
        <geom class="task_decor" type="cylinder" size="0.04 0.012" zaxis="0 1 0" rgba="0.1 0.1 0.1 1"/>
      </body>
      <body name="cart_wheel_fr" pos="0.20 -0.16 0.04">
        <joint name="cart_wheel_fr_joint" class="cart_wheel"/>
        <geom name="cart_wheel_fr_tyre" class="cart_wheel"/>
        <geom class="task_decor" type="cylinder" size="0.04 0.012" zaxis="0 1 0" rgba="0.1 0.1 0.1 1"/>
      </body>
      <body name="cart_wheel_rl" pos="-0.20 0.16 0.04">
        <joint name="cart_wheel_rl_joint" class="cart_wheel"/>
        <geom name="cart_wheel_rl_tyre" class="cart_wheel"/>
        <geom class="task_decor" type="cylinder" size="0.04 0.012" zaxis="0 1 0" rgba="0.1 0.1 0.1 1"/>
      </body>
      <body name="cart_wheel_rr" pos="-0.20 -0.16 0.04">
        <joint name="cart_wheel_rr_joint" class="cart_wheel"/>
        <geom name="cart_wheel_rr_tyre" class="cart_wheel"/>
        <geom class="task_decor" type="cylinder" size="0.04 0.012" zaxis="0 1 0" rgba="0.1 0.1 0.1 1"/>
      </body>
    </body>
  </worldbody>
</mujoco>
