<!-- A 7-joint torque-driven arm built from the published data of UFactory's xArm 7 (as carried
     by MuJoCo Menagerie's `ufactory_xarm7` model, without the hand): its kinematic chain (body
     offsets, joint axes along each link's z, joint ranges; joint 4 starts 0.19 rad from the lower
     end of its range [-0.19198, 3.927]), link masses, centres of mass and inertias, joint damping
     (10 / 10 / 5 / 5 / 5 / 2 / 2 N m s/rad), joint friction loss (1 N m each) and torque limits
     (50 / 50 / 30 / 30 / 30 / 20 / 20 N m). The model publishes no armature, so there is none.
     Its position servos are replaced by torque motors at those limits (gear 1). The meshes are
     replaced by capsules along the links (no contacts); geoms carry no mass (each body's inertial
     is the published one). Gravity is cancelled by the environment, as on the PR2. MuJoCo 2.2:
     1 ms, implicit integrator. No safety numerics: the environment's default velocity gain
     applies, as on a user's arm. For tests of the 7-joint learning loop. -->
<mujoco model="xarm7_arm">
  <compiler angle="radian"/>
  <option timestep="0.001" integrator="implicit" gravity="0 0 -9.81">
    <flag contact="disable"/>
  </option>
  <default>
    <geom contype="0" conaffinity="0" size="0.04" rgba="0.9 0.9 0.9 1"/>
    <joint type="hinge" limited="true" axis="0 0 1" range="-6.28319 6.28319" frictionloss="1"/>
    <motor ctrllimited="true"/>
    <default class="size1">
      <joint damping="10"/>
    </default>
    <default class="size2">
      <joint damping="5"/>
    </default>
    <default class="size3">
      <joint damping="2"/>
    </default>
  </default>
  <worldbody>
    <body name="link_base" pos="0 0 0.12">
      <inertial pos="-0.021131 -0.0016302 0.056488" quat="0.696843 0.20176 0.10388 0.680376"
        mass="0.88556" diaginertia="0.00382023 0.00335282 0.00167725"/>
      <geom type="cylinder" size="0.06 0.13" pos="0 0 0.13"/>
      <body name="link1" pos="0 0 0.267">
        <inertial pos="-0.0002 0.02905 -0.01233" quat="0.978953 -0.202769 -0.00441617 -0.0227264"
          mass="2.382" diaginertia="0.00569127 0.00533384 0.00293865"/>
        <joint name="joint1" class="size1"/>
        <geom type="sphere" size="0.05"/>
        <body name="link2" quat="1 -1 0 0">
          <inertial pos="0.00022 -0.12856 0.01735" quat="0.50198 0.86483 -0.00778841 0.00483285"
            mass="1.869" diaginertia="0.00959898 0.00937717 0.00201315"/>
          <joint name="joint2" class="size1" range="-2.059 2.0944"/>
          <geom type="capsule" fromto="0 0 0 0 -0.293 0"/>
          <body name="link3" pos="0 -0.293 0" quat="1 1 0 0">
            <inertial pos="0.0466 -0.02463 -0.00768" quat="0.913819 0.289775 0.281481 -0.0416455"
              mass="1.6383" diaginertia="0.00351721 0.00294089 0.00195868"/>
            <joint name="joint3" class="size2"/>
            <geom type="capsule" fromto="0 0 0 0.0525 0 0"/>
            <body name="link4" pos="0.0525 0 0" quat="1 1 0 0">
              <inertial pos="0.07047 -0.11575 0.012" quat="0.422108 0.852026 -0.126025 0.282832"
                mass="1.7269" diaginertia="0.00657137 0.00647948 0.00186763"/>
              <joint name="joint4" class="size2" range="-0.19198 3.927"/>
              <geom type="capsule" fromto="0 0 0 0.0775 -0.3425 0" size="0.035"/>
              <body name="link5" pos="0.0775 -0.3425 0" quat="1 1 0 0">
                <inertial pos="-0.00032 0.01604 -0.026" quat="0.999311 -0.0304457 0.000577067 0.0212082"
                  mass="1.3203" diaginertia="0.00534729 0.00499076 0.0013489"/>
                <joint name="joint5" class="size2"/>
                <geom type="sphere" size="0.035"/>
                <body name="link6" quat="1 1 0 0">
                  <inertial pos="0.06469 0.03278 0.02141" quat="-0.217672 0.772419 0.16258 0.574069"
                    mass="1.325" diaginertia="0.00245421 0.00221646 0.00107273"/>
                  <joint name="joint6" class="size3" range="-1.69297 3.14159"/>
                  <geom type="capsule" fromto="0 0 0 0.076 0.097 0" size="0.03"/>
                  <body name="link7" pos="0.076 0.097 0" quat="1 -1 0 0">
                    <inertial pos="0 -0.00677 -0.01098" quat="0.487612 0.512088 -0.512088 0.487612"
                      mass="0.17" diaginertia="0.000132176 9.3e-05 5.85236e-05"/>
                    <joint name="joint7" class="size3"/>
                    <geom type="cylinder" size="0.03 0.01"/>
                    <body name="payload" pos="0 0 0.02">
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
    <motor name="act1" joint="joint1" ctrlrange="-50 50"/>
    <motor name="act2" joint="joint2" ctrlrange="-50 50"/>
    <motor name="act3" joint="joint3" ctrlrange="-30 30"/>
    <motor name="act4" joint="joint4" ctrlrange="-30 30"/>
    <motor name="act5" joint="joint5" ctrlrange="-30 30"/>
    <motor name="act6" joint="joint6" ctrlrange="-20 20"/>
    <motor name="act7" joint="joint7" ctrlrange="-20 20"/>
  </actuator>
</mujoco>
