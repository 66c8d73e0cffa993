<mujoco>
  <!-- Default classes of the task scenes (scene_coffee.xml, scene_box.xml, scene_cart.xml). -->
  <default>
    <default class="task">
      <!-- Task objects collide with bit 1 (floor, wheels, casters, gripper fingers), not with
           the operator hand (contype 4, conaffinity 0) nor the skin patches (conaffinity 4).
           Friction 0.5: wood and painted surfaces (MuJoCo combines two geoms' friction by
           the larger, unless one has the higher priority). -->
      <geom contype="1" conaffinity="1" condim="3" group="0" friction="0.5 0.005 0.0001"/>
      <!-- Objects a gripper holds: priority 1 makes their friction, condim and stiffer
           contact (solref 4 ms, solimp 0.99-0.999) apply against the fingers, so a held
           object creeps out of the grip at ~0.1 mm/s instead of ~6 mm/s at MuJoCo's defaults
           (soft contacts let a load slide slowly). -->
      <default class="grasped">
        <geom priority="1" condim="4" solref="0.004 1" solimp="0.99 0.999 0.001"/>
      </default>
      <!-- Looks only: no contacts, no mass. -->
      <default class="task_decor">
        <geom contype="0" conaffinity="0" group="2" density="0"/>
      </default>
    </default>
  </default>
</mujoco>
