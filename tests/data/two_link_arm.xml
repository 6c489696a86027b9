<!-- A small planar arm for the tests: two motor-driven hinges in a vertical plane, one passive
     (unactuated) hinge that is therefore not a controlled joint, a payload body at the tip, RK4
     integrator and a 2 ms timestep - the arm environment must handle it with the same code as the PR2. -->
<mujoco model="two_link_arm">
  <compiler angle="radian"/>
  <option timestep="0.002" integrator="RK4"/>
  <default>
    <geom contype="0" conaffinity="0"/>
  </default>
  <worldbody>
    <body name="base" pos="0 0 1">
      <body name="link1">
        <joint name="shoulder" type="hinge" axis="0 1 0" limited="true" range="-1.5 1.5" damping="1"/>
        <geom type="capsule" fromto="0 0 0 0.3 0 0" size="0.03" mass="2.0"/>
        <body name="link2" pos="0.3 0 0">
          <joint name="elbow" type="hinge" axis="0 1 0" limited="true" range="-2 2" damping="0.5"/>
          <geom type="capsule" fromto="0 0 0 0.25 0 0" size="0.025" mass="1.2"/>
          <body name="hand" pos="0.25 0 0">
            <joint name="passive_wrist" type="hinge" axis="0 1 0" limited="true" range="-0.5 0.5" damping="0.005"/>
            <geom type="sphere" size="0.03" mass="0.1"/>
            <body name="payload" pos="0.05 0 0">
              <inertial pos="0 0 0" mass="0" diaginertia="0 0 0"/>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="m_shoulder" joint="shoulder" ctrllimited="true" ctrlrange="-2 2"/>
    <motor name="m_elbow" joint="elbow" ctrllimited="true" ctrlrange="-1 1"/>
  </actuator>
</mujoco>
