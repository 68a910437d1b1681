<?xml version="1.0"?>
<!-- Copyright 2026 The mctraj_planner authors.
     SPDX-License-Identifier: Apache-2.0 -->
<!-- Test robot: a 5-joint chain that exercises the general path of MechanismModel: joint
     origins with rpy rotations (joint_q0 != identity), an unaligned and a negative axis, a
     continuous joint, inertial origins with rpy and off-diagonal inertias, a fixed joint in the
     middle of the chain (link3b merged into link3, and joint4's parent is that merged link) and
     a fixed tool link at the end carrying mass (merged into link5; the end effector is given in
     the tool's frame). Not a physical robot: the numbers are arbitrary but positive definite. -->
<robot name="chain5">
  <link name="world"/>
  <joint name="joint1" type="revolute">
    <parent link="world"/>
    <child link="link1"/>
    <origin xyz="0.1 0 0.2" rpy="0 0 0.3"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.0" upper="3.0" effort="20.0" velocity="10.0"/>
  </joint>
  <link name="link1">
    <inertial>
      <origin xyz="0.02 0.01 0.15" rpy="0.1 0.2 -0.3"/>
      <mass value="2.0"/>
      <inertia ixx="0.05" iyy="0.06" izz="0.02" ixy="0.003" ixz="-0.002" iyz="0.001"/>
    </inertial>
  </link>
  <joint name="joint2" type="continuous">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0 0.05 0.3" rpy="0.4 -0.2 0.1"/>
    <axis xyz="0 1 0"/>
    <limit effort="15.0" velocity="10.0"/>
  </joint>
  <link name="link2">
    <inertial>
      <origin xyz="0 0.03 0.12" rpy="0 0.3 0"/>
      <mass value="1.5"/>
      <inertia ixx="0.03" iyy="0.035" izz="0.01" ixy="0" ixz="0.002" iyz="0"/>
    </inertial>
  </link>
  <joint name="joint3" type="revolute">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="0.02 0 0.25" rpy="0 0 -0.5"/>
    <axis xyz="0.6 0 0.8"/>
    <limit lower="-2.5" upper="2.5" effort="10.0" velocity="10.0"/>
  </joint>
  <link name="link3">
    <inertial>
      <origin xyz="0 0 0.1" rpy="0 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="0.01" iyy="0.012" izz="0.004" ixy="0.0005" ixz="0" iyz="0"/>
    </inertial>
  </link>
  <joint name="mount" type="fixed">
    <parent link="link3"/>
    <child link="link3b"/>
    <origin xyz="0 0 0.2" rpy="0.5 0 0"/>
  </joint>
  <link name="link3b">
    <inertial>
      <origin xyz="0 0.01 0.05" rpy="0 0 0.2"/>
      <mass value="0.5"/>
      <inertia ixx="0.002" iyy="0.002" izz="0.001" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>
  <joint name="joint4" type="revolute">
    <parent link="link3b"/>
    <child link="link4"/>
    <origin xyz="0 0 0.1" rpy="0 0.2 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-2.0" upper="2.0" effort="8.0" velocity="10.0"/>
  </joint>
  <link name="link4">
    <inertial>
      <origin xyz="0 0 0.08" rpy="0 0 0"/>
      <mass value="0.8"/>
      <inertia ixx="0.006" iyy="0.006" izz="0.002" ixy="0" ixz="0" iyz="0.0003"/>
    </inertial>
  </link>
  <joint name="joint5" type="revolute">
    <parent link="link4"/>
    <child link="link5"/>
    <origin xyz="0 0.01 0.16" rpy="-0.3 0 0"/>
    <axis xyz="0 0 -1"/>
    <limit lower="-3.0" upper="3.0" effort="5.0" velocity="10.0"/>
  </joint>
  <link name="link5">
    <inertial>
      <origin xyz="0 0 0.05" rpy="0 0 0"/>
      <mass value="0.4"/>
      <inertia ixx="0.001" iyy="0.0012" izz="0.0005" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>
  <joint name="tool_joint" type="fixed">
    <parent link="link5"/>
    <child link="tool"/>
    <origin xyz="0 0.02 0.12" rpy="0 0.3 0"/>
  </joint>
  <link name="tool">
    <inertial>
      <origin xyz="0 0 0.02" rpy="0 0 0"/>
      <mass value="0.1"/>
      <inertia ixx="0.0001" iyy="0.0001" izz="0.00005" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>
</robot>
