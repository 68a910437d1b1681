<?xml version="1.0"?>
<!-- Copyright 2026 The mctraj_planner authors.
     SPDX-License-Identifier: Apache-2.0 -->
<!-- Problem A of docs/method.md §20 (paper Table I): the acrobot. Each link frame sits at its
     joint; the centre of mass is (0, 0, l/2) in it, so the joint point is (0, 0, -l/2) in the
     COM (body) frame. Joints rotate about y; theta = [-pi, 0] hangs down, [0, 0] is upright. -->
<robot name="acrobot">
  <material name="aluminium">
    <color rgba="0.77 0.78 0.80 1.0"/>
  </material>
  <link name="world"/>
  <!-- Unactuated shoulder: effort 0 means no motor (not in actuated_joints). -->
  <joint name="joint1" type="continuous">
    <parent link="world"/>
    <child link="link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit effort="0" velocity="100.0"/>
  </joint>
  <!-- Link 1.
       Solid aluminium cylinder r = 0.03 m, l = 0.5 m, rho = 2700 kg/m^3;
       m = pi r^2 l rho, Ixx = Iyy = m (3 r^2 + l^2) / 12, Izz = m r^2 / 2 (about the COM). -->
  <link name="link1">
    <inertial>
      <origin xyz="0 0 0.25" rpy="0 0 0"/>
      <mass value="3.8170350741115984"/>
      <inertia ixx="0.08038039693566675" iyy="0.08038039693566675" izz="0.0017176657833502193"
               ixy="0" ixz="0" iyz="0"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.25" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.03" length="0.5"/>
      </geometry>
      <material name="aluminium"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.25" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.03" length="0.5"/>
      </geometry>
    </collision>
  </link>
  <!-- Actuated elbow, |u| <= 50 Nm. -->
  <joint name="joint2" type="continuous">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0 0 0.5" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit effort="50.0" velocity="100.0"/>
  </joint>
  <!-- Link 2; end effector at (0, 0, 0.5) in its link frame.
       Solid aluminium cylinder r = 0.03 m, l = 0.5 m, rho = 2700 kg/m^3;
       m = pi r^2 l rho, Ixx = Iyy = m (3 r^2 + l^2) / 12, Izz = m r^2 / 2 (about the COM). -->
  <link name="link2">
    <inertial>
      <origin xyz="0 0 0.25" rpy="0 0 0"/>
      <mass value="3.8170350741115984"/>
      <inertia ixx="0.08038039693566675" iyy="0.08038039693566675" izz="0.0017176657833502193"
               ixy="0" ixz="0" iyz="0"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.25" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.03" length="0.5"/>
      </geometry>
      <material name="aluminium"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.25" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.03" length="0.5"/>
      </geometry>
    </collision>
  </link>
</robot>
