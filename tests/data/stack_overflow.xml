<!-- Valid MJCF whose mjData stack (nstack) is big enough to compile and to step in free flight,
     but too small for the constraint solver once the boxes land (~0.12 s): MuJoCo then raises an
     error (mju_error "Stack overflow") inside mj_step. Used to check that such an error becomes a
     Rust error and the process lives. -->
<mujoco model="stack_overflow">
  <size nstack="500" njmax="500" nconmax="200"/>
  <worldbody>
    <geom type="plane" size="5 5 0.1"/>
    <body name="arm" pos="0 0 2">
      <joint name="j1" type="hinge" axis="0 1 0" damping="1"/>
      <geom type="capsule" fromto="0 0 0 0.3 0 0" size="0.03"/>
    </body>
    <body name="box" pos="0 0 0.5">
      <freejoint/>
      <geom type="box" size="0.2 0.2 0.2" mass="1"/>
    </body>
    <body name="box2" pos="0.5 0 0.5">
      <freejoint/>
      <geom type="box" size="0.2 0.2 0.2" mass="1"/>
    </body>
  </worldbody>
  <actuator>
    <motor joint="j1" ctrllimited="true" ctrlrange="-1 1"/>
  </actuator>
</mujoco>
