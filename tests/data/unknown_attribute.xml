<mujoco model="unknown_attribute">
  <worldbody>
    <body name="link1">
      <joint name="j1" type="hinge" axis="0 1 0" stiffnes="3"/>
      <geom type="capsule" fromto="0 0 0 0.3 0 0" size="0.03"/>
    </body>
  </worldbody>
  <actuator>
    <motor joint="j1" ctrllimited="true" ctrlrange="-1 1"/>
  </actuator>
</mujoco>
