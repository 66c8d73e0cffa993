<mujoco>
  <!-- Default classes of the skin patch include (patch_left.xml / patch_right.xml).
       Collision bits: pads and plate have contype 0 and conaffinity 4, so they collide only
       with geoms whose contype has bit 4 (the operator hand, smi_console.sim.names).
       Contacts are soft (solref 10 ms, solimp from 0.7) like the silicone cover of a skin
       cell pressed by a hand: ~0.5 mm indentation under a 12 N palm press. -->
  <default>
    <default class="support">
      <!-- Elastomer (soft foam) values; smi_console.sim.supports rewrites them per support. -->
      <joint stiffness="0" damping="0" armature="0.0005" limited="false"/>
    </default>
    <default class="skin_plate">
      <geom contype="0" conaffinity="4" condim="3" friction="1.0 0.005 0.0001" group="2"
            solref="0.01 1" solimp="0.7 0.95 0.002" rgba="0.1 0.35 0.2 1" mass="0"/>
    </default>
    <default class="skin_pad">
      <geom contype="0" conaffinity="4" condim="3" friction="1.0 0.005 0.0001" group="2"
            solref="0.01 1" solimp="0.7 0.95 0.002" rgba="0.85 0.85 0.8 1" mass="0"/>
    </default>
    <default class="skin_cell">
      <site group="4" rgba="0.9 0.9 0.9 0.25"/>
    </default>
  </default>
</mujoco>
