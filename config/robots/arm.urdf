<?xml version="1.0"?>
<!-- Copyright 2026 The mctraj_planner authors.
     SPDX-License-Identifier: Apache-2.0 -->
<!-- Problem B of docs/method.md §21 (paper Table II): the 6-DOF arm. §21 gives the joint
     points in the links' COM frames; here each link frame sits at its joint (the URDF
     convention), so a joint origin is (parent COM in its link frame) + (point in the parent's
     COM frame), and a link's COM is minus the child point. All six joints actuated; the effort
     limit of 1000 Nm is generous on purpose (the solver's torque bounds must stay inactive).
     Limits +-pi contain the goal angles deg([0, 45, 90, -70, 90, 45]). -->
<robot name="arm">
  <material name="aluminium">
    <color rgba="0.77 0.78 0.80 1.0"/>
  </material>
  <link name="world"/>
  <!-- Joint 1: §21 point (0, 0, 0) in the parent COM frame,
       (0, 0, -0.25) in the child COM frame, axis z. -->
  <joint name="joint1" type="revolute">
    <parent link="world"/>
    <child link="link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="1000.0" velocity="100.0"/>
  </joint>
  <!-- Link 1.
       Solid aluminium cylinder r = 0.15 m, l = 0.5 m, rho = 2700 kg/m^3;
       m = pi r^2 l rho, Ixx = Iyy = m (3 r^2 + l^2) / 12, Izz = m r^2 / 2 (about the COM). -->
  <link name="link1">
    <inertial>
      <origin xyz="0 0 0.25" rpy="0 0 0"/>
      <mass value="95.42587685278997"/>
      <inertia ixx="2.5248096583967348" iyy="2.5248096583967348" izz="1.0735411145938871"
               ixy="0" ixz="0" iyz="0"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.25" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.15" length="0.5"/>
      </geometry>
      <material name="aluminium"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.25" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.15" length="0.5"/>
      </geometry>
    </collision>
  </link>
  <!-- Joint 2: §21 point (0, 0.15, 0.25) in the parent COM frame,
       (0, -0.1, -0.125) in the child COM frame, axis y. -->
  <joint name="joint2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0 0.15 0.5" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="1000.0" velocity="100.0"/>
  </joint>
  <!-- Link 2.
       Solid aluminium cylinder r = 0.1 m, l = 0.25 m, rho = 2700 kg/m^3;
       m = pi r^2 l rho, Ixx = Iyy = m (3 r^2 + l^2) / 12, Izz = m r^2 / 2 (about the COM). -->
  <link name="link2">
    <inertial>
      <origin xyz="0 0.1 0.125" rpy="0 0 0"/>
      <mass value="21.205750411731106"/>
      <inertia ixx="0.16346099275709394" iyy="0.16346099275709394" izz="0.10602875205865554"
               ixy="0" ixz="0" iyz="0"/>
    </inertial>
    <visual>
      <origin xyz="0 0.1 0.125" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.1" length="0.25"/>
      </geometry>
      <material name="aluminium"/>
    </visual>
    <collision>
      <origin xyz="0 0.1 0.125" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.1" length="0.25"/>
      </geometry>
    </collision>
  </link>
  <!-- Joint 3: §21 point (0, 0, 0.125) in the parent COM frame,
       (0, 0, -0.125) in the child COM frame, axis z. -->
  <joint name="joint3" type="revolute">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="0 0.1 0.25" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="1000.0" velocity="100.0"/>
  </joint>
  <!-- Link 3.
       Solid aluminium cylinder r = 0.1 m, l = 0.25 m, rho = 2700 kg/m^3;
       m = pi r^2 l rho, Ixx = Iyy = m (3 r^2 + l^2) / 12, Izz = m r^2 / 2 (about the COM). -->
  <link name="link3">
    <inertial>
      <origin xyz="0 0 0.125" rpy="0 0 0"/>
      <mass value="21.205750411731106"/>
      <inertia ixx="0.16346099275709394" iyy="0.16346099275709394" izz="0.10602875205865554"
               ixy="0" ixz="0" iyz="0"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.125" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.1" length="0.25"/>
      </geometry>
      <material name="aluminium"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.125" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.1" length="0.25"/>
      </geometry>
    </collision>
  </link>
  <!-- Joint 4: §21 point (0, -0.1, 0.125) in the parent COM frame,
       (0, 0.1, -0.125) in the child COM frame, axis y. -->
  <joint name="joint4" type="revolute">
    <parent link="link3"/>
    <child link="link4"/>
    <origin xyz="0 -0.1 0.25" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="1000.0" velocity="100.0"/>
  </joint>
  <!-- Link 4.
       Solid aluminium cylinder r = 0.1 m, l = 0.25 m, rho = 2700 kg/m^3;
       m = pi r^2 l rho, Ixx = Iyy = m (3 r^2 + l^2) / 12, Izz = m r^2 / 2 (about the COM). -->
  <link name="link4">
    <inertial>
      <origin xyz="0 -0.1 0.125" rpy="0 0 0"/>
      <mass value="21.205750411731106"/>
      <inertia ixx="0.16346099275709394" iyy="0.16346099275709394" izz="0.10602875205865554"
               ixy="0" ixz="0" iyz="0"/>
    </inertial>
    <visual>
      <origin xyz="0 -0.1 0.125" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.1" length="0.25"/>
      </geometry>
      <material name="aluminium"/>
    </visual>
    <collision>
      <origin xyz="0 -0.1 0.125" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.1" length="0.25"/>
      </geometry>
    </collision>
  </link>
  <!-- Joint 5: §21 point (0, 0, 0.125) in the parent COM frame,
       (0, 0, -0.125) in the child COM frame, axis z. -->
  <joint name="joint5" type="revolute">
    <parent link="link4"/>
    <child link="link5"/>
    <origin xyz="0 -0.1 0.25" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="1000.0" velocity="100.0"/>
  </joint>
  <!-- Link 5.
       Solid aluminium cylinder r = 0.1 m, l = 0.25 m, rho = 2700 kg/m^3;
       m = pi r^2 l rho, Ixx = Iyy = m (3 r^2 + l^2) / 12, Izz = m r^2 / 2 (about the COM). -->
  <link name="link5">
    <inertial>
      <origin xyz="0 0 0.125" rpy="0 0 0"/>
      <mass value="21.205750411731106"/>
      <inertia ixx="0.16346099275709394" iyy="0.16346099275709394" izz="0.10602875205865554"
               ixy="0" ixz="0" iyz="0"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.125" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.1" length="0.25"/>
      </geometry>
      <material name="aluminium"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.125" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.1" length="0.25"/>
      </geometry>
    </collision>
  </link>
  <!-- Joint 6: §21 point (0, 0, 0.125) in the parent COM frame,
       (0, 0, -0.05) in the child COM frame, axis y. -->
  <joint name="joint6" type="revolute">
    <parent link="link5"/>
    <child link="link6"/>
    <origin xyz="0 0 0.25" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="1000.0" velocity="100.0"/>
  </joint>
  <!-- Link 6; end effector (0, 0, 0.10) in its link frame.
       Solid aluminium cylinder r = 0.1 m, l = 0.1 m, rho = 2700 kg/m^3;
       m = pi r^2 l rho, Ixx = Iyy = m (3 r^2 + l^2) / 12, Izz = m r^2 / 2 (about the COM). -->
  <link name="link6">
    <inertial>
      <origin xyz="0 0 0.05" rpy="0 0 0"/>
      <mass value="8.482300164692443"/>
      <inertia ixx="0.028274333882308152" iyy="0.028274333882308152" izz="0.04241150082346222"
               ixy="0" ixz="0" iyz="0"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.05" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.1" length="0.1"/>
      </geometry>
      <material name="aluminium"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.05" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.1" length="0.1"/>
      </geometry>
    </collision>
  </link>
</robot>
