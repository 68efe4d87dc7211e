<!--
  CRS A465, first three joints (waist, shoulder, elbow); the three wrist joints are fixed.
  One file, two readers: the plant loads it in MuJoCo, each agent with pinocchio.buildModelFromMJCF.
  Frames: the model's world is the robot's base frame, z up, x forward; at q = 0 the arm points
  straight up. Lengths [m] are CRS's public figures; masses, inertias, damping D [N m s/rad] and
  armature [kg m^2] are estimates: see coop/models/PARAMETERS.md for the table and the sources.
-->
<mujoco model="a465">
  <compiler angle="radian" autolimits="true"/>
  <worldbody>
    <body name="base">
      <inertial pos="0 0 0.09" mass="12.5" diaginertia="0.0700 0.0700 0.0506"/>
      <geom name="base_geom" type="cylinder" size="0.09 0.09" pos="0 0 0.09" rgba="0.25 0.25 0.28 1" contype="0" conaffinity="0"/>
      <body name="waist">
        <joint name="waist" type="hinge" axis="0 0 1" range="-3.0543 3.0543" damping="4.0" armature="0.17"/>
        <inertial pos="0 0 0.255" mass="7.0" diaginertia="0.0243 0.0243 0.0224"/>
        <geom name="waist_geom" type="cylinder" size="0.08 0.075" pos="0 0 0.255" rgba="0.85 0.85 0.88 1" contype="0" conaffinity="0"/>
        <body name="upper_arm" pos="0 0 0.330">
          <joint name="shoulder" type="hinge" axis="0 1 0" range="-1.5708 1.5708" damping="4.0" armature="0.17"/>
          <inertial pos="0 0 0.1525" mass="6.0" diaginertia="0.0503 0.0503 0.0075"/>
          <geom name="upper_arm_geom" type="capsule" size="0.05 0.1525" pos="0 0 0.1525" rgba="0.85 0.85 0.88 1" contype="0" conaffinity="0"/>
          <body name="forearm" pos="0 0 0.305">
            <joint name="elbow" type="hinge" axis="0 1 0" range="-1.9199 1.9199" damping="2.5" armature="0.10"/>
            <inertial pos="0 0 0.17" mass="4.0" diaginertia="0.0566 0.0566 0.0032"/>
            <geom name="forearm_geom" type="capsule" size="0.04 0.203" pos="0 0 0.203" rgba="0.85 0.85 0.88 1" contype="0" conaffinity="0"/>
            <!-- flange: wrist (0.330) + wrist-to-flange (0.076); the tool is welded to it -->
            <body name="tool" pos="0 0 0.406">
              <inertial pos="0 0 0.06" mass="0.5" diaginertia="0.000445 0.000445 0.000056"/>
              <site name="ft_sensor" pos="0 0 0" size="0.02"/>
              <geom name="tool_shaft" type="capsule" size="0.012 0.0425" pos="0 0 0.0425" rgba="0.2 0.2 0.2 1" contype="0" conaffinity="0"/>
              <geom name="fingertip" type="sphere" size="0.015" pos="0 0 0.100" rgba="0.1 0.1 0.1 1" contype="0" conaffinity="0"/>
              <site name="tip" pos="0 0 0.100" size="0.004"/>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="waist" joint="waist" gear="1" ctrlrange="-200 200"/>
    <motor name="shoulder" joint="shoulder" gear="1" ctrlrange="-200 200"/>
    <motor name="elbow" joint="elbow" gear="1" ctrlrange="-100 100"/>
  </actuator>
  <sensor>
    <force name="ft_force" site="ft_sensor"/>
    <torque name="ft_torque" site="ft_sensor"/>
  </sensor>
</mujoco>
