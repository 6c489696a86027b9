<!-- A two-link arm whose motors are far stronger than its links need (ours, for babbling tests):
     links of ~0.005 kg m^2 at their joints (0.3 kg, 0.2 m, plus 0.001 kg m^2 of armature),
     damping 0.05 N m s/rad, hinge ranges +-2 rad, motors geared 30:1 with ctrlrange +-0.5, i.e.
     +-15 N m at the joint, where about 0.15 N m already drives a link to the 3 rad/s limit within
     a period: the usable range is a hundredth of the bound, and every sample of a uniform draw
     over the bounds is cut by the safety controller (k_velocity 1 N m s/rad). 1 ms, Euler. -->
<mujoco model="strong_motor_two_link">
  <compiler angle="radian"/>
  <option timestep="0.001" integrator="Euler" gravity="0 0 -9.81">
    <flag contact="disable"/>
  </option>
  <default>
    <geom contype="0" conaffinity="0"/>
    <joint type="hinge" axis="0 1 0" limited="true" range="-2 2" damping="0.05" armature="0.001"/>
    <motor ctrllimited="true" ctrlrange="-0.5 0.5" gear="30"/>
  </default>
  <worldbody>
    <body name="base" pos="0 0 1">
      <body name="link1">
        <joint name="j1"/>
        <inertial pos="0.1 0 0" mass="0.3" diaginertia="0.0002 0.001 0.001"/>
        <geom type="capsule" fromto="0 0 0 0.2 0 0" size="0.015"/>
        <body name="link2" pos="0.2 0 0">
          <joint name="j2"/>
          <inertial pos="0.1 0 0" mass="0.3" diaginertia="0.0002 0.001 0.001"/>
          <geom type="capsule" fromto="0 0 0 0.2 0 0" size="0.015"/>
          <body name="payload" pos="0.2 0 0">
            <inertial pos="0 0 0" mass="0" diaginertia="0 0 0"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="m1" joint="j1"/>
    <motor name="m2" joint="j2"/>
  </actuator>
  <custom>
    <numeric name="safety:j1" data="1"/>
    <numeric name="safety:j2" data="1"/>
  </custom>
</mujoco>
