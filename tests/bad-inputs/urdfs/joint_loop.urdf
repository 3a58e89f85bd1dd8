<?xml version="1.0"?>
<!-- What the URDF importer must get right, in one small arm: a negative and an
     oblique joint axis, a prismatic joint, a fixed joint with a turn in the
     middle of the chain, inertial frames with their own rpy and products of
     inertia, a fixed branch and a locked revolute branch that carry mass, and
     a root link above the base. Checked against Pinocchio in python/tests. -->
<robot name="Odd-Arm">
  <link name="world"/>
  <joint name="mount" type="fixed">
    <parent link="flange"/>
    <child link="pedestal"/>
    <origin xyz="0.1 -0.2 0.3" rpy="0.1 0.2 0.3"/>
  </joint>
  <link name="pedestal">
    <inertial>
      <origin xyz="0 0 0.1" rpy="0 0 0"/>
      <mass value="20"/>
      <inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/>
    </inertial>
  </link>
  <joint name="yaw" type="continuous">
    <parent link="pedestal"/>
    <child link="turret"/>
    <origin xyz="0 0 0.4" rpy="0 0 0.5"/>
    <axis xyz="0 0 -1"/>
  </joint>
  <link name="turret">
    <inertial>
      <origin xyz="0.02 0.01 0.1" rpy="0.3 -0.2 0.1"/>
      <mass value="6"/>
      <inertia ixx="0.12" ixy="0.01" ixz="-0.02" iyy="0.1" iyz="0.015" izz="0.08"/>
    </inertial>
  </link>
  <joint name="pitch" type="revolute">
    <parent link="turret"/>
    <child link="arm"/>
    <origin xyz="0.05 0 0.2" rpy="1.2 -0.4 0.7"/>
    <axis xyz="0.3 -0.5 0.8"/>
    <limit effort="300" lower="-2" upper="2" velocity="2.5"/>
  </joint>
  <link name="arm">
    <inertial>
      <origin xyz="0.3 0.02 -0.01" rpy="-0.5 0.1 0.9"/>
      <mass value="4"/>
      <inertia ixx="0.02" ixy="-0.002" ixz="0.001" iyy="0.15" iyz="0.003" izz="0.14"/>
    </inertial>
  </link>
  <joint name="sensor_mount" type="fixed">
    <parent link="arm"/>
    <child link="sensor"/>
    <origin xyz="0.1 0.05 0.02" rpy="0 1.5707963267948966 0"/>
  </joint>
  <link name="sensor">
    <inertial>
      <origin xyz="0 0 0.01" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.0005"/>
    </inertial>
  </link>
  <joint name="cable_reel" type="revolute">
    <parent link="arm"/>
    <child link="reel"/>
    <origin xyz="0.2 -0.08 0" rpy="0.4 0 0"/>
    <axis xyz="0 0 1"/>
    <limit effort="1" lower="-3" upper="3" velocity="1"/>
  </joint>
  <link name="reel">
    <inertial>
      <origin xyz="0.03 0 0" rpy="0 0 0"/>
      <mass value="0.8"/>
      <inertia ixx="0.002" ixy="0" ixz="0" iyy="0.003" iyz="0" izz="0.004"/>
    </inertial>
  </link>
  <joint name="elbow_block" type="fixed">
    <parent link="arm"/>
    <child link="elbow"/>
    <origin xyz="0.6 0 0" rpy="0.2 0.3 -0.4"/>
  </joint>
  <link name="elbow">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="1.5"/>
      <inertia ixx="0.004" ixy="0" ixz="0" iyy="0.004" iyz="0" izz="0.003"/>
    </inertial>
  </link>
  <joint name="extend" type="prismatic">
    <parent link="elbow"/>
    <child link="slider"/>
    <origin xyz="0.05 0 0.03" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit effort="500" lower="0" upper="0.3" velocity="0.5"/>
  </joint>
  <link name="slider">
    <inertial>
      <origin xyz="0 0.1 0" rpy="0.2 0 0"/>
      <mass value="2"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.002" iyz="0" izz="0.01"/>
    </inertial>
  </link>
  <joint name="tool_mount" type="fixed">
    <parent link="slider"/>
    <child link="flange"/>
    <origin xyz="0 0.25 0" rpy="-1.5707963267948966 0 0"/>
  </joint>
  <link name="flange"/>
</robot>
