<!-- A light 7-joint arm with little damping (ours, for babbling tests): links of 0.6 down to
     0.1 kg, joint inertias (with 0.002-0.005 kg m^2 of armature) of about 0.004-0.05 kg m^2,
     damping 0.01-0.02 N m s/rad (time constants of seconds, far longer than the 0.5 s period),
     ranges of +-1.2 to +-1.6 rad, motors of +-2 / 2 / 1 / 1 / 0.5 / 0.5 / 0.5 N m. Nearly every
     constant action held for a period takes some joint out of its range, so a babbling that
     redraws or falls back on all joints together ends on the zero action for every joint.
     Safety controller k_velocity 1 N m s/rad (k dt / I below 0.3). 1 ms, Euler. -->
<mujoco model="light_seven_joint">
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
        <joint name="yaw" axis="0 0 1" range="-1.6 1.6" damping="0.02" armature="0.005"/>
        <inertial pos="0 0 -0.03" mass="0.6" diaginertia="0.002 0.002 0.001"/>
        <geom type="cylinder" size="0.04 0.03"/>
        <body name="l2" pos="0.03 0 0">
          <joint name="pitch" axis="0 1 0" range="-1.2 1.4" damping="0.02" armature="0.005"/>
          <inertial pos="0.1 0 0" mass="0.5" diaginertia="0.0005 0.003 0.003"/>
          <geom type="capsule" fromto="0 0 0 0.2 0 0" size="0.025"/>
          <body name="l3" pos="0.2 0 0">
            <joint name="upper_roll" axis="1 0 0" range="-1.6 1.6" damping="0.015" armature="0.003"/>
            <inertial pos="0.06 0 0" mass="0.4" diaginertia="0.0004 0.0015 0.0015"/>
            <geom type="capsule" fromto="0 0 0 0.12 0 0" size="0.02"/>
            <body name="l4" pos="0.12 0 0">
              <joint name="elbow" axis="0 1 0" range="-1.5 1.2" damping="0.015" armature="0.003"/>
              <inertial pos="0.08 0 0" mass="0.3" diaginertia="0.0003 0.001 0.001"/>
              <geom type="capsule" fromto="0 0 0 0.16 0 0" size="0.02"/>
              <body name="l5" pos="0.16 0 0">
                <joint name="forearm_roll" axis="1 0 0" range="-1.6 1.6" damping="0.01" armature="0.002"/>
                <inertial pos="0.04 0 0" mass="0.2" diaginertia="0.0002 0.0005 0.0005"/>
                <geom type="capsule" fromto="0 0 0 0.08 0 0" size="0.015"/>
                <body name="l6" pos="0.08 0 0">
                  <joint name="wrist_pitch" axis="0 1 0" range="-1.4 1.4" damping="0.01" armature="0.002"/>
                  <inertial pos="0.02 0 0" mass="0.15" diaginertia="0.0001 0.0002 0.0002"/>
                  <geom type="sphere" size="0.02"/>
                  <body name="l7" pos="0.04 0 0">
                    <joint name="wrist_roll" axis="1 0 0" range="-1.6 1.6" damping="0.01" armature="0.002"/>
                    <inertial pos="0.03 0 0" mass="0.1" diaginertia="0.0001 0.0002 0.0002"/>
                    <geom type="box" size="0.03 0.02 0.015" pos="0.03 0 0"/>
                    <body name="payload" pos="0.07 0 0">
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
    <motor name="m1" joint="yaw" ctrlrange="-2 2"/>
    <motor name="m2" joint="pitch" ctrlrange="-2 2"/>
    <motor name="m3" joint="upper_roll" ctrlrange="-1 1"/>
    <motor name="m4" joint="elbow" ctrlrange="-1 1"/>
    <motor name="m5" joint="forearm_roll" ctrlrange="-0.5 0.5"/>
    <motor name="m6" joint="wrist_pitch" ctrlrange="-0.5 0.5"/>
    <motor name="m7" joint="wrist_roll" ctrlrange="-0.5 0.5"/>
  </actuator>
  <custom>
    <numeric name="safety:yaw" data="1"/>
    <numeric name="safety:pitch" data="1"/>
    <numeric name="safety:upper_roll" data="1"/>
    <numeric name="safety:elbow" data="1"/>
    <numeric name="safety:forearm_roll" data="1"/>
    <numeric name="safety:wrist_pitch" data="1"/>
    <numeric name="safety:wrist_roll" data="1"/>
  </custom>
</mujoco>
