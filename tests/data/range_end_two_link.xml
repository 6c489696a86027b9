<!-- The light planar two-link arm of `light_two_link.xml` with its elbow range cut to [-1.1, 0],
     so that the elbow starts (at 0) at the upper end of its range, as the wrist flex of some
     public arms does (ours, for babbling tests). Otherwise the light arm: each link about
     0.005 kg m^2 at its joint, damping 0.05 N m s/rad, motors of +-0.5 N m, 1 ms, Euler, safety
     controller k_velocity 1 N m s/rad. -->
<mujoco model="range_end_two_link">
  <compiler angle="radian"/>
  <option timestep="0.001" integrator="Euler" gravity="0 0 -9.81">
    <flag contact="disable"/>
  </option>
  <default>
    <geom contype="0" conaffinity="0"/>
    <joint type="hinge" axis="0 1 0" limited="true" range="-2 2" damping="0.05" armature="0.001"/>
    <motor ctrllimited="true" ctrlrange="-0.5 0.5"/>
  </default>
  <worldbody>
    <body name="base" pos="0 0 1">
      <body name="link1">
        <joint name="j1"/>
        <inertial pos="0.1 0 0" mass="0.3" diaginertia="0.0002 0.001 0.001"/>
        <geom type="capsule" fromto="0 0 0 0.2 0 0" size="0.015"/>
        <body name="link2" pos="0.2 0 0">
          <joint name="j2" range="-1.1 0"/>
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
