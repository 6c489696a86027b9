<!-- A 7-joint torque-driven arm built from the published data of Flexiv's Rizon 4 (as carried by
     MuJoCo Menagerie's `flexiv_rizon4` model): its kinematic chain (body offsets, joint axes,
     joint ranges), link masses, centres of mass and inertias, the joints' armature (reflected
     rotor inertia: 3.17 / 3.17 / 1.38 / 1.38 / 0.13 / 0.13 / 0.13 kg m^2) and its torque limits
     (123 / 123 / 64 / 64 / 39 / 39 / 39 N m). The model publishes no joint damping, so there is
     none. Its position servos are replaced by torque motors at those limits (gear 1). The meshes
     are replaced by capsules along the links (no contacts); geoms carry no mass (each body's
     inertial is the published one). Gravity is cancelled by the environment, as on the PR2.
     MuJoCo 2.2: 1 ms, implicit integrator. No safety numerics: the environment's default
     velocity gain applies, as on a user's arm. For tests of the 7-joint learning loop. -->
<mujoco model="rizon4_arm">
  <compiler angle="radian"/>
  <option timestep="0.001" integrator="implicit" gravity="0 0 -9.81">
    <flag contact="disable"/>
  </option>
  <default>
    <geom contype="0" conaffinity="0" size="0.04" rgba="0.5 0.5 0.55 1"/>
    <joint type="hinge" limited="true"/>
    <motor ctrllimited="true"/>
    <default class="j1">
      <joint armature="3.17"/>
    </default>
    <default class="j2">
      <joint armature="1.38"/>
    </default>
    <default class="j3">
      <joint armature="0.13"/>
    </default>
  </default>
  <worldbody>
    <body name="base">
      <geom type="cylinder" size="0.06 0.075" pos="0 0 0.075"/>
      <body name="link1" pos="0 0 0.155" quat="0 0 0 1">
        <inertial pos="0.0001 0.0035 0.15" quat="0.999632 0.0271175 0 0" mass="3.596"
          diaginertia="0.0274 0.0273597 0.00704028"/>
        <joint name="joint1" class="j1" axis="0 0 1" range="-2.8798 2.8798"/>
        <geom type="capsule" fromto="0 0 0 0 0.03 0.21"/>
        <body name="link2" pos="0 0.03 0.21">
          <inertial pos="-0.0003 0.0361 0.0998" quat="0.707105 -0.00174158 0.00174158 0.707105"
            mass="2.69" diaginertia="0.0239005 0.023 0.00359951"/>
          <joint name="joint2" class="j1" axis="0 1 0" range="-2.3562 2.3562"/>
          <geom type="capsule" fromto="0 0 0 0 0.035 0.205"/>
          <body name="link3" pos="0 0.035 0.205">
            <inertial pos="-0.0123 -0.0012 0.1366" quat="0.991949 -0.0168831 0.0724717 0.102468"
              mass="2.354" diaginertia="0.0145488 0.0136885 0.00376272"/>
            <joint name="joint3" class="j2" axis="0 0 1" range="-3.0543 3.0543"/>
            <geom type="capsule" fromto="0 0 0 -0.02 -0.03 0.19"/>
            <body name="link4" pos="-0.02 -0.03 0.19" quat="0 0 0 1">
              <inertial pos="-0.0129 0.0313 0.1034" quat="0.850968 -0.00510153 0.0639413 0.521285"
                mass="2.354" diaginertia="0.0186051 0.0180531 0.00274185"/>
              <joint name="joint4" class="j2" axis="0 1 0" range="-1.9548 2.7751"/>
              <geom type="capsule" fromto="0 0 0 -0.02 0.025 0.195" size="0.035"/>
              <body name="link5" pos="-0.02 0.025 0.195" quat="0 0 0 1">
                <inertial pos="0.0003 0.0014 0.1363" quat="0.999677 0.0254195 0 0" mass="2.31"
                  diaginertia="0.0142 0.0135254 0.00367456"/>
                <joint name="joint5" class="j3" axis="0 0 1" range="-3.0543 3.0543"/>
                <geom type="capsule" fromto="0 0 0 0 0.03 0.19" size="0.035"/>
                <body name="link6" pos="0 0.03 0.19">
                  <inertial pos="0.0202 0.0596 0.0724" quat="0.858167 0.0778802 -0.159016 0.481869"
                    mass="2.223" diaginertia="0.0100226 0.00828177 0.00339567"/>
                  <joint name="joint6" class="j3" axis="0 1 0" range="-1.4835 4.6251"/>
                  <geom type="capsule" fromto="0 0 0 -0.015 0.073 0.11" size="0.03"/>
                  <body name="link7" pos="-0.015 0.073 0.11" quat="0.707107 0 -0.707107 0">
                    <inertial pos="0.0003 0 0.0257" mass="0.768" diaginertia="0.001 0.0009 0.0009"/>
                    <joint name="joint7" class="j3" axis="0 0 1" range="-3.0543 3.0543"/>
                    <geom type="cylinder" size="0.035 0.02" pos="0 0 0.02"/>
                    <body name="payload" pos="0 0 0.06">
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
    <motor name="m1" joint="joint1" ctrlrange="-123 123"/>
    <motor name="m2" joint="joint2" ctrlrange="-123 123"/>
    <motor name="m3" joint="joint3" ctrlrange="-64 64"/>
    <motor name="m4" joint="joint4" ctrlrange="-64 64"/>
    <motor name="m5" joint="joint5" ctrlrange="-39 39"/>
    <motor name="m6" joint="joint6" ctrlrange="-39 39"/>
    <motor name="m7" joint="joint7" ctrlrange="-39 39"/>
  </actuator>
</mujoco>
