<!--
  CRS A255, first three joints (waist, shoulder, elbow); the wrist joints are fixed.
  One file, two readers: the plant loads it in MuJoCo, each agent with pinocchio.buildModelFromMJCF.
  Frames: the model's world is the robot's base frame, z up, x forward; at q = 0 the arm points
  straight up. Lengths [m] are CRS's public figures; masses (17 kg in all), inertias, damping D
  [N m s/rad] and armature [kg m^2] are estimates: see coop/models/PARAMETERS.md.
-->
<mujoco model="a255">
  <compiler angle="radian" autolimits="true"/>
  <worldbody>
    <body name="base">
      <inertial pos="0 0 0.075" mass="7.0" diaginertia="0.0270 0.0270 0.0219"/>
      <geom name="base_geom" type="cylinder" size="0.075 0.075" pos="0 0 0.075" rgba="0.25 0.25 0.28 1" contype="0" conaffinity="0"/>
      <body name="waist">
        <joint name="waist" type="hinge" axis="0 0 1" range="-3.0543 3.0543" damping="2.0" armature="0.06"/>
        <inertial pos="0 0 0.20" mass="3.5" diaginertia="0.0072 0.0072 0.0086"/>
        <geom name="waist_geom" type="cylinder" size="0.07 0.05" pos="0 0 0.20" rgba="0.9 0.75 0.3 1" contype="0" conaffinity="0"/>
        <body name="upper_arm" pos="0 0 0.254">
          <joint name="shoulder" type="hinge" axis="0 1 0" range="-1.9199 1.9199" damping="2.0" armature="0.06"/>
          <inertial pos="0 0 0.127" mass="3.0" diaginertia="0.0173 0.0173 0.0024"/>
          <geom name="upper_arm_geom" type="capsule" size="0.04 0.127" pos="0 0 0.127" rgba="0.9 0.75 0.3 1" contype="0" conaffinity="0"/>
          <body name="forearm" pos="0 0 0.254">
            <joint name="elbow" type="hinge" axis="0 1 0" range="-2.2689 2.2689" damping="1.2" armature="0.04"/>
            <inertial pos="0 0 0.14" mass="3.0" diaginertia="0.0242 0.0242 0.00184"/>
            <geom name="forearm_geom" type="capsule" size="0.035 0.1525" pos="0 0 0.1525" rgba="0.9 0.75 0.3 1" contype="0" conaffinity="0"/>
            <!-- flange: forearm (0.254) + wrist-to-flange (0.051); the tool is welded to it -->
            <body name="tool" pos="0 0 0.305">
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
    <motor name="waist" joint="waist" gear="1" ctrlrange="-80 80"/>
    <motor name="shoulder" joint="shoulder" gear="1" ctrlrange="-80 80"/>
    <motor name="elbow" joint="elbow" gear="1" ctrlrange="-40 40"/>
  </actuator>
  <sensor>
    <force name="ft_force" site="ft_sensor"/>
    <torque name="ft_torque" site="ft_sensor"/>
  </sensor>
</mujoco>
