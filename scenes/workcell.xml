<!-- The HAIR workcell: floor, table, lights and the arm's mount. The arm (robots/ur5), the goal objects
     (scenes/layouts/*.json) and the worker are attached in code by hair.sim.scene. World frame: origin
     on the floor where the worker stands, x towards the table and the arm, z up. -->
<mujoco model="hair_workcell">
  <compiler angle="radian"/>
  <option timestep="0.001" integrator="implicitfast"/>

  <statistic center="0.5 0 1.0" extent="1.5"/>

  <visual>
    <headlight diffuse="0.25 0.25 0.25" ambient="0.25 0.25 0.25" specular="0 0 0"/>
    <global azimuth="150" elevation="-25" offwidth="1280" offheight="720"/>
    <quality shadowsize="2048"/>
  </visual>

  <asset>
    <texture type="2d" name="floor" builtin="checker" mark="edge" rgb1="0.25 0.27 0.3" rgb2="0.2 0.22 0.25"
      markrgb="0.5 0.5 0.5" width="300" height="300"/>
    <material name="floor" texture="floor" texuniform="true" texrepeat="4 4" reflectance="0.1"/>
    <material name="table_top" rgba="0.62 0.48 0.33 1"/>
    <material name="table_leg" rgba="0.3 0.3 0.32 1"/>
  </asset>

  <worldbody>
    <light name="key" pos="0.6 -1.0 2.6" dir="0 0.35 -1" directional="true" castshadow="true" diffuse="0.55 0.55 0.55"/>
    <light name="fill" pos="-1.0 1.0 2.5" dir="0.4 -0.4 -1" directional="true" castshadow="false" diffuse="0.3 0.3 0.3"/>
    <geom name="floor" type="plane" size="0 0 0.05" material="floor"/>
    <body name="table" pos="0.65 0 0">
      <geom name="table_top" type="box" size="0.45 0.7 0.02" pos="0 0 0.73" material="table_top"/>
      <geom name="table_leg_1" type="box" size="0.03 0.03 0.355" pos="0.4 0.65 0.355" material="table_leg"/>
      <geom name="table_leg_2" type="box" size="0.03 0.03 0.355" pos="0.4 -0.65 0.355" material="table_leg"/>
      <geom name="table_leg_3" type="box" size="0.03 0.03 0.355" pos="-0.4 0.65 0.355" material="table_leg"/>
      <geom name="table_leg_4" type="box" size="0.03 0.03 0.355" pos="-0.4 -0.65 0.355" material="table_leg"/>
    </body>
    <!-- The arm stands on the far half of the table, turned so that at home it keeps to the worker's left,
         out of the way of the goals. -->
    <site name="arm_mount" pos="0.85 0 0.75" euler="0 0 1.5707963267948966" group="4"/>
    <camera name="overview" pos="1.0 -1.6 1.9" xyaxes="0.936 0.351 0 -0.177 0.473 0.863" fovy="45"/>
  </worldbody>
</mujoco>
