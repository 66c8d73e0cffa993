<mujoco model="smi_patch_bench_left">
  <!-- Bench: one left skin patch on its support, on a fixed mount, no robot. The mount is
       oriented like the robot's left shoulder (patch x = backward, y = up), so
       gravity appears on the same cell axes as on the robot. -->
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.001" integrator="discrete"/>

  <include file="patch_defaults.xml"/>

  <visual>
    <headlight diffuse="0.6 0.6 0.6" ambient="0.3 0.3 0.3" specular="0 0 0"/>
    <global azimuth="90" elevation="-15"/>
  </visual>
  <statistic center="0 0 1.0" extent="0.5"/>

  <worldbody>
    <light pos="0 0 2.5" dir="0 0 -1" directional="true"/>
    <geom name="floor" size="1 1 0.05" type="plane" rgba="0.25 0.3 0.35 1" contype="1" conaffinity="1"/>
    <geom name="stand" type="box" size="0.1 0.05 0.5" pos="0 -0.05 0.5" contype="0" conaffinity="0" rgba="0.5 0.5 0.52 1"/>
    <body name="left_patch_mount" pos="0 0 1.0" xyaxes="-1 0 0 0 0 1">
      <include file="patch_left.xml"/>
    </body>
  </worldbody>

  <sensor>
    <accelerometer name="left_patch_accel" site="left_patch"/>
    <gyro name="left_patch_gyro" site="left_patch"/>
    <frameangacc name="left_patch_angacc" objtype="site" objname="left_patch"/>
  </sensor>
</mujoco>
