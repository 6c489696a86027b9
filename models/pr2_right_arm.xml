<!--
  PR2 right arm for sensorimotor: MuJoCo 2.2.2 MJCF written from the PR2's public robot description
  (pr2_description, melodic-devel; facts and sources in docs/pr2-model.md). One URDF link = one body,
  same frames, masses, centres of mass and full inertia tensors; joint axes, hard limits and damping
  as in the URDF. All origins have rpy 0, so body frames are translations only (except the welded
  elbow, below).

  Controlled joints ([Paper] Sec. IV-A): r_shoulder_pan, r_shoulder_lift, r_forearm_roll,
  r_wrist_flex, r_wrist_roll, each driven by a motor actuator with ctrlrange +-7, +-7, +-3, +-3, +-3 N m
  (gear 1, so control = joint torque).

  Held joints: r_upper_arm_roll and r_elbow_flex are not simulated as joints: the upper arm is
  welded to the shoulder-lift link at upper_arm_roll = 0 rad, and the elbow-flex link is welded to the
  upper arm at elbow_flex = -pi/4 = -0.785398 rad (a moderate bend inside the soft range
  -2.1213 .. -0.15; axis y, so the forearm points 45 degrees above the upper arm's line). Welding holds
  them exactly, with no constraint forces and no extra state; the arm environment sees only the five
  motor-driven joints.

  Actuators (docs/pr2-model.md, "Actuators"): each controlled joint's `armature` is the reflected rotor
  inertia J N^2 of its Maxon motor(s) through its reduction (PR2 manual part table, actuators.conf,
  090224_link_data_with_motor_info.xls): pan 0.0550, lift 0.0529, forearm roll 0.0283 kg m^2, and
  2 J N^2 = 0.0250 kg m^2 on each wrist joint (two motors through the differential, no cross term).
  Gearhead, pulley and capstan inertias have no source (a few percent more). No joint friction: no
  source gives it (the environment's `frictionloss` knob sets it for sensitivity runs).

  Dummy links: the URDF's three 0.1 kg / 0.01 kg m^2 links (r_upper_arm_roll_link,
  r_forearm_roll_link, r_wrist_roll_link, "to be removed" per the URDF) are REMOVED: each joint moves
  the next real link directly (all three sit at the origin of that link, so the frames are
  unchanged). They are not physical parts; in the PR2's Gazebo model their 0.01 kg m^2 kept the roll
  joints from being nearly inertia-free, a stand-in for the rotor inertia the URDF leaves out. With
  the sourced rotor inertia in as armature, keeping them would count that inertia twice (the wrist
  roll would carry 0.0100 kg m^2 of dummy beside 0.0250 of rotor). Mass-matrix diagonal at zero
  (MuJoCo 2.2.2), links + armature (with the dummies, before): forearm roll 0.0053 + 0.0283 =
  0.0336 (0.0253, of which 0.0200 dummies), wrist flex 0.0109 + 0.0250 = 0.0359 (0.0209), wrist
  roll 0.0008 + 0.0250 = 0.0258 (0.0108); pan 3.616 (3.670), lift 2.415 (2.452).

  Safety controller (docs/pr2-model.md; pr2_mechanism_model's JointState::enforceLimits), per joint, as
  <numeric name="safety:<joint>" data="k_velocity k_position soft_lower soft_upper"> (or just
  k_velocity for the continuous rolls), read by the environment: pan 10 / 100 / soft range, lift
  10 / 100, forearm roll 1, wrist flex 4 / 20, wrist roll 2. The velocity limit is the paper's
  3 rad/s (an environment setting), not the URDF's per-joint figures.

  The PR2's stock joint PID of r_arm_controller (pr2_arm_controllers.yaml), as
  <numeric name="pid:<joint>" data="p i d i_clamp">, for the PID reference baseline.

  Gripper: palm, both fingers and finger tips as welded bodies (finger joints held at 0 rad; the
  paper does not actuate the gripper). The finger links' inertia tensors are
  approximated as diagonal tensors of the right order (1e-4 kg m^2); the tips are exact. The small
  helper links (slider 0.01, screw 0.01, accelerometer 0.001 kg) are omitted (0.021 kg).

  Payload: body "payload" at the tool frame (0.18 m along the palm's x), welded to the palm, mass 0 in
  the file; the environment sets its mass at run time (0 .. 2 kg, Arm::set_payload).

  Counterbalance: not in this file. MuJoCo 2.2.2 has no body gravcomp; the environment cancels the
  weight of every arm body except the payload with qfrc_applied each substep (src/env/).

  Geoms are visual only (contype = conaffinity = 0): the arm does not collide with itself, as in the
  paper's joint-space experiments; they do not contribute mass (each body has an explicit inertial).
  Timestep 1 ms, semi-implicit Euler (joint damping integrated implicitly). Contacts are disabled
  (<flag contact="disable"/>): no geom can collide (contype = conaffinity = 0), so this changes no
  result and skips MuJoCo's collision pass (about 1.6x faster steps on this model).
-->
<mujoco model="pr2_right_arm">
  <compiler angle="radian" inertiafromgeom="auto"/>
  <option timestep="0.001" integrator="Euler" gravity="0 0 -9.81">
    <flag contact="disable"/>
  </option>

  <default>
    <geom contype="0" conaffinity="0" rgba="0.7 0.7 0.75 1"/>
    <joint type="hinge" limited="false"/>
    <motor ctrllimited="true" gear="1"/>
  </default>

  <worldbody>
  <!-- torso_lift_link at (-0.05, 0, 0.739675) in base_link, torso at the bottom of its travel -->
  <body name="torso_lift_link" pos="-0.05 0 0.739675">
    <geom type="box" size="0.1 0.15 0.2" pos="-0.1 0 -0.2" rgba="0.4 0.4 0.45 1"/>

    <body name="r_shoulder_pan_link" pos="0 -0.188 0">
      <joint name="r_shoulder_pan_joint" axis="0 0 1" limited="true" range="-2.2854 0.7146" damping="10.0" armature="0.0550"/>
      <inertial pos="-0.001201 0.024513 -0.098231" mass="25.799322"
                fullinertia="0.866179142 0.874217149 0.273538217 -0.060865079 -0.121180612 -0.058866099"/>
      <geom type="cylinder" size="0.09 0.12" pos="0 0 -0.1"/>

      <body name="r_shoulder_lift_link" pos="0.1 0 0">
        <joint name="r_shoulder_lift_joint" axis="0 1 0" limited="true" range="-0.5236 1.3963" damping="10.0" armature="0.0529"/>
        <inertial pos="0.02195 -0.02664 -0.03127" mass="2.74988"
                  fullinertia="0.02105584615 0.02127223737 0.01975753814 0.00496704022 -0.00194808955 0.00110425490"/>
        <geom type="sphere" size="0.07"/>

        <!-- r_upper_arm_roll_joint (axis x) held at 0 rad: welded (its dummy link removed) -->
        <body name="r_upper_arm_link" pos="0 0 0">
          <inertial pos="0.21398 -0.01621 -0.00020" mass="6.01769"
                    fullinertia="0.01537748957 0.07473670440 0.07608763307 0.00375711247 -0.00070852914 -0.00017936450"/>
          <geom type="capsule" fromto="0.05 0 0 0.35 0 0" size="0.06"/>

          <!-- r_elbow_flex_joint (axis y) held at -pi/4: welded with that rotation -->
          <body name="r_elbow_flex_link" pos="0.4 0 0" axisangle="0 1 0 -0.785398">
            <inertial pos="0.01014 0.00032 -0.01211" mass="1.90327"
                      fullinertia="0.00346541989 0.00441606455 0.00359156824 0.00004066825 0.00043171614 -0.00003968914"/>
            <geom type="sphere" size="0.05"/>

            <!-- r_forearm_roll_joint moves the forearm directly (dummy r_forearm_roll_link removed) -->
            <body name="r_forearm_link" pos="0 0 0">
              <joint name="r_forearm_roll_joint" axis="1 0 0" damping="0.1" armature="0.0283"/>
              <inertial pos="0.18791 -0.00017 -0.00912" mass="2.57968"
                        fullinertia="0.00364857222 0.01507736897 0.01659310749 0.00005215877 0.00071534842 -0.00001310770"/>
              <geom type="capsule" fromto="0.05 0 0 0.28 0 0" size="0.045"/>

              <body name="r_wrist_flex_link" pos="0.321 0 0">
                <joint name="r_wrist_flex_joint" axis="0 1 0" limited="true" range="-2.18 0" damping="0.1" armature="0.0250"/>
                <inertial pos="-0.00157 0 -0.00075" mass="0.61402"
                          fullinertia="0.00065165722 0.00019824443 0.00064450498 0.00000028864 0.00000303477 -0.00000022645"/>
                <geom type="sphere" size="0.03"/>

                <!-- r_wrist_roll_joint moves the palm directly (dummy r_wrist_roll_link removed) -->
                <body name="r_gripper_palm_link" pos="0 0 0">
                  <joint name="r_wrist_roll_joint" axis="1 0 0" damping="0.1" armature="0.0250"/>
                  <inertial pos="0.06623 0.00053 -0.00119" mass="0.58007"
                            fullinertia="0.00035223921 0.00067741312 0.00086563316 -0.00001580476 -0.00000091750 -0.00000059554"/>
                  <geom type="box" size="0.04 0.03 0.025" pos="0.04 0 0"/>
                  <site name="r_gripper_tool_frame" pos="0.18 0 0" size="0.01"/>

                  <!-- finger joints (axis +z / -z, 0 .. 0.548 rad) held at 0 rad: welded -->
                  <body name="r_gripper_l_finger_link" pos="0.07691 0.01 0">
                    <inertial pos="0.03598 0.01730 -0.00164" mass="0.17126" diaginertia="0.00008 0.0002 0.00018"/>
                    <geom type="capsule" fromto="0 0 0 0.09 0.005 0" size="0.01"/>
                    <body name="r_gripper_l_finger_tip_link" pos="0.09137 0.00495 0">
                      <inertial pos="0.00423 0.00284 0" mass="0.04419"
                                fullinertia="0.00000837 0.00000987 0.0000154 0.00000584 0 0"/>
                      <geom type="box" size="0.01 0.004 0.008" pos="0.01 0 0"/>
                    </body>
                  </body>
                  <body name="r_gripper_r_finger_link" pos="0.07691 -0.01 0">
                    <inertial pos="0.03576 -0.01736 -0.00095" mass="0.17389" diaginertia="0.00008 0.0002 0.00018"/>
                    <geom type="capsule" fromto="0 0 0 0.09 -0.005 0" size="0.01"/>
                    <body name="r_gripper_r_finger_tip_link" pos="0.09137 -0.00495 0">
                      <inertial pos="0.00423 -0.00284 0" mass="0.04419"
                                fullinertia="0.00000837 0.00000987 0.0000154 -0.00000584 0 0"/>
                      <geom type="box" size="0.01 0.004 0.008" pos="0.01 0 0"/>
                    </body>
                  </body>

                  <!-- the payload held in the gripper, at the tool frame; mass set at run time -->
                  <body name="payload" pos="0.18 0 0">
                    <inertial pos="0 0 0" mass="0" diaginertia="0 0 0"/>
                    <geom type="sphere" size="0.03" rgba="0.9 0.3 0.2 1"/>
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
    <motor name="r_shoulder_pan_motor" joint="r_shoulder_pan_joint" ctrlrange="-7 7"/>
    <motor name="r_shoulder_lift_motor" joint="r_shoulder_lift_joint" ctrlrange="-7 7"/>
    <motor name="r_forearm_roll_motor" joint="r_forearm_roll_joint" ctrlrange="-3 3"/>
    <motor name="r_wrist_flex_motor" joint="r_wrist_flex_joint" ctrlrange="-3 3"/>
    <motor name="r_wrist_roll_motor" joint="r_wrist_roll_joint" ctrlrange="-3 3"/>
  </actuator>

  <custom>
    <!-- safety controller: k_velocity [k_position soft_lower soft_upper] -->
    <numeric name="safety:r_shoulder_pan_joint" data="10 100 -2.1354 0.5646"/>
    <numeric name="safety:r_shoulder_lift_joint" data="10 100 -0.3536 1.2963"/>
    <numeric name="safety:r_forearm_roll_joint" data="1"/>
    <numeric name="safety:r_wrist_flex_joint" data="4 20 -2.0 -0.10"/>
    <numeric name="safety:r_wrist_roll_joint" data="2"/>
    <!-- stock joint PID of r_arm_controller: p i d i_clamp -->
    <numeric name="pid:r_shoulder_pan_joint" data="2400 800 18 4"/>
    <numeric name="pid:r_shoulder_lift_joint" data="1200 700 10 4"/>
    <numeric name="pid:r_forearm_roll_joint" data="300 300 6 2"/>
    <numeric name="pid:r_wrist_flex_joint" data="300 300 4 2"/>
    <numeric name="pid:r_wrist_roll_joint" data="300 300 4 2"/>
  </custom>

  <!-- home: the environment's initial and reset pose (pan, lift, forearm roll, wrist flex, wrist roll), rad -->
  <keyframe>
    <key name="home" qpos="-0.5 0.3 0 -0.6 0"/>
  </keyframe>
</mujoco>
