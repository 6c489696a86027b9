<!-- A 7-joint arm (ours, for scale tests): a shoulder (yaw, pitch, roll), an elbow, a forearm
     roll and a wrist (pitch, roll), links of 3.0 / 2.5 / 2.0 / 1.5 / 1.0 / 0.6 / 0.4 kg, with
     armature and damping of a geared arm of that size (0.20 ... 0.02 kg m^2, 8 ... 0.3 N m s/rad),
     motors of +-10 / 10 / 6 / 6 / 3 / 3 / 2 N m, 1 ms timestep, Euler. Safety controller
     k_velocity per joint (k dt / I below 0.5). Counterbalanced by the environment. -->
<mujoco model="seven_joint">
  <compiler angle="radian"/>
  <option timestep="0.001" integrator="Euler" gravity="0 0 -9.81">
    <flag contact="disable"/>
  </option>
  <default>
    <geom contype="0" conaffinity="0"/>
    <joint type="hinge" limited="true"/>
    <motor ctrllimited="true"/>
  </default>
  <worldbody>
    <body name="base" pos="0 0 1">
      <body name="l1">
        <joint name="shoulder_yaw" axis="0 0 1" range="-2.5 2.5" damping="8" armature="0.2"/>
        <inertial pos="0 0 -0.05" mass="3.0" diaginertia="0.02 0.02 0.01"/>
        <geom type="cylinder" size="0.06 0.05"/>
        <body name="l2" pos="0.05 0 0">
          <joint name="shoulder_pitch" axis="0 1 0" range="-1.2 1.5" damping="8" armature="0.2"/>
          <inertial pos="0.12 0 0" mass="2.5" diaginertia="0.005 0.02 0.02"/>
          <geom type="capsule" fromto="0 0 0 0.25 0 0" size="0.045"/>
          <body name="l3" pos="0.25 0 0">
            <joint name="upper_roll" axis="1 0 0" range="-3 3" damping="2" armature="0.08"/>
            <inertial pos="0.08 0 0" mass="2.0" diaginertia="0.003 0.01 0.01"/>
            <geom type="capsule" fromto="0 0 0 0.15 0 0" size="0.04"/>
            <body name="l4" pos="0.15 0 0">
              <joint name="elbow" axis="0 1 0" range="-2.2 0.2" damping="3" armature="0.08"/>
              <inertial pos="0.1 0 0" mass="1.5" diaginertia="0.002 0.006 0.006"/>
              <geom type="capsule" fromto="0 0 0 0.2 0 0" size="0.035"/>
              <body name="l5" pos="0.2 0 0">
                <joint name="forearm_roll" axis="1 0 0" range="-3 3" damping="0.5" armature="0.03"/>
                <inertial pos="0.05 0 0" mass="1.0" diaginertia="0.001 0.002 0.002"/>
                <geom type="capsule" fromto="0 0 0 0.1 0 0" size="0.03"/>
                <body name="l6" pos="0.1 0 0">
                  <joint name="wrist_pitch" axis="0 1 0" range="-1.8 1.8" damping="0.4" armature="0.025"/>
                  <inertial pos="0.03 0 0" mass="0.6" diaginertia="0.0005 0.0008 0.0008"/>
                  <geom type="sphere" size="0.03"/>
                  <body name="l7" pos="0.05 0 0">
                    <joint name="wrist_roll" axis="1 0 0" range="-3 3" damping="0.3" armature="0.02"/>
                    <inertial pos="0.04 0 0" mass="0.4" diaginertia="0.0003 0.0005 0.0005"/>
                    <geom type="box" size="0.04 0.03 0.02" pos="0.04 0 0"/>
                    <body name="payload" pos="0.1 0 0">
                      <inertial pos="0 0 0" mass="0" diaginertia="0 0 0"/>
                    </body>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="m1" joint="shoulder_yaw" ctrlrange="-10 10"/>
    <motor name="m2" joint="shoulder_pitch" ctrlrange="-10 10"/>
    <motor name="m3" joint="upper_roll" ctrlrange="-6 6"/>
    <motor name="m4" joint="elbow" ctrlrange="-6 6"/>
    <motor name="m5" joint="forearm_roll" ctrlrange="-3 3"/>
    <motor name="m6" joint="wrist_pitch" ctrlrange="-3 3"/>
    <motor name="m7" joint="wrist_roll" ctrlrange="-2 2"/>
  </actuator>
  <custom>
    <numeric name="safety:shoulder_yaw" data="10"/>
    <numeric name="safety:shoulder_pitch" data="10"/>
    <numeric name="safety:upper_roll" data="10"/>
    <numeric name="safety:elbow" data="10"/>
    <numeric name="safety:forearm_roll" data="5"/>
    <numeric name="safety:wrist_pitch" data="5"/>
    <numeric name="safety:wrist_roll" data="4"/>
  </custom>
</mujoco>
