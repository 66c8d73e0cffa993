<mujoco model="smi_robot box">
  <!-- Move box (paper, section Demonstrations): hold the box between both grippers and move
       it, the arms synchronised, onto the goal area beside it.
       World frame = the robot's base frame at home: x forward, y left, z up, floor at z 0.
       The robot's home keyframe covers the robot only; MuJoCo fills the rest with qpos0,
       the objects as placed here (smi_console.sim.scene writes the key out in full). -->
  <include file="scene.xml"/>
  <include file="task_defaults.xml"/>

  <worldbody>
    <!-- Table: 0.50 x 0.80 m top at 0.665 m (the box's centre then sits at the grippers'
         home height), near edge 0.47 m in front of the base. -->
    <body name="table" pos="0.72 0.10 0" childclass="task">
      <geom name="table_top" type="box" size="0.25 0.40 0.015" pos="0 0 0.65" rgba="0.62 0.47 0.33 1"/>
      <geom name="table_leg1" type="box" size="0.02 0.02 0.3175" pos="0.21 0.36 0.3175" rgba="0.3 0.3 0.3 1"/>
      <geom name="table_leg2" type="box" size="0.02 0.02 0.3175" pos="0.21 -0.36 0.3175" rgba="0.3 0.3 0.3 1"/>
      <geom name="table_leg3" type="box" size="0.02 0.02 0.3175" pos="-0.21 0.36 0.3175" rgba="0.3 0.3 0.3 1"/>
      <geom name="table_leg4" type="box" size="0.02 0.02 0.3175" pos="-0.21 -0.36 0.3175" rgba="0.3 0.3 0.3 1"/>
    </body>

    <!-- Goal area: where the box's centre has to go, 0.22 m left of and 0.10 m nearer than
         its start; the marker is the box's footprint on the table (visual only). -->
    <site name="box_goal" pos="0.62 0.22 0.755" size="0.008" rgba="0.1 0.8 0.2 1" group="4"/>
    <geom name="box_goal_marker" class="task_decor" type="box" size="0.12 0.10 0.0005"
          pos="0.62 0.22 0.6656" group="0" rgba="0.1 0.8 0.2 0.35"/>

    <!-- Box: 0.24 (x) x 0.20 (y) x 0.18 (z) m, 0.5 kg (cardboard with light contents),
         squeezed between the grippers by its y faces (sites box_left, box_right at their
         centres). Torsional friction 0.02 m: a finger pressed flat on a face grips over a
         patch of about 2 cm radius, which MuJoCo's point contacts would otherwise miss. -->
    <body name="box" pos="0.72 0 0.755" childclass="task">
      <freejoint name="box_free"/>
      <geom name="box_body" class="grasped" type="box" size="0.12 0.10 0.09" mass="0.5"
            friction="0.6 0.02 0.0001" rgba="0.76 0.6 0.42 1"/>
      <geom class="task_decor" type="box" size="0.121 0.02 0.0905" rgba="0.85 0.8 0.6 1"/>
      <site name="box_left" pos="0 0.10 0" size="0.006" rgba="1 0.8 0 1" group="4"/>
      <site name="box_right" pos="0 -0.10 0" size="0.006" rgba="1 0.8 0 1" group="4"/>
    </body>
  </worldbody>
</mujoco>
