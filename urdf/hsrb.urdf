<?xml version="1.0"?>
<!--
  Minimal kinematic model of the Toyota HSR-B for the hsr_handover project.

  Written for this project (not generated from, and not a copy of, Toyota's xacro):
  only the kinematic tree that the hand-over suite needs, no meshes, no inertials,
  no sensors, no gazebo/transmission blocks.

  Where the numbers come from:
    * joint names, parent/child links, origins, axes and limits (position, velocity,
      effort) are the facts listed in the project's HANDOVER_SPEC.md section 4, which
      summarises Toyota's hsrb_description (Clear BSD licence);
    * every origin/axis/limit below was cross-checked against the official expanded
      model ../shared/reference/hsrb_description/hsrb4s.urdf (hsrb_description,
      Copyright (c) 2014 Toyota Motor Corporation, Clear BSD; licence text next to it).
      The test `kinematics::tests::fk_matches_official_urdf` checks that this file and
      the official one give the same forward kinematics to 1e-9 m / 1e-9 rad;
    * torso_lift_joint velocity/effort (0.1 m/s, 300 N) and hand_motor_joint limits
      are not in the spec table and were taken from the official model.
  Differences from the official model, on purpose:
    * the wrist force-sensor pair is written as two *fixed* joints (the official file
      declares the first one as a revolute joint with lower = upper = 0);
    * pi is written with full double precision.
  Velocity caps of the HSR's ros2_control configuration (1.0 rad/s for arm and head
  joints) are NOT written here: the URDF keeps the hardware limits; the cap is applied
  in src/kinematics.rs (`JointLimit::velocity` vs `JointLimit::urdf_velocity`).

  The planar base (odom_x, odom_y, odom_t) is a virtual joint of the omni base
  controller and is deliberately not part of this URDF: the root is base_footprint.
-->
<robot name="hsrb">
  <!-- ======================= base ======================= -->
  <link name="base_footprint"/>
  <link name="base_link">
    <visual>
      <origin xyz="0 0 0.12" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.215" length="0.24"/>
      </geometry>
    </visual>
  </link>
  <joint name="base_footprint_joint" type="fixed">
    <parent link="base_footprint"/>
    <child link="base_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>

  <!-- ======================= torso / head ======================= -->
  <link name="torso_lift_link"/>
  <joint name="torso_lift_joint" type="prismatic">
    <parent link="base_link"/>
    <child link="torso_lift_link"/>
    <origin xyz="0 0 0.752" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="0.0" upper="0.345" velocity="0.1" effort="300.0"/>
    <mimic joint="arm_lift_joint" multiplier="0.5"/>
  </joint>

  <link name="head_pan_link"/>
  <joint name="head_pan_joint" type="revolute">
    <parent link="torso_lift_link"/>
    <child link="head_pan_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.84" upper="1.75" velocity="1.0" effort="100.0"/>
  </joint>

  <link name="head_tilt_link"/>
  <joint name="head_tilt_joint" type="revolute">
    <parent link="head_pan_link"/>
    <child link="head_tilt_link"/>
    <origin xyz="0.02 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-1.57" upper="0.52" velocity="1.0" effort="100.0"/>
  </joint>

  <!-- ======================= arm ======================= -->
  <link name="arm_lift_link"/>
  <joint name="arm_lift_joint" type="prismatic">
    <parent link="base_link"/>
    <child link="arm_lift_link"/>
    <origin xyz="0 0 0.340" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="0.0" upper="0.69" velocity="0.2" effort="300.0"/>
  </joint>

  <link name="arm_flex_link">
    <visual>
      <origin xyz="0 0 0.17" rpy="0 0 0"/>
      <geometry>
        <box size="0.06 0.06 0.34"/>
      </geometry>
    </visual>
  </link>
  <joint name="arm_flex_joint" type="revolute">
    <parent link="arm_lift_link"/>
    <child link="arm_flex_link"/>
    <origin xyz="0.141 0.078 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-2.62" upper="0.0" velocity="1.2" effort="100.0"/>
  </joint>

  <link name="arm_roll_link"/>
  <joint name="arm_roll_joint" type="revolute">
    <parent link="arm_flex_link"/>
    <child link="arm_roll_link"/>
    <origin xyz="0.005 0 0.345" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.09" upper="3.84" velocity="2.0" effort="100.0"/>
  </joint>

  <link name="wrist_flex_link"/>
  <joint name="wrist_flex_joint" type="revolute">
    <parent link="arm_roll_link"/>
    <child link="wrist_flex_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-1.92" upper="1.22" velocity="1.5" effort="100.0"/>
  </joint>

  <!-- wrist_roll_joint drives the force-sensor mount; the sensor frame pair cancels out -->
  <link name="wrist_ft_sensor_mount_link"/>
  <joint name="wrist_roll_joint" type="revolute">
    <parent link="wrist_flex_link"/>
    <child link="wrist_ft_sensor_mount_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.92" upper="3.67" velocity="1.5" effort="100.0"/>
  </joint>

  <link name="wrist_ft_sensor_frame"/>
  <joint name="wrist_ft_sensor_frame_joint" type="fixed">
    <parent link="wrist_ft_sensor_mount_link"/>
    <child link="wrist_ft_sensor_frame"/>
    <origin xyz="0 0 0.0735" rpy="3.141592653589793 0 0"/>
  </joint>

  <link name="wrist_roll_link"/>
  <joint name="wrist_ft_sensor_frame_inverse_joint" type="fixed">
    <parent link="wrist_ft_sensor_frame"/>
    <child link="wrist_roll_link"/>
    <origin xyz="0 0 0.0735" rpy="-3.141592653589793 0 0"/>
  </joint>

  <!-- ======================= hand ======================= -->
  <link name="hand_palm_link">
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <box size="0.04 0.09 0.03"/>
      </geometry>
    </visual>
  </link>
  <joint name="hand_palm_joint" type="fixed">
    <parent link="wrist_roll_link"/>
    <child link="hand_palm_link"/>
    <origin xyz="0.012 0 0.1405" rpy="0 0 3.141592653589793"/>
  </joint>

  <!-- gripper motor (fingers open/close about hand_palm_link x, i.e. they close along y) -->
  <link name="hand_motor_dummy_link"/>
  <joint name="hand_motor_joint" type="revolute">
    <parent link="hand_palm_link"/>
    <child link="hand_motor_dummy_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.798" upper="1.24" velocity="1.0" effort="100.0"/>
  </joint>
</robot>
