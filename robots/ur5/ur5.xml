<!-- UR5 (CB-series) made by tools/make_ur5_mjcf.py from example-robot-data's
     ur_description/urdf/ur5_robot.urdf. Do not edit by hand; re-run the tool. -->
<mujoco model="ur5">
  <compiler angle="radian" meshdir="assets"/>

  <default>
    <default class="visual">
      <geom type="mesh" contype="0" conaffinity="0" group="2" rgba="0.72 0.74 0.77 1"/>
    </default>
    <default class="collision">
      <geom group="3" rgba="0.8 0.3 0.3 0.4"/>
    </default>
  </default>

  <asset>
    <mesh name="base" content_type="model/stl" file="base.stl"/>
    <mesh name="shoulder" content_type="model/stl" file="shoulder.stl"/>
    <mesh name="upperarm" content_type="model/stl" file="upperarm.stl"/>
    <mesh name="forearm" content_type="model/stl" file="forearm.stl"/>
    <mesh name="wrist1" content_type="model/stl" file="wrist1.stl"/>
    <mesh name="wrist2" content_type="model/stl" file="wrist2.stl"/>
    <mesh name="wrist3" content_type="model/stl" file="wrist3.stl"/>
  </asset>

  <worldbody>
    <body name="base_link" gravcomp="1">
      <inertial pos="0 0 0" quat="0.5 0.5 -0.5 0.5" mass="4" diaginertia="0.0072 0.00443333 0.00443333"/>
      <geom name="base_link_collision" class="collision" quat="1 0 0 0" type="mesh" mesh="base"/>
      <geom name="base_link_visual" class="visual" quat="1 0 0 0" mesh="base"/>
      <body name="shoulder_link" pos="0 0 0.089159" gravcomp="1">
        <inertial pos="0 0 0" mass="3.7" diaginertia="0.0102675 0.0102675 0.00666"/>
        <joint name="shoulder_pan_joint" range="-6.28319 6.28319" actuatorfrcrange="-150 150" armature="0.1" damping="2"/>
        <geom name="shoulder_link_collision" class="collision" type="mesh" mesh="shoulder"/>
        <geom name="shoulder_link_visual" class="visual" rgba="0.16 0.33 0.6 1" mesh="shoulder"/>
        <body name="upper_arm_link" pos="0 0.13585 0" quat="0.707107 0 0.707107 0" gravcomp="1">
          <inertial pos="0 0 0.28" mass="8.393" diaginertia="0.226891 0.226891 0.0151074"/>
          <joint name="shoulder_lift_joint" range="-6.28319 6.28319" actuatorfrcrange="-150 150" armature="0.1" damping="2" axis="0 1 0"/>
          <geom name="upper_arm_link_collision" class="collision" quat="1 0 0 0" type="mesh" mesh="upperarm"/>
          <geom name="upper_arm_link_visual" class="visual" quat="1 0 0 0" mesh="upperarm"/>
          <body name="forearm_link" pos="0 -0.1197 0.425" gravcomp="1">
            <inertial pos="0 0 0.25" mass="2.275" diaginertia="0.0494433 0.0494433 0.004095"/>
            <joint name="elbow_joint" range="-3.14159 3.14159" actuatorfrcrange="-150 150" armature="0.1" damping="2" axis="0 1 0"/>
            <geom name="forearm_link_collision" class="collision" quat="1 0 0 0" type="mesh" mesh="forearm"/>
            <geom name="forearm_link_visual" class="visual" quat="1 0 0 0" mesh="forearm"/>
            <body name="wrist_1_link" pos="0 0 0.39225" quat="0.707107 0 0.707107 0" gravcomp="1">
              <inertial pos="0 0 0" quat="0.5 0.5 -0.5 0.5" mass="1.219" diaginertia="0.21942 0.111173 0.111173"/>
              <joint name="wrist_1_joint" range="-6.28319 6.28319" actuatorfrcrange="-28 28" armature="0.1" damping="2" axis="0 1 0"/>
              <geom name="wrist_1_link_collision" class="collision" quat="1 0 0 0" type="mesh" mesh="wrist1"/>
              <geom name="wrist_1_link_visual" class="visual" quat="1 0 0 0" rgba="0.16 0.33 0.6 1" mesh="wrist1"/>
              <body name="wrist_2_link" pos="0 0.093 0" gravcomp="1">
                <inertial pos="0 0 0" quat="0.5 0.5 -0.5 0.5" mass="1.219" diaginertia="0.21942 0.111173 0.111173"/>
                <joint name="wrist_2_joint" range="-6.28319 6.28319" actuatorfrcrange="-28 28" armature="0.1" damping="2"/>
                <geom name="wrist_2_link_collision" class="collision" pos="3.38813e-21 1.38778e-17 -2.35922e-16" quat="1 0 0 0" type="mesh" mesh="wrist2"/>
                <geom name="wrist_2_link_visual" class="visual" pos="3.38813e-21 1.38778e-17 -2.35922e-16" quat="1 0 0 0" rgba="0.16 0.33 0.6 1" mesh="wrist2"/>
                <body name="wrist_3_link" pos="0 0 0.09465" gravcomp="1">
                  <inertial pos="0 0 0" quat="0.5 0.5 -0.5 0.5" mass="0.1879" diaginertia="0.033822 0.0171365 0.0171365"/>
                  <joint name="wrist_3_joint" range="-6.28319 6.28319" actuatorfrcrange="-28 28" armature="0.1" damping="2" axis="0 1 0"/>
                  <geom name="wrist_3_link_collision" class="collision" quat="1 0 0 0" type="mesh" mesh="wrist3"/>
                  <geom name="wrist_3_link_visual" class="visual" quat="1 0 0 0" mesh="wrist3"/>
                  <body name="ee_link" pos="0 0.0823 0" quat="0.707107 0 0 0.707107">
                    <inertial pos="0 0 0" mass="0" diaginertia="0 0 0"/>
                    <geom name="ee_link_collision" class="collision" size="0.005 0.005 0.005" pos="-0.01 0 0" type="box"/>
                  </body>
                  <body name="tool0" pos="0 0.0823 0" quat="0.707107 -0.707107 0 0">
                    <inertial pos="0 0 0" mass="0" diaginertia="0 0 0"/>
                    <site name="tool0" size="0.01" group="4" rgba="1 0.5 0 1"/>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
      <body name="base" quat="0 0 0 -1">
        <inertial pos="0 0 0" mass="0" diaginertia="0 0 0"/>
      </body>
    </body>
  </worldbody>

  <actuator>
    <general name="shoulder_pan_joint" joint="shoulder_pan_joint" ctrlrange="-6.28319 6.28319" ctrllimited="true" forcelimited="true" forcerange="-150 150" input="pos" biastype="affine" gainprm="3000" biasprm="0 -3000 -227.026"/>
    <general name="shoulder_lift_joint" joint="shoulder_lift_joint" ctrlrange="-6.28319 6.28319" ctrllimited="true" forcelimited="true" forcerange="-150 150" input="pos" biastype="affine" gainprm="3000" biasprm="0 -3000 -135.58"/>
    <general name="elbow_joint" joint="elbow_joint" ctrlrange="-3.14159 3.14159" ctrllimited="true" forcelimited="true" forcerange="-150 150" input="pos" biastype="affine" gainprm="2000" biasprm="0 -2000 -49.0948"/>
    <general name="wrist_1_joint" joint="wrist_1_joint" ctrlrange="-6.28319 6.28319" ctrllimited="true" forcelimited="true" forcerange="-28 28" input="pos" biastype="affine" gainprm="500" biasprm="0 -500 -22.9823"/>
    <general name="wrist_2_joint" joint="wrist_2_joint" ctrlrange="-6.28319 6.28319" ctrllimited="true" forcelimited="true" forcerange="-28 28" input="pos" biastype="affine" gainprm="500" biasprm="0 -500 -26.0352"/>
    <general name="wrist_3_joint" joint="wrist_3_joint" ctrlrange="-6.28319 6.28319" ctrllimited="true" forcelimited="true" forcerange="-28 28" input="pos" biastype="affine" gainprm="300" biasprm="0 -300 -11.8102"/>
  </actuator>

  <keyframe>
    <key name="home" qpos="0 -1.5708 1.5708 -1.5708 -1.5708 0" ctrl="0 -1.5708 1.5708 -1.5708 -1.5708 0"/>
  </keyframe>
</mujoco>
