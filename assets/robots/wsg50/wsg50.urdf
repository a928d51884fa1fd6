<?xml version="1.0" ?>
<!-- A Schunk WSG 50 parallel gripper made of pybullet_data's gripper meshes
     (gripper/meshes/*.stl, referenced as pybullet_data:<path>; hcsp's composer
     resolves them), after pybullet_data's gripper/wsg50_one_motor_gripper_new.sdf:
     the body's mesh, and two fingers (guide + finger mesh) on prismatic joints
     along x that close towards each other; the right finger mimics the left.
     Frame: z out of the gripper, fingers at x = -+0.055 m, 0.06 m up; the pads
     span z 0.08 .. 0.15 m. Joint value q: each finger's travel inwards (m),
     the gap between the pads is 0.104 - 2 q. -->
<robot name="wsg50">
  <material name="wsg_grey"><color rgba="0.55 0.57 0.6 1"/></material>
  <material name="wsg_dark"><color rgba="0.2 0.2 0.22 1"/></material>
  <link name="wsg50_base_link">
    <inertial>
      <origin rpy="0 0 0" xyz="0 0 0.035"/>
      <mass value="1.2"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.002" iyz="0" izz="0.002"/>
    </inertial>
    <visual>
      <geometry><mesh filename="pybullet_data:gripper/meshes/WSG50_110.stl"/></geometry>
      <material name="wsg_grey"/>
    </visual>
    <collision>
      <geometry><mesh filename="pybullet_data:gripper/meshes/WSG50_110.stl"/></geometry>
    </collision>
  </link>
  <link name="wsg50_left_finger">
    <inertial>
      <origin rpy="0 0 0" xyz="0 0 0.0115"/>
      <mass value="0.2"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0001" iyz="0" izz="0.0001"/>
    </inertial>
    <visual>
      <origin rpy="0 0 0" xyz="0 0 -0.06"/>
      <geometry><mesh filename="pybullet_data:gripper/meshes/GUIDE_WSG50_110.stl" scale="0.001 0.001 0.001"/></geometry>
      <material name="wsg_grey"/>
    </visual>
    <visual>
      <origin rpy="0 0 0" xyz="0 0 -0.037"/>
      <geometry><mesh filename="pybullet_data:gripper/meshes/WSG-FMF.stl" scale="0.001 0.001 0.001"/></geometry>
      <material name="wsg_dark"/>
    </visual>
    <collision>
      <origin rpy="0 0 0" xyz="0 0 -0.037"/>
      <geometry><mesh filename="pybullet_data:gripper/meshes/WSG-FMF.stl" scale="0.001 0.001 0.001"/></geometry>
    </collision>
  </link>
  <link name="wsg50_right_finger">
    <inertial>
      <origin rpy="0 0 0" xyz="0 0 0.0115"/>
      <mass value="0.2"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0001" iyz="0" izz="0.0001"/>
    </inertial>
    <visual>
      <origin rpy="0 0 0" xyz="0 0 -0.06"/>
      <geometry><mesh filename="pybullet_data:gripper/meshes/GUIDE_WSG50_110.stl" scale="0.001 0.001 0.001"/></geometry>
      <material name="wsg_grey"/>
    </visual>
    <visual>
      <origin rpy="0 0 0" xyz="0 0 -0.037"/>
      <geometry><mesh filename="pybullet_data:gripper/meshes/WSG-FMF.stl" scale="0.001 0.001 0.001"/></geometry>
      <material name="wsg_dark"/>
    </visual>
    <collision>
      <origin rpy="0 0 0" xyz="0 0 -0.037"/>
      <geometry><mesh filename="pybullet_data:gripper/meshes/WSG-FMF.stl" scale="0.001 0.001 0.001"/></geometry>
    </collision>
  </link>
  <joint name="wsg50_left_finger_joint" type="prismatic">
    <parent link="wsg50_base_link"/>
    <child link="wsg50_left_finger"/>
    <origin rpy="0 0 0" xyz="-0.055 0 0.06"/>
    <axis xyz="1 0 0"/>
    <limit effort="100" lower="0" upper="0.05" velocity="0.5"/>
  </joint>
  <joint name="wsg50_right_finger_joint" type="prismatic">
    <parent link="wsg50_base_link"/>
    <child link="wsg50_right_finger"/>
    <origin rpy="0 0 3.14159265359" xyz="0.055 0 0.06"/>
    <axis xyz="1 0 0"/>
    <limit effort="100" lower="0" upper="0.05" velocity="0.5"/>
    <mimic joint="wsg50_left_finger_joint" multiplier="1" offset="0"/>
  </joint>
</robot>
