<?xml version="1.0"?>
<!--
  Franka Hand (parallel-jaw gripper of the Franka Emika Panda / FR3) with a tactile sensor pad
  on each fingertip, for the TactX simulation harness.

  Built from the hand's public dimensions and datasheet, with primitive collision shapes only:
  - hand body about 0.2 m (along the finger motion axis) x 0.06 m x 0.058 m, 0.73 kg;
  - finger joints 0.0584 m from the flange, each finger prismatic from 0 to 0.04 m
    (stroke 80 mm in all), 70 N continuous grasp force (140 N peak), about 0.05 m/s per finger;
  - fingers about 0.02 m wide and 0.054 m long, 15 g each;
  - the second finger mimics the first (one motor drives both through a rack).

  Hand frame: +z from the flange toward the fingertips (the approach direction), +y the motion
  axis of the left finger, x = y cross z.

  Sensor pads: a 26 x 32 x 2 mm skin on the inner face of each finger, centred 38 mm from the
  finger joint (16 mm short of the tip). The pad links follow the sensor-pad convention of
  sensor_models::Contact: origin at the centre of the sensing surface, +z out of the pad toward
  the other finger (toward the object), x along the finger's width, y along the finger's
  length toward the fingertip. Both pads therefore share pad y (= hand +z), and the right
  pad's x is the left pad's x turned by pi about hand z.

  With both fingers at q, the pad surfaces lie at hand y = +-(0.001 + q): the opening between
  the pads is 0.002 + 2q, from 2 mm (closed) to 82 mm (open).

  The joint `effort` is read as each finger's force limit (N): the simulation caps the
  commanded grasp force with it.
-->
<robot name="franka_hand">

  <link name="panda_hand">
    <inertial>
      <origin xyz="0 0 0.029" rpy="0 0 0"/>
      <mass value="0.73"/>
      <!-- A uniform 0.06 x 0.2 x 0.058 m box. -->
      <inertia ixx="0.002638" ixy="0" ixz="0" iyy="0.000424" iyz="0" izz="0.002652"/>
    </inertial>
    <collision name="hand_body">
      <origin xyz="0 0 0.029" rpy="0 0 0"/>
      <geometry>
        <box size="0.06 0.2 0.058"/>
      </geometry>
    </collision>
  </link>

  <link name="panda_leftfinger">
    <inertial>
      <origin xyz="0 0.009 0.027" rpy="0 0 0"/>
      <mass value="0.015"/>
      <inertia ixx="3.8e-06" ixy="0" ixz="0" iyy="4.1e-06" iyz="0" izz="6.8e-07"/>
    </inertial>
    <collision name="left_finger_body">
      <!-- Occupies finger y from 0.003 to 0.015: the inner face is 3 mm off the finger frame. -->
      <origin xyz="0 0.009 0.027" rpy="0 0 0"/>
      <geometry>
        <box size="0.02 0.012 0.054"/>
      </geometry>
    </collision>
  </link>

  <link name="panda_rightfinger">
    <inertial>
      <origin xyz="0 -0.009 0.027" rpy="0 0 0"/>
      <mass value="0.015"/>
      <inertia ixx="3.8e-06" ixy="0" ixz="0" iyy="4.1e-06" iyz="0" izz="6.8e-07"/>
    </inertial>
    <collision name="right_finger_body">
      <origin xyz="0 -0.009 0.027" rpy="0 0 0"/>
      <geometry>
        <box size="0.02 0.012 0.054"/>
      </geometry>
    </collision>
  </link>

  <joint name="panda_finger_joint1" type="prismatic">
    <parent link="panda_hand"/>
    <child link="panda_leftfinger"/>
    <origin xyz="0 0 0.0584" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0.0" upper="0.04" effort="70" velocity="0.05"/>
  </joint>

  <joint name="panda_finger_joint2" type="prismatic">
    <parent link="panda_hand"/>
    <child link="panda_rightfinger"/>
    <origin xyz="0 0 0.0584" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="0.0" upper="0.04" effort="70" velocity="0.05"/>
    <mimic joint="panda_finger_joint1" multiplier="1" offset="0"/>
  </joint>

  <!-- The sensor skins. Pad frame: x = finger x, y = finger z (toward the tip), z = -finger y
       (toward the right finger). rpy (pi/2, 0, 0) maps pad (x, y, z) to finger (x, z, -y). -->
  <link name="left_sensor_pad">
    <inertial>
      <origin xyz="0 0 -0.001" rpy="0 0 0"/>
      <mass value="0.004"/>
      <inertia ixx="3.4e-07" ixy="0" ixz="0" iyy="2.3e-07" iyz="0" izz="5.7e-07"/>
    </inertial>
    <collision name="left_pad_skin">
      <!-- 26 x 32 x 2 mm, its outer face the pad's z = 0 plane. -->
      <origin xyz="0 0 -0.001" rpy="0 0 0"/>
      <geometry>
        <box size="0.026 0.032 0.002"/>
      </geometry>
    </collision>
  </link>

  <joint name="left_sensor_pad_joint" type="fixed">
    <parent link="panda_leftfinger"/>
    <child link="left_sensor_pad"/>
    <origin xyz="0 0.001 0.038" rpy="1.5707963267948966 0 0"/>
  </joint>

  <!-- Right pad: x = -finger x, y = finger z, z = +finger y (toward the left finger).
       rpy (pi/2, 0, pi) = Rz(pi) Rx(pi/2). -->
  <link name="right_sensor_pad">
    <inertial>
      <origin xyz="0 0 -0.001" rpy="0 0 0"/>
      <mass value="0.004"/>
      <inertia ixx="3.4e-07" ixy="0" ixz="0" iyy="2.3e-07" iyz="0" izz="5.7e-07"/>
    </inertial>
    <collision name="right_pad_skin">
      <origin xyz="0 0 -0.001" rpy="0 0 0"/>
      <geometry>
        <box size="0.026 0.032 0.002"/>
      </geometry>
    </collision>
  </link>

  <joint name="right_sensor_pad_joint" type="fixed">
    <parent link="panda_rightfinger"/>
    <child link="right_sensor_pad"/>
    <origin xyz="0 -0.001 0.038" rpy="1.5707963267948966 0 3.141592653589793"/>
  </joint>

</robot>
