<!-- Loads, but MuJoCo 2.2.2 warns ("XML contains a 'NaN'"): the NaN is in a colour, harmless to
     the physics. Used to check that load warnings are surfaced, not treated as failures. -->
<mujoco model="load_warning">
  <worldbody>
    <body name="link1">
      <joint name="j1" type="hinge" axis="0 1 0" limited="true" range="-1 1" damping="1"/>
      <geom type="capsule" fromto="0 0 0 0.3 0 0" size="0.03" rgba="nan 0.5 0.5 1"/>
    </body>
  </worldbody>
  <actuator>
    <motor joint="j1" ctrllimited="true" ctrlrange="-1 1"/>
  </actuator>
</mujoco>
