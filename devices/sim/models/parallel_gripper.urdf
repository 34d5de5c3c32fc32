<?xml version="1.0"?>
<!-- A simple parallel two-finger gripper for the simulated UR10 (skiros devices/sim).

     Frame gripper_base sits on the tool flange (tool0), z along the approach direction.
     Each finger slides on a prismatic joint; its value is that finger's distance from the
     centre, so the opening width is the sum of both. Pads have high friction: the gripper
     holds parts by friction, squeezing with the commanded force (the joint force limit). -->
<robot name="parallel_gripper">
  <link name="gripper_base">
    <visual>
      <origin xyz="0 0 0.025"/>
      <geometry><box size="0.06 0.2 0.05"/></geometry>
      <material name="dark"><color rgba="0.2 0.2 0.22 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0.025"/>
      <geometry><box size="0.06 0.2 0.05"/></geometry>
    </collision>
    <inertial>
      <origin xyz="0 0 0.025"/>
      <mass value="0.6"/>
      <inertia ixx="0.0021" ixy="0" ixz="0" iyy="0.0003" iyz="0" izz="0.0022"/>
    </inertial>
  </link>
  <joint name="gripper_finger_left_joint" type="prismatic">
    <parent link="gripper_base"/>
    <child link="gripper_finger_left"/>
    <origin xyz="0 0 0.05"/>
    <axis xyz="0 1 0"/>
    <limit effort="100" lower="0.0" upper="0.085" velocity="0.25"/>
  </joint>
  <link name="gripper_finger_left">
    <contact>
      <lateral_friction value="1.5"/>
      <spinning_friction value="0.02"/>
      <rolling_friction value="0.0"/>
    </contact>
    <visual>
      <origin xyz="0 0.006 0.04"/>
      <geometry><box size="0.03 0.012 0.08"/></geometry>
      <material name="pad"><color rgba="0.1 0.1 0.1 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0.006 0.04"/>
      <geometry><box size="0.03 0.012 0.08"/></geometry>
    </collision>
    <inertial>
      <origin xyz="0 0.006 0.04"/>
      <mass value="0.05"/>
      <inertia ixx="0.000027" ixy="0" ixz="0" iyy="0.00003" iyz="0" izz="0.000005"/>
    </inertial>
  </link>
  <joint name="gripper_finger_right_joint" type="prismatic">
    <parent link="gripper_base"/>
    <child link="gripper_finger_right"/>
    <origin xyz="0 0 0.05"/>
    <axis xyz="0 -1 0"/>
    <limit effort="100" lower="0.0" upper="0.085" velocity="0.25"/>
  </joint>
  <link name="gripper_finger_right">
    <contact>
      <lateral_friction value="1.5"/>
      <spinning_friction value="0.02"/>
      <rolling_friction value="0.0"/>
    </contact>
    <visual>
      <origin xyz="0 -0.006 0.04"/>
      <geometry><box size="0.03 0.012 0.08"/></geometry>
      <material name="pad"><color rgba="0.1 0.1 0.1 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 -0.006 0.04"/>
      <geometry><box size="0.03 0.012 0.08"/></geometry>
    </collision>
    <inertial>
      <origin xyz="0 -0.006 0.04"/>
      <mass value="0.05"/>
      <inertia ixx="0.000027" ixy="0" ixz="0" iyy="0.00003" iyz="0" izz="0.000005"/>
    </inertial>
  </link>
  <!-- tool centre point: between the pads, 2 cm above their tips -->
  <joint name="gripper_tcp_joint" type="fixed">
    <parent link="gripper_base"/>
    <child link="tcp"/>
    <origin xyz="0 0 0.11"/>
  </joint>
  <link name="tcp">
    <inertial>
      <mass value="0.0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
  </link>
</robot>
